#include "perception/work_types.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "module/spec/cell_file.h"
#include "module/spec/error.h"
#include "perception/normals.h"

namespace binpick::perception {

namespace fs = std::filesystem;
using spec::SpecError;

WorkType MakeWorkType(spec::WorkTypeId id, const std::string& name, const std::string& mesh_path,
                      geometry::LengthUnit unit, const PoseEstimationParams& detection, bool find_symmetries) {
  detection.Validate();
  WorkType type;
  type.id = id;
  type.name = name;
  type.mesh_path = mesh_path;
  type.unit = unit;
  type.mesh = geometry::LoadMesh(mesh_path, unit);
  if (find_symmetries) {
    type.symmetries = DetectSymmetries(type.mesh);
    type.symmetries_detected = true;
  }
  type.detection = detection;
  return type;
}

WorkType MakeWorkTypeFromCloud(spec::WorkTypeId id, const std::string& name, const std::string& cloud_path,
                               geometry::LengthUnit unit, const PoseEstimationParams& detection) {
  detection.Validate();
  WorkType type;
  type.id = id;
  type.name = name;
  type.mesh_path = cloud_path;
  type.unit = unit;
  geometry::PointCloud cloud = geometry::ReadCloud(cloud_path, geometry::NanPolicy::kDrop);
  const float scale = static_cast<float>(geometry::MetresPer(unit));
  for (auto& p : cloud.points) p *= scale;
  if (!cloud.has_normals()) {
    Eigen::AlignedBox3f box;
    for (const auto& p : cloud.points) box.extend(p);
    // Turned towards the sensor: the file's VIEWPOINT (the origin without one), scaled.
    EstimateNormals(cloud, 0.03 * box.diagonal().norm(), cloud.X_CS.translation().cast<float>() * scale);
  }
  DropPointsWithoutNormals(cloud);
  if (cloud.size() < 10) throw geometry::GeometryError(cloud_path, "fewer than 10 points with a normal");
  type.model_cloud = std::move(cloud);
  type.detection = detection;
  return type;
}

std::string DefaultCacheDir() {
  if (const char* dir = std::getenv("BINPICK_CACHE_DIR")) return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0') {
    return (fs::path(xdg) / "binpick").string();
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    return (fs::path(home) / ".cache" / "binpick").string();
  }
  return {};
}

WorkTypeDatabase::WorkTypeDatabase(std::string cache_dir) : cache_dir_(std::move(cache_dir)) {}

void WorkTypeDatabase::Add(WorkType type) {
  const spec::WorkTypeId id = type.id;
  if (types_.count(id) != 0) throw SpecError("work_types", "duplicate work type id " + std::to_string(id));
  types_.emplace(id, std::move(type));
}

std::vector<spec::WorkTypeId> WorkTypeDatabase::ids() const {
  std::vector<spec::WorkTypeId> out;
  for (const auto& [id, type] : types_) out.push_back(id);
  return out;
}

const WorkType& WorkTypeDatabase::Get(spec::WorkTypeId id) const {
  const auto it = types_.find(id);
  if (it == types_.end()) {
    std::string known;
    for (const auto& [k, type] : types_) known += (known.empty() ? "" : ", ") + std::to_string(k);
    throw SpecError("work_type_id", "unknown work type id " + std::to_string(id) + " (known: " +
                                        (known.empty() ? "none" : known) + ")");
  }
  return it->second;
}

