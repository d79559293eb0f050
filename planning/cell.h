#pragma once
/// @file
/// The robot cell planning works in: the arm (a URDF, its base and tip links, where it stands,
/// its home joints, the gripper it carries), the table, the bin parts are picked from, the tray
/// they are placed on and any other fixed boxes; the collision world and IK made from it. A
/// cell file's "robot" and "cell" sections describe it (cell/cell_file.h reads them);
/// `data/cells/tless_bin.json` is the repo's default: a UR5e with the 2F-85-class gripper on a
/// table, a KLT bin in front of it and a tray to its right.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/grasp/gripper.h"
#include "binpick/planning/collision_world.h"
#include "binpick/planning/inverse_kinematics.h"
#include "binpick/planning/robot_model.h"

namespace binpick::planning {

/// An open box (bin or tray): walls and floor standing on its bottom face's centre.
struct OpenBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< Middle of the bottom face, world.
  Eigen::Vector3d outer_size_m{0.4, 0.3, 0.147};
  double wall_m = 0.005;
  double floor_m = 0.005;
  /// The free volume inside, world.
  [[nodiscard]] Eigen::AlignedBox3d Inner() const;
};

struct CellBox {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

struct PlanningCell {
  std::string urdf;  ///< Resolved path.
  std::string base_link = "base_link";
  std::string tip_link = "tool0";
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::VectorXd home;
  grasp::Gripper gripper;  ///< From the file's "grippers", by the robot's "gripper" name.
  CellBox table;
  OpenBox bin, tray;
  std::vector<CellBox> boxes;  ///< Other fixed boxes.

  /// Every fixed box: "table", the bin's and the tray's floor and walls ("bin_floor",
  /// "bin_wall_px", ...), then `boxes`.
  [[nodiscard]] std::vector<CellBox> AllBoxes() const;
};

/// A parallel gripper's palm and fingers in the flange frame, the fingers `opening_m` apart
/// (the names "gripper_palm", "finger_left", "finger_right"). Throws spec::SpecError for a bad
/// gripper or an opening outside its stroke.
std::vector<ToolBox> ParallelGripperTool(const grasp::ParallelGripper& gripper, double opening_m);
/// A suction gripper's cup and bellows and its body up to the flange ("suction_cup",
/// "suction_body").
std::vector<ToolBox> SuctionGripperTool(const grasp::SuctionGripper& gripper);
/// Either kind (a parallel one open `opening_m`).
std::vector<ToolBox> GripperTool(const grasp::Gripper& gripper, double opening_m);

/// The arm of the cell in a world with the cell's boxes, its base allowed to stand on the table;
/// the gripper (parallel: open to its stroke) on the tip. Throws what the URDF and mesh readers
/// throw.
struct CellWorld {
  RobotModel model;
  KinematicChain chain;
  CollisionWorld world;
};
CellWorld MakeCellWorld(const PlanningCell& cell, const CollisionWorldOptions& options = {});

/// The chain's IK: the analytic UR solver when the chain is a UR5e, else the numeric one.
std::unique_ptr<InverseKinematics> MakeInverseKinematics(const KinematicChain& chain);

}  // namespace binpick::planning
