#include "planning/cartesian_path.h"

#include <algorithm>
#include <cmath>

#include "module/spec/error.h"

namespace binpick::planning {

void CartesianOptions::Validate() const {
  if (!(std::isfinite(step_m) && step_m > 0)) throw spec::SpecError("step_m", "must be positive");
  if (!(std::isfinite(step_rad) && step_rad > 0)) throw spec::SpecError("step_rad", "must be positive");
  if (!(std::isfinite(max_joint_jump_rad) && max_joint_jump_rad > 0)) {
    throw spec::SpecError("max_joint_jump_rad", "must be positive");
  }
}

CartesianPath StraightLine(const UrInverseKinematics& ik, const JointPlanner& planner, const Eigen::VectorXd& q_start,
                           const Eigen::Isometry3d& X_BT_goal, const CartesianOptions& options) {
  options.Validate();
  const KinematicChain& chain = ik.chain();
  if (q_start.size() != chain.dof() || !q_start.allFinite()) {
    throw spec::SpecError("q_start", "needs " + std::to_string(chain.dof()) + " finite joint values");
  }
  if (!X_BT_goal.matrix().allFinite()) throw spec::SpecError("X_BT_goal", "goal pose is not finite");
  const Eigen::Isometry3d X0 = chain.Forward(q_start);
  const Eigen::Quaterniond r0(X0.linear()), r1(X_BT_goal.linear());
  const double distance = (X_BT_goal.translation() - X0.translation()).norm();
  const double angle = r0.angularDistance(r1);
  const int steps = std::max(1, static_cast<int>(std::ceil(std::max(distance / options.step_m, angle / options.step_rad))));
  CartesianPath path;
  path.waypoints.push_back(q_start);
  Eigen::VectorXd q = q_start;
  for (int k = 1; k <= steps; ++k) {
    const double f = static_cast<double>(k) / steps;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = X0.translation() + f * (X_BT_goal.translation() - X0.translation());
    X.linear() = r0.slerp(f, r1).toRotationMatrix();
    const IkResult r = ik.Solve(X, &q);
    const double done = static_cast<double>(k - 1) / steps;
    if (r.solutions.empty()) {
      path.reason = "no IK at " + std::to_string(done) + " of the line: " + r.reason;
      path.fraction = done;
      return path;
    }
    const Eigen::VectorXd& next = r.solutions.front();
    const double jump = (next - q).cwiseAbs().maxCoeff();
    if (jump > options.max_joint_jump_rad) {
      path.reason = "the joints jump by " + std::to_string(jump) + " rad at " + std::to_string(done) +
                    " of the line (a singularity or a change of arm configuration)";
      path.fraction = done;
      return path;
    }
    if (!planner.MotionFree(q, next)) {
      path.reason = "collision at " + std::to_string(done) + " of the line";
      path.fraction = done;
      return path;
    }
    q = next;
    path.waypoints.push_back(q);
  }
  path.ok = true;
  path.fraction = 1;
  return path;
}

}  // namespace binpick::planning
