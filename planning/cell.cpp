#include "binpick/planning/cell.h"

#include "binpick/module/spec/error.h"
#include "binpick/planning/ur_kinematics.h"

namespace binpick::planning {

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

}  // namespace

std::vector<CellBox> PlanningCell::AllBoxes() const {
  std::vector<CellBox> out{table};
  AddOpenBox("bin", bin, out);
  AddOpenBox("tray", tray, out);
  out.insert(out.end(), boxes.begin(), boxes.end());
  return out;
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
