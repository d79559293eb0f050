#include "planning/time_parameterization.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "module/spec/error.h"

namespace binpick::planning {

void TimingLimits::Validate(int dof) const {
  if (max_velocity.size() != 0 && (max_velocity.size() != dof || !(max_velocity.array() > 0).all() || !max_velocity.allFinite())) {
    throw spec::SpecError("max_velocity", "needs " + std::to_string(dof) + " positive finite values");
  }
  if (max_acceleration.size() != 0 &&
      (max_acceleration.size() != dof || !(max_acceleration.array() > 0).all() || !max_acceleration.allFinite())) {
    throw spec::SpecError("max_acceleration", "needs " + std::to_string(dof) + " positive finite values");
  }
  if (!(std::isfinite(default_acceleration) && default_acceleration > 0)) {
    throw spec::SpecError("default_acceleration", "must be positive");
  }
  if (!(std::isfinite(max_tcp_speed_mps) && max_tcp_speed_mps > 0)) {
    throw spec::SpecError("max_tcp_speed_mps", "must be positive");
  }
}

std::pair<double, double> Trajectory::Profile(const Segment& seg, double tau) const {
  tau = std::clamp(tau, 0.0, seg.duration);
  const double ta = seg.accel_time, a = seg.s_ddot, peak = a * ta;
  if (seg.duration <= 0) return {1.0, 0.0};
  if (tau < ta) return {0.5 * a * tau * tau, a * tau};
  if (tau < seg.duration - ta) return {0.5 * a * ta * ta + peak * (tau - ta), peak};
  const double rest = seg.duration - tau;
  return {1.0 - 0.5 * a * rest * rest, a * rest};
}

std::size_t Trajectory::SegmentAt(double t) const {
  if (segments_.empty()) return 0;
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - times_.begin() - 1));
  return std::min(k, segments_.size() - 1);
}

Eigen::VectorXd Trajectory::Position(double t) const {
  if (segments_.empty()) return waypoints_.empty() ? Eigen::VectorXd() : waypoints_.front();
  const std::size_t k = SegmentAt(t);
  const auto [s, s_dot] = Profile(segments_[k], t - segments_[k].t0);
  (void)s_dot;
  return waypoints_[k] + s * (waypoints_[k + 1] - waypoints_[k]);
}

Eigen::VectorXd Trajectory::Velocity(double t) const {
  if (segments_.empty()) return waypoints_.empty() ? Eigen::VectorXd() : Eigen::VectorXd::Zero(waypoints_.front().size());
  const std::size_t k = SegmentAt(t);
  const auto [s, s_dot] = Profile(segments_[k], t - segments_[k].t0);
  (void)s;
  return s_dot * (waypoints_[k + 1] - waypoints_[k]);
}

Trajectory TimeParameterize(const KinematicChain& chain, const std::vector<Eigen::VectorXd>& path, const TimingLimits& limits) {
  const int n = chain.dof();
  limits.Validate(n);
  if (path.empty()) throw spec::SpecError("path", "is empty");
  for (std::size_t k = 0; k < path.size(); ++k) {
    if (path[k].size() != n || !path[k].allFinite()) {
      throw spec::SpecError("path[" + std::to_string(k) + "]", "needs " + std::to_string(n) + " finite joint values");
    }
  }
  Eigen::VectorXd v_max = limits.max_velocity.size() == n ? limits.max_velocity : chain.max_velocity();
  for (int i = 0; i < n; ++i) {
    if (!(v_max[i] > 0)) throw spec::SpecError("max_velocity", "joint '" + chain.joints()[static_cast<std::size_t>(i)].name + "' has no velocity limit");
  }
  const Eigen::VectorXd a_max =
      limits.max_acceleration.size() == n ? limits.max_acceleration : Eigen::VectorXd::Constant(n, limits.default_acceleration);

  Trajectory traj;
  traj.waypoints_ = path;
  traj.times_.push_back(0);
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const Eigen::VectorXd d = path[k + 1] - path[k];
    Trajectory::Segment seg;
    seg.t0 = traj.times_.back();
    double s_dot = std::numeric_limits<double>::infinity(), s_ddot = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      if (std::abs(d[i]) < 1e-15) continue;
      s_dot = std::min(s_dot, v_max[i] / std::abs(d[i]));
      s_ddot = std::min(s_ddot, a_max[i] / std::abs(d[i]));
    }
    if (!std::isfinite(s_dot)) {  // No motion.
      traj.segments_.push_back(seg);
      traj.times_.push_back(seg.t0);
      continue;
    }
    // The tool's speed: |dp/ds| from fine chords (with 10% to spare: chords understate it).
    constexpr int kSamples = 128;
    double dp_ds = 0;
    Eigen::Vector3d prev = chain.Forward(path[k]).translation();
    for (int j = 1; j <= kSamples; ++j) {
      const Eigen::Vector3d p = chain.Forward(path[k] + d * (static_cast<double>(j) / kSamples)).translation();
      dp_ds = std::max(dp_ds, (p - prev).norm() * kSamples * 1.1);
      prev = p;
    }
    if (dp_ds > 0) s_dot = std::min(s_dot, limits.max_tcp_speed_mps / dp_ds);
    // Trapezoid over s in [0, 1], or a triangle when the cruise speed is not reached.
    seg.s_ddot = s_ddot;
    if (s_dot * s_dot / s_ddot >= 1.0) {
      seg.accel_time = std::sqrt(1.0 / s_ddot);
      seg.duration = 2 * seg.accel_time;
    } else {
      seg.accel_time = s_dot / s_ddot;
      seg.duration = 2 * seg.accel_time + (1.0 - s_dot * seg.accel_time) / s_dot;
    }
    traj.segments_.push_back(seg);
    traj.times_.push_back(seg.t0 + seg.duration);
  }
  return traj;
}

}  // namespace binpick::planning
