#include "planning/cell.h"

#include <filesystem>

#include "module/spec/cell_file.h"
#include "module/spec/error.h"
#include "planning/ur_kinematics.h"

namespace binpick::planning {

using nlohmann::json;
using spec::cell::CheckKeys;
using spec::cell::Fail;

Eigen::AlignedBox3d OpenBox::Inner() const {
  const Eigen::Vector3d half(0.5 * outer_size_m.x() - wall_m, 0.5 * outer_size_m.y() - wall_m, 0);
  return {center + Eigen::Vector3d(-half.x(), -half.y(), floor_m), center + Eigen::Vector3d(half.x(), half.y(), outer_size_m.z())};
}

namespace {

void AddOpenBox(const std::string& name, const OpenBox& b, std::vector<CellBox>& out) {
  const Eigen::Vector3d& s = b.outer_size_m;
  const Eigen::Vector3d c = b.center;
  const double wall_h = s.z() - b.floor_m;
  const double wall_z = b.floor_m + 0.5 * wall_h;
  out.push_back({name + "_floor", c + Eigen::Vector3d(0, 0, 0.5 * b.floor_m), {s.x(), s.y(), b.floor_m}});
  out.push_back({name + "_wall_px", c + Eigen::Vector3d(0.5 * (s.x() - b.wall_m), 0, wall_z), {b.wall_m, s.y(), wall_h}});
  out.push_back({name + "_wall_nx", c + Eigen::Vector3d(-0.5 * (s.x() - b.wall_m), 0, wall_z), {b.wall_m, s.y(), wall_h}});
  const double inner_x = s.x() - 2 * b.wall_m;
  out.push_back({name + "_wall_py", c + Eigen::Vector3d(0, 0.5 * (s.y() - b.wall_m), wall_z), {inner_x, b.wall_m, wall_h}});
  out.push_back({name + "_wall_ny", c + Eigen::Vector3d(0, -0.5 * (s.y() - b.wall_m), wall_z), {inner_x, b.wall_m, wall_h}});
}

Eigen::Vector3d Vec3(const json& j, const std::string& file, const std::string& path) {
  const auto v = spec::cell::Numbers(j, file, path, 3);
  return {v[0], v[1], v[2]};
}

const json& Required(const json& j, const char* key, const std::string& file, const std::string& path) {
  if (!j.contains(key)) Fail(file, path.empty() ? key : path + "." + key, "missing");
  return j[key];
}

CellBox ReadBox(const json& j, const std::string& file, const std::string& path, bool named) {
  if (named) {
    CheckKeys(j, file, path, {"name", "center", "size"});
  } else {
    CheckKeys(j, file, path, {"center", "size"});
  }
  CellBox b;
  if (named) {
    b.name = spec::cell::String(Required(j, "name", file, path), file, path + ".name");
    if (b.name.empty()) Fail(file, path + ".name", "must not be empty");
  }
  b.center = Vec3(Required(j, "center", file, path), file, path + ".center");
  b.size = Vec3(Required(j, "size", file, path), file, path + ".size");
  if (b.size.minCoeff() <= 0) Fail(file, path + ".size", "edges must be positive");
  return b;
}

OpenBox ReadOpenBox(const json& j, const std::string& file, const std::string& path) {
  CheckKeys(j, file, path, {"center", "outer_size_m", "wall_m", "floor_m"});
  OpenBox b;
  b.center = Vec3(Required(j, "center", file, path), file, path + ".center");
  b.outer_size_m = Vec3(Required(j, "outer_size_m", file, path), file, path + ".outer_size_m");
  if (j.contains("wall_m")) b.wall_m = spec::cell::Number(j["wall_m"], file, path + ".wall_m");
  if (j.contains("floor_m")) b.floor_m = spec::cell::Number(j["floor_m"], file, path + ".floor_m");
  if (!(b.wall_m > 0 && b.floor_m > 0)) Fail(file, path, "wall_m and floor_m must be positive");
  if (!(b.outer_size_m.x() > 2 * b.wall_m && b.outer_size_m.y() > 2 * b.wall_m && b.outer_size_m.z() > b.floor_m)) {
    Fail(file, path + ".outer_size_m", "must be larger than two walls across and the floor high");
  }
  return b;
}

}  // namespace

std::vector<CellBox> PlanningCell::AllBoxes() const {
  std::vector<CellBox> out{table};
  AddOpenBox("bin", bin, out);
  AddOpenBox("tray", tray, out);
  out.insert(out.end(), boxes.begin(), boxes.end());
  return out;
}

PlanningCell PlanningCellFromFile(const std::string& file) {
  const json root = spec::cell::ReadRoot(file);
  const std::filesystem::path dir = std::filesystem::path(file).parent_path();
  PlanningCell cell;
  const json& robot = Required(root, "robot", file, "");
  CheckKeys(robot, file, "robot", {"urdf", "base_link", "tip_link", "X_WB", "home", "gripper"});
  const std::string urdf = spec::cell::String(Required(robot, "urdf", file, "robot"), file, "robot.urdf");
  cell.urdf = (dir / urdf).lexically_normal().string();
  if (!std::filesystem::is_regular_file(cell.urdf)) Fail(file, "robot.urdf", "no such file: " + cell.urdf);
  if (robot.contains("base_link")) cell.base_link = spec::cell::String(robot["base_link"], file, "robot.base_link");
  if (robot.contains("tip_link")) cell.tip_link = spec::cell::String(robot["tip_link"], file, "robot.tip_link");
  if (robot.contains("X_WB")) cell.X_WB = spec::cell::Rigid(robot["X_WB"], file, "robot.X_WB");
  // The chain checks the links and the home joints against the URDF.
  RobotModel model = RobotModel::FromUrdfFile(cell.urdf);
  KinematicChain chain;
  try {
    chain = model.Chain(cell.base_link, cell.tip_link);
  } catch (const std::exception& e) {
    Fail(file, "robot.base_link/tip_link", e.what());
  }
  const json& home = Required(robot, "home", file, "robot");
  const auto q = spec::cell::Numbers(home, file, "robot.home", static_cast<std::size_t>(chain.dof()));
  cell.home = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
  try {
    chain.CheckLimits(cell.home);
  } catch (const std::exception& e) {
    Fail(file, "robot.home", e.what());
  }
  const std::string gripper = spec::cell::String(Required(robot, "gripper", file, "robot"), file, "robot.gripper");
  bool found = false;
  std::string known;
  for (const auto& g : grasp::GrippersFromCellFile(file)) {
    known += (known.empty() ? "" : ", ") + g.name;
    if (g.name == gripper) {
      cell.gripper = g;
      found = true;
    }
  }
  if (!found) Fail(file, "robot.gripper", "no gripper \"" + gripper + "\" in grippers (known: " + known + ")");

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
  for (const CellBox& b : cell.AllBoxes()) {
    if (!names.insert(b.name).second) Fail(file, "cell.boxes", "the name \"" + b.name + "\" is used twice");
  }
  return cell;
}

std::vector<ToolBox> ParallelGripperTool(const grasp::ParallelGripper& gripper, double opening_m) {
  gripper.Validate();
  if (!(std::isfinite(opening_m) && opening_m >= gripper.min_opening_m && opening_m <= gripper.stroke_m)) {
    throw spec::SpecError("opening_m", "must lie within the gripper's stroke [" + std::to_string(gripper.min_opening_m) +
                                           ", " + std::to_string(gripper.stroke_m) + "] m");
  }
  const auto boxes = grasp::OpenGripperBoxes(gripper, gripper.X_FG, opening_m);
  return {{"finger_left", boxes[0].X_AB, boxes[0].size},
          {"finger_right", boxes[1].X_AB, boxes[1].size},
          {"gripper_palm", boxes[2].X_AB, boxes[2].size}};
}

std::vector<ToolBox> SuctionGripperTool(const grasp::SuctionGripper& gripper) {
  gripper.Validate();
  const grasp::GripperBox cup = grasp::SuctionCupBox(gripper, gripper.X_FG);
  // The body from the bellows up to the flange (the frame the boxes are given in).
  const double top = gripper.X_FG.translation().z() - gripper.bellows_length_m;
  if (!(top > 0)) throw spec::SpecError("X_FG", "the cup's bellows reach past the flange");
  const Eigen::Isometry3d X_TBody(Eigen::Translation3d(gripper.X_FG.translation().x(), gripper.X_FG.translation().y(), 0.5 * top));
  return {{"suction_cup", cup.X_AB, cup.size},
          {"suction_body", X_TBody, {gripper.body_diameter_m, gripper.body_diameter_m, top}}};
}

std::vector<ToolBox> GripperTool(const grasp::Gripper& gripper, double opening_m) {
  return gripper.kind == grasp::GripperKind::kParallel ? ParallelGripperTool(gripper.parallel, opening_m)
                                                        : SuctionGripperTool(gripper.suction);
}

CellWorld MakeCellWorld(const PlanningCell& cell, const CollisionWorldOptions& options) {
  RobotModel model = RobotModel::FromUrdfFile(cell.urdf);
  KinematicChain chain = model.Chain(cell.base_link, cell.tip_link);
  CollisionWorld world(model, chain, cell.X_WB, options);
  for (const CellBox& b : cell.AllBoxes()) world.AddBox(b.name, Eigen::Isometry3d(Eigen::Translation3d(b.center)), b.size);
  // The arm's base stands on the table.
  const auto links = world.link_names();
  if (!links.empty()) world.Allow(links.front(), "table");
  world.SetTool(GripperTool(cell.gripper, cell.gripper.parallel.stroke_m));
  return {std::move(model), std::move(chain), std::move(world)};
}

std::unique_ptr<InverseKinematics> MakeInverseKinematics(const KinematicChain& chain) {
  try {
    return std::make_unique<UrInverseKinematics>(chain, UrDhParameters::Ur5e());
  } catch (const spec::SpecError&) {
    return std::make_unique<NumericInverseKinematics>(chain);  // Not a UR5e: any chain.
  }
}

}  // namespace binpick::planning
