#pragma once
/// @file
/// A pick-and-place plan from the arm's current state: transit to the pre-grasp pose, approach
/// along the tool axis, grasp, lift, transfer (holding the part) to the pre-place pose, place
/// along the tool axis, release, retreat. Straight segments use StraightLine, free motions the
/// JointPlanner; each stage is timed. A failure names the stage and the cause.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "module/spec/stop_condition.h"
#include "perception/geometry/mesh.h"
#include "planning/cartesian_path.h"
#include "planning/collision_world.h"
#include "planning/joint_planner.h"
#include "planning/time_parameterization.h"
#include "planning/ur_kinematics.h"

namespace binpick::planning {

struct PickPlaceRequest {
  Eigen::VectorXd q_current;
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();  ///< Tool (chain tip) pose at the grasp.
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();  ///< Tool pose at the place.
  double approach_m = 0.08;  ///< Pre-grasp: this far back along the tool's z.
  double lift_m = 0.10;      ///< Straight up (world z) after grasping.
  double place_approach_m = 0.08;
  double retreat_m = 0.08;
  /// The part as held: its mesh and its pose in the tool frame (nullopt: nothing is attached).
  std::optional<std::pair<geometry::TriangleMesh, Eigen::Isometry3d>> part;
};

enum class PickPlaceStage { kPreGrasp, kApproach, kLift, kPrePlace, kTransfer, kPlace, kRetreat };
std::string StageName(PickPlaceStage stage);

struct PickPlaceSegment {
  PickPlaceStage stage;
  std::vector<Eigen::VectorXd> path;  ///< Joint waypoints (checked).
  bool holding = false;               ///< Whether the part was attached on this segment.
  Trajectory trajectory;
};

struct PickPlacePlan {
  bool ok = false;
  PickPlaceStage failed_stage = PickPlaceStage::kPreGrasp;
  std::string cause;  ///< e.g. "no IK: out of reach ...", "start in collision: wrist_3_link touches bin".
  std::vector<PickPlaceSegment> segments;  ///< In execution order (the ones planned so far on failure).
  double planning_ms = 0;
  [[nodiscard]] double duration() const;
};

class PickPlacePlanner {
 public:
  /// The world (its held part is set while planning and cleared at the end) and the IK must
  /// outlive the planner.
  PickPlacePlanner(CollisionWorld& world, const UrInverseKinematics& ik, JointPlannerOptions planner = {},
                   TimingLimits timing = {});
  /// Throws spec::SpecError for a malformed request (sizes, NaN); everything else is the plan's
  /// status.
  [[nodiscard]] PickPlacePlan Plan(const PickPlaceRequest& request, const spec::StopCondition& stop = {});

 private:
  CollisionWorld& world_;
  const UrInverseKinematics& ik_;
  JointPlannerOptions planner_options_;
  TimingLimits timing_;
};

}  // namespace binpick::planning
