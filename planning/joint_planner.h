#pragma once
/// @file
/// Collision-free joint-space motions with OMPL (RRTConnect by default), checked by a motion
/// validator whose resolution bounds how far any point of the robot (and the held part) moves
/// between two checks, then shortened; and the independent dense check every
/// returned path passes. OMPL stays inside the .cpp.
///
/// The motion bound: a point of a link after joint i is at most r_i from joint i's axis, r_i
/// being the chain's length from joint i to the tip plus the farthest geometry from the tip (the
/// held part included), so a joint step dq moves every point by at most sum_i r_i |dq_i|; a
/// motion is checked at states no farther apart than `max_point_travel_m` by that bound.

#include <atomic>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "binpick/module/spec/stop_condition.h"
#include "binpick/planning/collision_world.h"

namespace binpick::planning {

enum class PlannerKind { kRRTConnect, kRRT, kKPIECE1, kBiTRRT, kPRM };
/// "rrtconnect", "rrt", "kpiece1", "bitrrt", "prm"; throws spec::SpecError naming the known ones.
PlannerKind ParsePlannerKind(const std::string& name);
std::string PlannerName(PlannerKind kind);

struct JointPlannerOptions {
  PlannerKind planner = PlannerKind::kRRTConnect;
  double max_point_travel_m = 0.005;  ///< Between two collision checks along a motion.
  double timeout_s = 1.0;             ///< Per Plan call (the stop condition may end it sooner).
  bool simplify = true;               ///< Shortcut the path (vertex reduction, random shortcuts).
  /// For comparison only (the benchmark's baseline): OMPL as its documentation sets it up, with
  /// its own discrete motion validator at its default resolution (1% of the state space's
  /// extent), its default simplifySolution, no direct motion tried first.
  bool ompl_defaults = false;
  /// OMPL's random seed (0: OMPL's own). OMPL takes one seed per process: the first planner
  /// that plans with a seed sets it.
  unsigned seed = 0;
  void Validate() const;
};

enum class PlanStatus { kSuccess, kStartInCollision, kGoalInCollision, kOutOfLimits, kTimeout, kNoPath, kCancelled };
std::string PlanStatusName(PlanStatus status);

struct JointPath {
  PlanStatus status = PlanStatus::kNoPath;
  std::string detail;                   ///< What collided, which joint, ...
  std::vector<Eigen::VectorXd> waypoints;  ///< Start first, goal last (on success).
  double planning_ms = 0;
  int collision_checks = 0;
};

class JointPlanner {
 public:
  /// The world must outlive the planner. Throws spec::SpecError for bad options.
  JointPlanner(const CollisionWorld& world, JointPlannerOptions options = {});
  ~JointPlanner();

  /// A collision-free path from `start` to `goal` (joint vectors of the world's chain). Throws
  /// spec::SpecError for a wrong size or NaN; everything else is a status.
  [[nodiscard]] JointPath Plan(const Eigen::VectorXd& start, const Eigen::VectorXd& goal,
                               const spec::StopCondition& stop = {}) const;

  /// Whether the straight joint-space motion a -> b is free at the motion bound's resolution
  /// (when not, `contact` names what touched at the first colliding state found).
  [[nodiscard]] bool MotionFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b, Contact* contact = nullptr) const;
  /// The motion bound: per joint, the farthest a robot point (or the held part's) can be from
  /// its axis, m. Follows the world: recomputed when a part is attached or released.
  [[nodiscard]] const Eigen::VectorXd& reach() const;

 private:
  const CollisionWorld& world_;
  JointPlannerOptions options_;
  mutable std::vector<std::pair<std::size_t, double>> radii_;  // What reach_ was computed for.
  mutable Eigen::VectorXd reach_;
};

/// The independent check of a returned path: between consecutive waypoints, joints linearly
/// interpolated, subdivided (bisection) until no point of the tip's load (the world's
/// TipPoints: the flange, the tool's corners, the TCP between the fingers, the held part's box)
/// moves more than `tcp_step_m` between neighbouring checks, every state within the limits and
/// collision-free. Returns the number of states checked, or -1 at the first failure (with
/// `failure` describing it).
int DenseCheck(const CollisionWorld& world, const std::vector<Eigen::VectorXd>& path, double tcp_step_m = 0.001,
               std::string* failure = nullptr);

}  // namespace binpick::planning
