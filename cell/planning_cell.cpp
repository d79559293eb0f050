#include <filesystem>
#include <set>
#include <string>

#include "binpick/cell/internal/fields.h"
#include "binpick/cell/internal/sections.h"
#include "binpick/module/spec/error.h"
#include "binpick/planning/robot_model.h"

namespace binpick::cell::internal {

using nlohmann::json;

namespace {

Eigen::Vector3d Vec3(const json& j, const std::string& file, const std::string& path) {
  const auto v = Numbers(j, file, path, 3);
  return {v[0], v[1], v[2]};
}

const json& Required(const json& j, const char* key, const std::string& file, const std::string& path) {
  if (!j.contains(key)) Fail(file, path.empty() ? key : path + "." + key, "missing");
  return j[key];
}

planning::CellBox ReadBox(const json& j, const std::string& file, const std::string& path, bool named) {
  if (named) {
    CheckKeys(j, file, path, {"name", "center", "size"});
  } else {
    CheckKeys(j, file, path, {"center", "size"});
  }
  planning::CellBox b;
  if (named) {
    b.name = String(Required(j, "name", file, path), file, path + ".name");
    if (b.name.empty()) Fail(file, path + ".name", "must not be empty");
  }
  b.center = Vec3(Required(j, "center", file, path), file, path + ".center");
  b.size = Vec3(Required(j, "size", file, path), file, path + ".size");
  if (b.size.minCoeff() <= 0) Fail(file, path + ".size", "edges must be positive");
  return b;
}

planning::OpenBox ReadOpenBox(const json& j, const std::string& file, const std::string& path) {
  CheckKeys(j, file, path, {"center", "outer_size_m", "wall_m", "floor_m"});
  planning::OpenBox b;
  b.center = Vec3(Required(j, "center", file, path), file, path + ".center");
  b.outer_size_m = Vec3(Required(j, "outer_size_m", file, path), file, path + ".outer_size_m");
  if (j.contains("wall_m")) b.wall_m = Number(j["wall_m"], file, path + ".wall_m");
  if (j.contains("floor_m")) b.floor_m = Number(j["floor_m"], file, path + ".floor_m");
  if (!(b.wall_m > 0 && b.floor_m > 0)) Fail(file, path, "wall_m and floor_m must be positive");
  if (!(b.outer_size_m.x() > 2 * b.wall_m && b.outer_size_m.y() > 2 * b.wall_m && b.outer_size_m.z() > b.floor_m)) {
    Fail(file, path + ".outer_size_m", "must be larger than two walls across and the floor high");
  }
  return b;
}

}  // namespace

planning::PlanningCell ReadPlanningCell(const json& root, const std::string& file, const std::vector<grasp::Gripper>& grippers) {
  const std::filesystem::path dir = std::filesystem::path(file).parent_path();
  planning::PlanningCell cell;
  const json& robot = Required(root, "robot", file, "");
  CheckKeys(robot, file, "robot", {"urdf", "base_link", "tip_link", "X_WB", "home", "gripper"});
  const std::string urdf = String(Required(robot, "urdf", file, "robot"), file, "robot.urdf");
  cell.urdf = (dir / urdf).lexically_normal().string();
  if (!std::filesystem::is_regular_file(cell.urdf)) Fail(file, "robot.urdf", "no such file: " + cell.urdf);
  if (robot.contains("base_link")) cell.base_link = String(robot["base_link"], file, "robot.base_link");
  if (robot.contains("tip_link")) cell.tip_link = String(robot["tip_link"], file, "robot.tip_link");
  if (robot.contains("X_WB")) cell.X_WB = Rigid(robot["X_WB"], file, "robot.X_WB");
  // The chain checks the links and the home joints against the URDF.
  planning::RobotModel model = planning::RobotModel::FromUrdfFile(cell.urdf);
  planning::KinematicChain chain;
  try {
    chain = model.Chain(cell.base_link, cell.tip_link);
  } catch (const std::exception& e) {
    Fail(file, "robot.base_link/tip_link", e.what());
  }
  const json& home = Required(robot, "home", file, "robot");
  const auto q = Numbers(home, file, "robot.home", static_cast<std::size_t>(chain.dof()));
  cell.home = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
  try {
    chain.CheckLimits(cell.home);
  } catch (const std::exception& e) {
    Fail(file, "robot.home", e.what());
  }
  const std::string gripper = String(Required(robot, "gripper", file, "robot"), file, "robot.gripper");
  const grasp::Gripper* carried = grasp::FindGripper(grippers, gripper);
  if (carried == nullptr) {
    Fail(file, "robot.gripper", "no gripper \"" + gripper + "\" in grippers (known: " + grasp::GripperNames(grippers) + ")");
  }
  cell.gripper = *carried;

  const json& c = Required(root, "cell", file, "");
  CheckKeys(c, file, "cell", {"table", "bin", "tray", "boxes"});
  cell.table = ReadBox(Required(c, "table", file, "cell"), file, "cell.table", false);
  cell.table.name = "table";
  cell.bin = ReadOpenBox(Required(c, "bin", file, "cell"), file, "cell.bin");
  cell.tray = ReadOpenBox(Required(c, "tray", file, "cell"), file, "cell.tray");
  if (c.contains("boxes")) {
    if (!c["boxes"].is_array()) Fail(file, "cell.boxes", "must be an array");
    for (std::size_t i = 0; i < c["boxes"].size(); ++i) {
      cell.boxes.push_back(ReadBox(c["boxes"][i], file, "cell.boxes[" + std::to_string(i) + "]", true));
    }
  }
  std::set<std::string> names;
  for (const planning::CellBox& b : cell.AllBoxes()) {
    if (!names.insert(b.name).second) Fail(file, "cell.boxes", "the name \"" + b.name + "\" is used twice");
  }
  return cell;
}

}  // namespace binpick::cell::internal