const PoseEstimator& WorkTypeDatabase::Estimator(spec::WorkTypeId id) const {
  const WorkType& type = Get(id);
  std::lock_guard<std::mutex> lock(*mutex_);
  if (const auto it = estimators_.find(id); it != estimators_.end()) return *it->second;
  const auto t0 = std::chrono::steady_clock::now();
  const bool from_cloud = type.mesh.triangles.empty();
  const std::uint64_t key = from_cloud ? PoseEstimator::CacheKey(type.model_cloud, type.detection)
                                       : PoseEstimator::CacheKey(type.mesh, type.detection);
  ModelSource source;
  std::shared_ptr<const PoseEstimator> estimator;
  if (!cache_dir_.empty()) {
    char name[40];
    std::snprintf(name, sizeof name, "ppf_%016llx.bin", static_cast<unsigned long long>(key));
    source.path = (fs::path(cache_dir_) / name).string();
    estimator = PoseEstimator::Load(source.path, key);
    source.from_cache = estimator != nullptr;
  }
  if (!estimator) {
    estimator = from_cloud ? std::make_shared<PoseEstimator>(type.model_cloud, type.detection)
                           : std::make_shared<PoseEstimator>(type.mesh, type.detection);
    if (!source.path.empty()) {
      // A cache that cannot be written costs time, not correctness.
      std::error_code ec;
      fs::create_directories(cache_dir_, ec);
      try {
        estimator->Save(source.path, key);
      } catch (const geometry::GeometryError&) {
        source.path.clear();
      }
    }
  }
  source.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sources_[id] = source;
  return *estimators_.emplace(id, std::move(estimator)).first->second;
}

WorkTypeDatabase::ModelSource WorkTypeDatabase::model_source(spec::WorkTypeId id) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  const auto it = sources_.find(id);
  return it == sources_.end() ? ModelSource{} : it->second;
}

namespace {

using nlohmann::json;

using spec::cell::CheckKeys;
using spec::cell::Fail;
using spec::cell::Number;
using spec::cell::Numbers;
using spec::cell::Rigid;

void ReadDetection(const json& j, const std::string& file, const std::string& path, PoseEstimationParams& p) {
  CheckKeys(j, file, path, {"sampling_ratio", "angle_step_deg", "scene_sampling_factor", "reference_stride",
                            "max_peaks_per_reference", "cluster_translation_ratio", "cluster_rotation_deg",
                            "clusters_to_refine", "clusters_per_result", "clusters_per_place", "icp_iterations", "inlier_ratio", "inlier_min_m", "nms_ratio", "max_shared_surface", "extra_passes", "found_confidence",
                            "boundary_jump_ratio", "common_feature_ratio", "turn_test_confidence", "place_candidates", "face_starts_per_result", "outline_iterations", "settle_iterations", "model_samples"});
  const auto real = [&](const char* key, double& field) {
    if (j.contains(key)) field = Number(j[key], file, path + "." + key);
  };
  const auto integer = [&](const char* key, int& field) {
    if (j.contains(key)) field = spec::cell::Integer(j[key], file, path + "." + key);
  };
  real("sampling_ratio", p.sampling_ratio);
  real("angle_step_deg", p.angle_step_deg);
  real("scene_sampling_factor", p.scene_sampling_factor);
  integer("reference_stride", p.reference_stride);
  integer("max_peaks_per_reference", p.max_peaks_per_reference);
  real("cluster_translation_ratio", p.cluster_translation_ratio);
  real("cluster_rotation_deg", p.cluster_rotation_deg);
  integer("clusters_to_refine", p.clusters_to_refine);
  integer("clusters_per_result", p.clusters_per_result);
  integer("clusters_per_place", p.clusters_per_place);
  integer("icp_iterations", p.icp_iterations);
  real("inlier_ratio", p.inlier_ratio);
  real("inlier_min_m", p.inlier_min_m);
  real("nms_ratio", p.nms_ratio);
  real("max_shared_surface", p.max_shared_surface);
  integer("model_samples", p.model_samples);
  integer("extra_passes", p.extra_passes);
  real("found_confidence", p.found_confidence);
  real("boundary_jump_ratio", p.boundary_jump_ratio);
  real("common_feature_ratio", p.common_feature_ratio);
  real("turn_test_confidence", p.turn_test_confidence);
  integer("place_candidates", p.place_candidates);
  integer("face_starts_per_result", p.face_starts_per_result);
  integer("outline_iterations", p.outline_iterations);
  integer("settle_iterations", p.settle_iterations);
  try {
    p.Validate();
  } catch (const geometry::GeometryError& e) {
    Fail(file, path, e.what());
  }
}

}  // namespace

