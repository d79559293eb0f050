#include "binpick/planning/inverse_kinematics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "binpick/module/spec/error.h"

namespace binpick::planning {

Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& X_target, const Eigen::Isometry3d& X) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = X_target.translation() - X.translation();
  const Eigen::AngleAxisd aa(X_target.linear() * X.linear().transpose());
  e.tail<3>() = aa.axis() * aa.angle();
  return e;
}

void NumericIkOptions::Validate() const {
  if (!(std::isfinite(tolerance) && tolerance > 0)) throw spec::SpecError("tolerance", "must be finite and > 0");
  if (max_iterations < 1) throw spec::SpecError("max_iterations", "must be at least 1");
  if (attempts < 1) throw spec::SpecError("attempts", "must be at least 1");
  if (max_solutions < 1) throw spec::SpecError("max_solutions", "must be at least 1");
}

NumericInverseKinematics::NumericInverseKinematics(KinematicChain chain, NumericIkOptions options)
    : chain_(std::move(chain)), options_(options) {
  options_.Validate();
  if (chain_.dof() < 1) throw spec::SpecError("chain", "the chain " + chain_.base() + " to " + chain_.tip() + " has no joints");
  // The reach bound: every link pose is a fixed offset from the joint before it, so the tip is
  // at most the sum of the distances between consecutive joint origins (and on to the tip) away
  // from the first joint, whatever the joint values. Joint origins are measured at many random
  // configurations: the distance between two frames of consecutive joints does not depend on q
  // for revolute joints; a prismatic joint adds its travel.
  const std::vector<Eigen::Isometry3d> poses = chain_.LinkPoses(Eigen::VectorXd::Zero(chain_.dof()));
  const auto& names = chain_.link_names();
  std::vector<std::size_t> joint_links;  // Link index whose frame carries each movable joint.
  for (std::size_t i = 0; i < chain_.joints().size(); ++i) {
    const auto it = std::find(names.begin(), names.end(), chain_.joints()[i].child_link);
    joint_links.push_back(static_cast<std::size_t>(it - names.begin()));
  }
  first_joint_B_ = poses[joint_links.front()].translation();
  double reach = 0;
  for (std::size_t i = 0; i < joint_links.size(); ++i) {
    const std::size_t next = i + 1 < joint_links.size() ? joint_links[i + 1] : poses.size() - 1;
    reach += (poses[next].translation() - poses[joint_links[i]].translation()).norm();
    const Joint& j = chain_.joints()[i];
    if (j.type == JointType::kPrismatic) reach += std::max(std::abs(j.lower), std::abs(j.upper));
  }
  reach_ = reach;
}

IkResult NumericInverseKinematics::Solve(const Eigen::Isometry3d& X_BT, const Eigen::VectorXd* seed) const {
  if (!X_BT.matrix().allFinite()) throw spec::SpecError("X_BT", "target pose is not finite");
  const int n = chain_.dof();
  if (seed != nullptr && (seed->size() != n || !seed->allFinite())) {
    throw spec::SpecError("seed", "needs " + std::to_string(n) + " finite joint values");
  }
  IkResult result;
  const double distance = (X_BT.translation() - first_joint_B_).norm();
  if (distance > reach_ + 1e-9) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "out of reach: the target is %.3f m from the first joint, the chain reaches at most %.3f m",
                  distance, reach_);
    result.reason = buf;
    return result;
  }
  const Eigen::VectorXd lo = chain_.lower(), hi = chain_.upper();
  const Eigen::VectorXd centre = seed != nullptr ? *seed : Eigen::VectorXd::Zero(n);
  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double best_error = std::numeric_limits<double>::infinity();
  for (int attempt = 0; attempt < options_.attempts && static_cast<int>(result.solutions.size()) < options_.max_solutions;
       ++attempt) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) {
      // Unbounded joints (continuous) sample one turn about the seed.
      const double a = std::max(lo[i], centre[i] - M_PI), b = std::min(hi[i], centre[i] + M_PI);
      q[i] = attempt == 0 ? std::clamp(centre[i], lo[i], hi[i]) : a + (b - a) * unit(rng);
    }
    Eigen::Matrix<double, 6, 1> e = PoseError(X_BT, chain_.Forward(q));
    double err = e.norm();
    double lambda = 1e-2;
    for (int it = 0; it < options_.max_iterations && err > options_.tolerance; ++it) {
      const Eigen::Matrix<double, 6, Eigen::Dynamic> J = chain_.Jacobian(q);
      const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
      const Eigen::VectorXd dq = J.transpose() * A.ldlt().solve(e);
      const Eigen::VectorXd trial = (q + dq).cwiseMax(lo).cwiseMin(hi);
      const Eigen::Matrix<double, 6, 1> e_trial = PoseError(X_BT, chain_.Forward(trial));
      if (e_trial.norm() < err) {
        q = trial;
        e = e_trial;
        err = e.norm();
        lambda = std::max(lambda * 0.5, 1e-9);
      } else {
        lambda *= 4;
        if (lambda > 1e3) break;  // Stuck (a limit or a local minimum): next attempt.
      }
    }
    best_error = std::min(best_error, err);
    if (err > options_.tolerance || !chain_.WithinLimits(q)) continue;
    const bool duplicate = std::any_of(result.solutions.begin(), result.solutions.end(),
                                       [&q](const Eigen::VectorXd& s) { return (s - q).cwiseAbs().maxCoeff() < 1e-4; });
    if (!duplicate) result.solutions.push_back(q);
  }
  std::sort(result.solutions.begin(), result.solutions.end(), [&centre](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return (a - centre).norm() < (b - centre).norm();
  });
  if (result.solutions.empty()) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "no solution within the joint limits after %d attempts (smallest pose error %.3g)",
                  options_.attempts, best_error);
    result.reason = buf;
  }
  return result;
}

}  // namespace binpick::planning
