#include "planning/pick_place.h"

#include <chrono>
#include <cmath>

#include "module/spec/error.h"

namespace binpick::planning {

std::string StageName(PickPlaceStage stage) {
  switch (stage) {
    case PickPlaceStage::kPreGrasp: return "pre-grasp";
    case PickPlaceStage::kApproach: return "approach";
    case PickPlaceStage::kLift: return "lift";
    case PickPlaceStage::kPrePlace: return "pre-place";
    case PickPlaceStage::kTransfer: return "transfer";
    case PickPlaceStage::kPlace: return "place";
    case PickPlaceStage::kRetreat: return "retreat";
  }
  return "?";
}

double PickPlacePlan::duration() const {
  double d = 0;
  for (const auto& s : segments) d += s.trajectory.duration();
  return d;
}

PickPlacePlanner::PickPlacePlanner(CollisionWorld& world, const UrInverseKinematics& ik, JointPlannerOptions planner,
                                   TimingLimits timing)
    : world_(world), ik_(ik), planner_options_(planner), timing_(std::move(timing)) {
  planner_options_.Validate();
  timing_.Validate(ik_.chain().dof());
}

namespace {

Eigen::Isometry3d AlongToolZ(const Eigen::Isometry3d& X, double distance) {
  return X * Eigen::Translation3d(0, 0, distance);
}

}  // namespace

PickPlacePlan PickPlacePlanner::Plan(const PickPlaceRequest& request, const spec::StopCondition& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  const KinematicChain& chain = ik_.chain();
  if (request.q_current.size() != chain.dof() || !request.q_current.allFinite()) {
    throw spec::SpecError("q_current", "needs " + std::to_string(chain.dof()) + " finite joint values");
  }
  if (!request.X_WG.matrix().allFinite()) throw spec::SpecError("X_WG", "grasp pose is not finite");
  if (!request.X_WP.matrix().allFinite()) throw spec::SpecError("X_WP", "place pose is not finite");
  for (double d : {request.approach_m, request.lift_m, request.place_approach_m, request.retreat_m}) {
    if (!(std::isfinite(d) && d >= 0)) throw spec::SpecError("approach/lift/retreat", "distances must be finite and >= 0");
  }
  const Eigen::Isometry3d X_BW = world_.X_WB().inverse();
  PickPlacePlan plan;
  const JointPlanner planner(world_, planner_options_);
  struct Restore {  // The world's held part as it was, whatever happens.
    CollisionWorld& world;
    ~Restore() { world.SetAttachedPart(std::nullopt); }
  } restore{world_};
  world_.SetAttachedPart(std::nullopt);

  auto fail = [&](PickPlaceStage stage, std::string cause) {
    plan.ok = false;
    plan.failed_stage = stage;
    plan.cause = std::move(cause);
    plan.planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return plan;
  };
  auto add = [&](PickPlaceStage stage, std::vector<Eigen::VectorXd> path) {
    PickPlaceSegment seg{stage, std::move(path), world_.holding(), {}};
    seg.trajectory = TimeParameterize(chain, seg.path, timing_);
    plan.segments.push_back(std::move(seg));
  };
  // A collision-free IK solution for a world pose, nearest `seed`.
  auto solve = [&](const Eigen::Isometry3d& X_WT, const Eigen::VectorXd& seed, std::string& why) -> std::optional<Eigen::VectorXd> {
    const IkResult r = ik_.Solve(X_BW * X_WT, &seed);
    if (r.solutions.empty()) {
      why = "no IK: " + r.reason;
      return std::nullopt;
    }
    for (const auto& q : r.solutions) {
      if (!world_.InCollision(q)) return q;
    }
    Contact c;
    (void)world_.InCollision(r.solutions.front(), &c);
    why = "every IK solution collides (nearest: " + c.a + " touches " + c.b + ")";
    return std::nullopt;
  };
  auto joint_move = [&](PickPlaceStage stage, const Eigen::VectorXd& from, const Eigen::VectorXd& to) -> bool {
    const JointPath p = planner.Plan(from, to, stop);
    if (p.status != PlanStatus::kSuccess) {
      fail(stage, PlanStatusName(p.status) + (p.detail.empty() ? "" : ": " + p.detail));
      return false;
    }
    add(stage, p.waypoints);
    return true;
  };
  auto line = [&](PickPlaceStage stage, const Eigen::VectorXd& from, const Eigen::Isometry3d& X_WT, Eigen::VectorXd& end) -> bool {
    if (stop.ShouldStop()) {
      fail(stage, "cancelled");
      return false;
    }
    const CartesianPath p = StraightLine(ik_, planner, from, X_BW * X_WT);
    if (!p.ok) {
      fail(stage, p.reason);
      return false;
    }
    end = p.waypoints.back();
    add(stage, p.waypoints);
    return true;
  };

  std::string why;
  // Pre-grasp, and the transit to it.
  const Eigen::Isometry3d X_WPreGrasp = AlongToolZ(request.X_WG, -request.approach_m);
  const auto q_pregrasp = solve(X_WPreGrasp, request.q_current, why);
  if (!q_pregrasp) return fail(PickPlaceStage::kPreGrasp, why);
  if (!joint_move(PickPlaceStage::kPreGrasp, request.q_current, *q_pregrasp)) return plan;
  Eigen::VectorXd q = *q_pregrasp;
  if (!line(PickPlaceStage::kApproach, q, request.X_WG, q)) return plan;
  // Grasped: the part goes with the tool.
  world_.SetAttachedPart(request.part);
  Eigen::Isometry3d X_WLift = request.X_WG;
  X_WLift.translation().z() += request.lift_m;
  if (!line(PickPlaceStage::kLift, q, X_WLift, q)) return plan;
  const Eigen::Isometry3d X_WPrePlace = AlongToolZ(request.X_WP, -request.place_approach_m);
  const auto q_preplace = solve(X_WPrePlace, q, why);
  if (!q_preplace) return fail(PickPlaceStage::kPrePlace, why);
  if (!joint_move(PickPlaceStage::kTransfer, q, *q_preplace)) return plan;
  q = *q_preplace;
  if (!line(PickPlaceStage::kPlace, q, request.X_WP, q)) return plan;
  // Released.
  world_.SetAttachedPart(std::nullopt);
  if (!line(PickPlaceStage::kRetreat, q, AlongToolZ(request.X_WP, -request.retreat_m), q)) return plan;
  plan.ok = true;
  plan.planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

}  // namespace binpick::planning
