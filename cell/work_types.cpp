#include <filesystem>
#include <set>
#include <string>

#include "binpick/cell/internal/fields.h"
#include "binpick/cell/internal/sections.h"
#include "binpick/geometry/errors.h"
#include "binpick/module/spec/error.h"

namespace binpick::cell::internal {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<WorkTypeEntry> ReadWorkTypes(const json& root, const std::string& file,
                                         const std::vector<grasp::Gripper>& grippers) {
  const json& list = root["work_types"];
  if (!list.is_array()) Fail(file, "work_types", "must be an array");
  const fs::path base = fs::path(file).parent_path();
  std::vector<WorkTypeEntry> out;
  std::set<spec::WorkTypeId> ids;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "work_types[" + std::to_string(i) + "]";
    const json& j = list[i];
    CheckKeys(j, file, path, {"id", "name", "mesh", "unit", "symmetries", "grasps", "detection", "gripper"});
    for (const char* key : {"id", "mesh", "unit"}) {
      if (!j.contains(key)) Fail(file, path + "." + key, "missing");
    }
    if (!j["id"].is_number_unsigned()) Fail(file, path + ".id", "must be a non-negative integer, is " + j["id"].dump());
    const auto id = j["id"].get<spec::WorkTypeId>();
    if (!ids.insert(id).second) Fail(file, path + ".id", "duplicate work type id " + std::to_string(id));
    if (!j["mesh"].is_string()) Fail(file, path + ".mesh", "must be a string");
    if (!j["unit"].is_string()) Fail(file, path + ".unit", "must be a string");
    if (j.contains("name") && !j["name"].is_string()) Fail(file, path + ".name", "must be a string");
    std::string gripper;
    if (j.contains("gripper")) {
      if (!j["gripper"].is_string() || j["gripper"].get<std::string>().empty()) {
        Fail(file, path + ".gripper", "must be the name of one of the cell's grippers, is " + j["gripper"].dump());
      }
      gripper = j["gripper"].get<std::string>();
      if (grasp::FindGripper(grippers, gripper) == nullptr) {
        const std::string known = grasp::GripperNames(grippers);
        Fail(file, path + ".gripper", "no gripper \"" + gripper + "\" in the cell's grippers (" + (known.empty() ? "none" : known) + ")");
      }
    }
    geometry::LengthUnit unit{};
    try {
      unit = geometry::ParseLengthUnit(j["unit"].get<std::string>());
    } catch (const geometry::GeometryError& e) {
      Fail(file, path + ".unit", e.what());
    }
    perception::PoseEstimationParams detection;
    if (j.contains("detection")) ReadDetection(j["detection"], file, path + ".detection", detection);
    fs::path mesh = j["mesh"].get<std::string>();
    if (mesh.is_relative()) mesh = base / mesh;
    if (!fs::exists(mesh)) Fail(file, path + ".mesh", "no such file: " + mesh.string());
    WorkTypeEntry type;
    type.id = id;
    type.name = j.value("name", "work type " + std::to_string(id));
    type.mesh_path = mesh.string();
    type.unit = unit;
    type.detection = detection;
    type.gripper = gripper;
    if (j.contains("symmetries")) {
      type.symmetries.emplace();
      const json& s = j["symmetries"];
      const std::string sp = path + ".symmetries";
      CheckKeys(s, file, sp, {"discrete", "continuous"});
      if (s.contains("discrete")) {
        if (!s["discrete"].is_array()) Fail(file, sp + ".discrete", "must be an array");
        for (std::size_t k = 0; k < s["discrete"].size(); ++k) {
          type.symmetries->discrete.push_back(Rigid(s["discrete"][k], file, sp + ".discrete[" + std::to_string(k) + "]"));
          type.symmetries->description.push_back("discrete (given)");
        }
      }
      if (s.contains("continuous")) {
        if (!s["continuous"].is_array()) Fail(file, sp + ".continuous", "must be an array");
        for (std::size_t k = 0; k < s["continuous"].size(); ++k) {
          const std::string cp = sp + ".continuous[" + std::to_string(k) + "]";
          const json& c = s["continuous"][k];
          CheckKeys(c, file, cp, {"axis", "offset"});
          if (!c.contains("axis")) Fail(file, cp + ".axis", "missing");
          const auto a = Numbers(c["axis"], file, cp + ".axis", 3);
          perception::ContinuousSymmetry sym;
          sym.axis = Eigen::Vector3d(a[0], a[1], a[2]);
          if (!(sym.axis.norm() > 1e-9)) Fail(file, cp + ".axis", "must not be zero");
          sym.axis.normalize();
          if (c.contains("offset")) {
            const auto o = Numbers(c["offset"], file, cp + ".offset", 3);
            sym.offset_m = Eigen::Vector3d(o[0], o[1], o[2]);
          }
          type.symmetries->continuous.push_back(sym);
          type.symmetries->description.push_back("continuous (given)");
        }
      }
    }
    if (j.contains("grasps")) {
      const std::string gp = path + ".grasps";
      if (!j["grasps"].is_object()) Fail(file, gp, "must be an object: gripper name -> list of grasps");
      for (auto it = j["grasps"].begin(); it != j["grasps"].end(); ++it) {
        const std::string lp = gp + "." + it.key();
        if (!it.value().is_array()) Fail(file, lp, "must be an array");
        std::vector<grasp::RegisteredGrasp>& registered = type.grasps[it.key()];
        for (std::size_t k = 0; k < it.value().size(); ++k) {
          const std::string ep = lp + "[" + std::to_string(k) + "]";
          const json& e = it.value()[k];
          CheckKeys(e, file, ep, {"X_OG", "opening_m", "quality"});
          if (!e.contains("X_OG")) Fail(file, ep + ".X_OG", "missing");
          grasp::RegisteredGrasp g;
          g.X_OG = Rigid(e["X_OG"], file, ep + ".X_OG");
          g.opening_m = e.contains("opening_m") ? Number(e["opening_m"], file, ep + ".opening_m") : 0.0;
          g.quality = e.contains("quality") ? Number(e["quality"], file, ep + ".quality") : 1.0;
          if (g.opening_m < 0) Fail(file, ep + ".opening_m", "must be >= 0");
          if (g.quality < 0 || g.quality > 1) Fail(file, ep + ".quality", "must be in [0, 1]");
          registered.push_back(g);
        }
      }
    }
    out.push_back(std::move(type));
  }
  return out;
}


}  // namespace binpick::cell::internal
