#include "binpick/planning/cartesian_path.h"

#include <algorithm>
#include <cmath>

#include "binpick/module/spec/error.h"

namespace binpick::planning {

void CartesianOptions::Validate() const {
  if (!(std::isfinite(step_m) && step_m > 0)) throw spec::SpecError("step_m", "must be positive");
  if (!(std::isfinite(step_rad) && step_rad > 0)) throw spec::SpecError("step_rad", "must be positive");
  if (!(std::isfinite(max_joint_jump_rad) && max_joint_jump_rad > 0)) {
    throw spec::SpecError("max_joint_jump_rad", "must be positive");
  }
  if (!(std::isfinite(max_deviation_m) && max_deviation_m >= 0)) {
    throw spec::SpecError("max_deviation_m", "must be finite and >= 0");
  }
}

namespace {

// Greedy thinning: from each kept waypoint, the farthest later one that a straight joint motion
// reaches with the tool within `tolerance` of the line (checked at the dense steps between, and
// halfway between them), backed off while that motion collides. The dense steps are not checked
// for collisions before: the motions between kept waypoints are the path, and they are what is
// checked (once per kept waypoint where the motion is free). When even the single step from a
// kept waypoint collides, the line is blocked there: `blocked` gets that step's index and the
// waypoints kept so far are returned, with what touched in `contact`. tolerance 0 keeps every
// step.
std::vector<Eigen::VectorXd> Thin(const KinematicChain& chain, const JointPlanner& planner,
                                  const std::vector<Eigen::VectorXd>& dense, const Eigen::Isometry3d& X0,
                                  const Eigen::Isometry3d& X1, double tolerance, std::size_t& blocked, Contact* contact) {
  const Eigen::Vector3d p0 = X0.translation(), p1 = X1.translation();
  const double length = (p1 - p0).norm();
  auto off_line = [&](const Eigen::Vector3d& p) {
    if (length < 1e-12) return (p - p0).norm();
    const Eigen::Vector3d u = (p1 - p0) / length;
    const Eigen::Vector3d r = p - p0;
    return (r - r.dot(u) * u).norm();
  };
  auto near_line = [&](std::size_t i, std::size_t j) {
    if (tolerance <= 0) return j == i + 1;
    for (std::size_t k = i; k < j; ++k) {
      for (double half : {0.0, 0.5}) {
        const double t = (static_cast<double>(k - i) + half) / static_cast<double>(j - i);
        if (off_line(chain.Forward(dense[i] + t * (dense[j] - dense[i])).translation()) > tolerance) return false;
      }
    }
    return true;
  };
  blocked = dense.size();
  std::vector<Eigen::VectorXd> kept = {dense.front()};
  std::size_t i = 0;
  while (i + 1 < dense.size()) {
    std::size_t j = i + 1;
    while (j + 1 < dense.size() && near_line(i, j + 1)) ++j;
    if (!planner.MotionFree(dense[i], dense[j])) {
      // Back off by bisection to the farthest free one; none free: blocked at step i.
      std::size_t lo = i, hi = j;  // lo free (trivially, itself), hi blocked.
      while (hi - lo > 1) {
        const std::size_t mid = (lo + hi) / 2;
        (planner.MotionFree(dense[i], dense[mid]) ? lo : hi) = mid;
      }
      if (lo == i) {
        blocked = i;
        (void)planner.MotionFree(dense[i], dense[i + 1], contact);
        return kept;
      }
      j = lo;
    }
    kept.push_back(dense[j]);
    i = j;
  }
  return kept;
}

}  // namespace

CartesianPath StraightLine(const InverseKinematics& ik, const JointPlanner& planner, const Eigen::VectorXd& q_start,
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
  for (int k = 1; k <= steps && path.reason.empty(); ++k) {
    const double f = static_cast<double>(k) / steps;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = X0.translation() + f * (X_BT_goal.translation() - X0.translation());
    X.linear() = r0.slerp(f, r1).toRotationMatrix();
    const IkResult r = ik.Solve(X, &q);
    const double done = static_cast<double>(k - 1) / steps;
    path.fraction = done;
    if (r.solutions.empty()) {
      path.reason = "no IK at " + std::to_string(done) + " of the line: " + r.reason;
      break;
    }
    const Eigen::VectorXd& next = r.solutions.front();
    const double jump = (next - q).cwiseAbs().maxCoeff();
    if (jump > options.max_joint_jump_rad) {
      path.reason = "the joints jump by " + std::to_string(jump) + " rad at " + std::to_string(done) +
                    " of the line (a singularity or a change of arm configuration)";
      break;
    }
    q = next;
    path.waypoints.push_back(q);
  }
  // The steps solved so far, thinned and checked for collisions.
  std::size_t blocked = 0;
  const bool ik_ok = path.reason.empty();
  const std::size_t solved = path.waypoints.size();
  Contact contact;
  path.waypoints = Thin(chain, planner, path.waypoints, X0, X_BT_goal, options.max_deviation_m, blocked, &contact);
  if (blocked < solved) {
    path.fraction = static_cast<double>(blocked) / steps;
    path.reason = "collision at " + std::to_string(path.fraction) + " of the line (" + contact.a + " touches " + contact.b + ")";
  }
  path.ok = ik_ok && path.reason.empty();
  if (path.ok) path.fraction = 1;
  return path;
}

}  // namespace binpick::planning