PoseEstimationParams DetectionParamsFromJsonText(const std::string& text, const std::string& what,
                                                 const PoseEstimationParams& base) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw spec::SpecError(what, std::string("not valid JSON: ") + e.what());
  }
  PoseEstimationParams p = base;
  ReadDetection(j, what, "detection", p);
  return p;
}

namespace {

// JSON as people write cell files: objects indented, arrays of numbers (and short arrays) on
// one line.
template <class Json>
void WriteReadable(std::ostream& out, const Json& j, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  const std::string inner(static_cast<std::size_t>(indent + 2), ' ');
  if (j.is_object() && !j.empty()) {
    out << "{\n";
    std::size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i) {
      out << inner << Json(it.key()).dump() << ": ";
      WriteReadable(out, it.value(), indent + 2);
      out << (i + 1 < j.size() ? ",\n" : "\n");
    }
    out << pad << "}";
  } else if (j.is_array() && !j.empty() &&
             !std::all_of(j.begin(), j.end(), [](const Json& e) { return e.is_primitive(); })) {
    out << "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      out << inner;
      WriteReadable(out, j[i], indent + 2);
      out << (i + 1 < j.size() ? ",\n" : "\n");
    }
    out << pad << "]";
  } else {
    out << j.dump();
  }
}

nlohmann::ordered_json RigidJson(const Eigen::Isometry3d& X) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) a.push_back(c < 3 ? X.linear()(r, c) : X.translation()[r]);
  }
  return a;
}

}  // namespace

void WriteRegisteredGrasps(const std::string& file, spec::WorkTypeId id, const std::string& gripper_name,
                           const std::vector<grasp::RegisteredGrasp>& grasps) {
  using ojson = nlohmann::ordered_json;  // Keeps the file's key order.
  (void)spec::cell::ReadRoot(file);      // Readable JSON object, or a clear error.
  ojson root;
  {
    std::ifstream in(file);
    root = ojson::parse(in);
  }
  if (!root.contains("work_types") || !root["work_types"].is_array()) Fail(file, "work_types", "missing or not an array");
  ojson* entry = nullptr;
  for (ojson& t : root["work_types"]) {
    if (t.is_object() && t.contains("id") && t["id"].is_number_unsigned() && t["id"].get<spec::WorkTypeId>() == id) entry = &t;
  }
  if (entry == nullptr) Fail(file, "work_types", "no work type with id " + std::to_string(id));
  if (gripper_name.empty()) Fail(file, "grippers", "a gripper name must not be empty");
  ojson list = ojson::array();
  for (const auto& g : grasps) {
    if (!(g.X_OG.matrix().allFinite() && std::isfinite(g.opening_m) && std::isfinite(g.quality))) {
      throw spec::SpecError("grasps", "a grasp to write is not finite");
    }
    list.push_back({{"X_OG", RigidJson(g.X_OG)}, {"opening_m", g.opening_m}, {"quality", g.quality}});
  }
  if (!entry->contains("grasps") || !(*entry)["grasps"].is_object()) (*entry)["grasps"] = ojson::object();
  (*entry)["grasps"][gripper_name] = std::move(list);
  const std::string temp = file + ".tmp";
  {
    std::ofstream out(temp);
    if (!out) Fail(file, "", "cannot write " + temp);
    WriteReadable(out, root, 0);
    out << "\n";
    if (!out) Fail(file, "", "write failed: " + temp);
  }
  std::error_code ec;
  fs::rename(temp, file, ec);
  if (ec) Fail(file, "", "cannot replace the file: " + ec.message());
}

