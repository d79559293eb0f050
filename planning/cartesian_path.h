#pragma once
/// @file
/// Straight-line tool motions (approach, lift, place, retreat along the gripper axis): the tool
/// pose interpolated from where it is to a goal (position linearly, orientation by slerp) in
/// small steps, each solved by the IK seeded with the previous joints, so that the arm stays
/// on one solution branch; a step whose joints jump (a branch switch or a singularity) or whose
/// motion collides ends it.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/planning/joint_planner.h"
#include "binpick/planning/inverse_kinematics.h"

namespace binpick::planning {

struct CartesianOptions {
  double step_m = 0.002;             ///< Tool translation per step, m.
  double step_rad = 0.02;            ///< Tool rotation per step, rad.
  double max_joint_jump_rad = 0.2;   ///< A step moving any joint more than this fails.
  /// The steps are then thinned: consecutive kept waypoints are joined by straight joint
  /// motions along which the tool stays within this distance of the line, m (0: keep all).
  double max_deviation_m = 0.001;
  void Validate() const;
};

struct CartesianPath {
  bool ok = false;
  double fraction = 0;                     ///< Of the line achieved (1 when ok).
  std::vector<Eigen::VectorXd> waypoints;  ///< Start first, thinned; on failure, up to the last good step.
  /// On failure, the tool's pose at the last good step is fraction of the way to the goal.
  std::string reason;                      ///< Why it stopped short.
};

/// The tool from FK(q_start) to X_BT_goal on a straight line. Collisions are checked with the
/// planner's motion validator (its world, its 5 mm bound). Throws spec::SpecError for a bad
/// start or goal.
CartesianPath StraightLine(const InverseKinematics& ik, const JointPlanner& planner, const Eigen::VectorXd& q_start,
                           const Eigen::Isometry3d& X_BT_goal, const CartesianOptions& options = {});

}  // namespace binpick::planning