WorkTypeDatabase WorkTypeDatabase::FromCellFile(const std::string& file, std::string cache_dir) {
  json root = spec::cell::ReadRoot(file);
  if (!root.contains("work_types")) Fail(file, "work_types", "missing");
  const json& list = root["work_types"];
  if (!list.is_array()) Fail(file, "work_types", "must be an array");
  const fs::path base = fs::path(file).parent_path();
  WorkTypeDatabase db(std::move(cache_dir));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "work_types[" + std::to_string(i) + "]";
    const json& j = list[i];
    CheckKeys(j, file, path, {"id", "name", "mesh", "unit", "symmetries", "grasps", "detection", "gripper"});
    for (const char* key : {"id", "mesh", "unit"}) {
      if (!j.contains(key)) Fail(file, path + "." + key, "missing");
    }
    if (!j["id"].is_number_unsigned()) Fail(file, path + ".id", "must be a non-negative integer, is " + j["id"].dump());
    const auto id = j["id"].get<spec::WorkTypeId>();
    if (db.Contains(id)) Fail(file, path + ".id", "duplicate work type id " + std::to_string(id));
    if (!j["mesh"].is_string()) Fail(file, path + ".mesh", "must be a string");
    if (!j["unit"].is_string()) Fail(file, path + ".unit", "must be a string");
    if (j.contains("name") && !j["name"].is_string()) Fail(file, path + ".name", "must be a string");
    std::string gripper;
    if (j.contains("gripper")) {
      if (!j["gripper"].is_string() || j["gripper"].get<std::string>().empty()) {
        Fail(file, path + ".gripper", "must be the name of one of the cell's grippers, is " + j["gripper"].dump());
      }
      gripper = j["gripper"].get<std::string>();
      std::string known;
      bool found = false;
      if (root.contains("grippers") && root["grippers"].is_array()) {
        for (const json& g : root["grippers"]) {
          if (!g.is_object() || !g.contains("name") || !g["name"].is_string()) continue;
          known += (known.empty() ? "" : ", ") + g["name"].get<std::string>();
          found = found || g["name"].get<std::string>() == gripper;
        }
      }
      if (!found) Fail(file, path + ".gripper", "no gripper \"" + gripper + "\" in the cell's grippers (" + (known.empty() ? "none" : known) + ")");
    }
    geometry::LengthUnit unit{};
    try {
      unit = geometry::ParseLengthUnit(j["unit"].get<std::string>());
    } catch (const geometry::GeometryError& e) {
      Fail(file, path + ".unit", e.what());
    }
    PoseEstimationParams detection;
    if (j.contains("detection")) ReadDetection(j["detection"], file, path + ".detection", detection);
    fs::path mesh = j["mesh"].get<std::string>();
    if (mesh.is_relative()) mesh = base / mesh;
    if (!fs::exists(mesh)) Fail(file, path + ".mesh", "no such file: " + mesh.string());
    WorkType type;
    type.id = id;
    type.name = j.value("name", "work type " + std::to_string(id));
    type.mesh_path = mesh.string();
    type.unit = unit;
    type.mesh = geometry::LoadMesh(type.mesh_path, unit);
    type.detection = detection;
    type.gripper = gripper;
    if (j.contains("symmetries")) {
      const json& s = j["symmetries"];
      const std::string sp = path + ".symmetries";
      CheckKeys(s, file, sp, {"discrete", "continuous"});
      if (s.contains("discrete")) {
        if (!s["discrete"].is_array()) Fail(file, sp + ".discrete", "must be an array");
        for (std::size_t k = 0; k < s["discrete"].size(); ++k) {
          type.symmetries.discrete.push_back(Rigid(s["discrete"][k], file, sp + ".discrete[" + std::to_string(k) + "]"));
          type.symmetries.description.push_back("discrete (given)");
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
          ContinuousSymmetry sym;
          sym.axis = Eigen::Vector3d(a[0], a[1], a[2]);
          if (!(sym.axis.norm() > 1e-9)) Fail(file, cp + ".axis", "must not be zero");
          sym.axis.normalize();
          if (c.contains("offset")) {
            const auto o = Numbers(c["offset"], file, cp + ".offset", 3);
            sym.offset_m = Eigen::Vector3d(o[0], o[1], o[2]);
          }
          type.symmetries.continuous.push_back(sym);
          type.symmetries.description.push_back("continuous (given)");
        }
      }
    } else {
      type.symmetries = DetectSymmetries(type.mesh);
      type.symmetries_detected = true;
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
    db.Add(std::move(type));
  }
  return db;
}

}  // namespace binpick::perception
