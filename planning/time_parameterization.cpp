#include "binpick/planning/time_parameterization.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "binpick/module/spec/error.h"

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
  if (run_of_.empty()) return 0;
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - times_.begin() - 1));
  return std::min(k, run_of_.size() - 1);
}

std::pair<Eigen::VectorXd, Eigen::VectorXd> Trajectory::State(double t) const {
  std::size_t k = SegmentAt(t);
  const Segment& run = segments_[run_of_[k]];
  const auto [s, s_dot] = Profile(run, t - run.t0);
  // Within the run, the waypoint segment that holds s (times_ may round the other way).
  while (k > run.first && s < run.cum[k - run.first]) --k;
  while (k + 1 < run.last && s > run.cum[k + 1 - run.first]) ++k;
  const double c0 = run.cum[k - run.first], c1 = run.cum[k + 1 - run.first];
  const Eigen::VectorXd d = waypoints_[k + 1] - waypoints_[k];
  if (c1 - c0 <= 0) return {waypoints_[k + 1], Eigen::VectorXd::Zero(d.size())};
  const double local = std::clamp((s - c0) / (c1 - c0), 0.0, 1.0);
  return {waypoints_[k] + local * d, (s_dot / (c1 - c0)) * d};
}

Eigen::VectorXd Trajectory::Position(double t) const {
  if (run_of_.empty()) return waypoints_.empty() ? Eigen::VectorXd() : waypoints_.front();
  return State(t).first;
}

Eigen::VectorXd Trajectory::Velocity(double t) const {
  if (run_of_.empty()) return waypoints_.empty() ? Eigen::VectorXd() : Eigen::VectorXd::Zero(waypoints_.front().size());
  return State(t).second;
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
  const double cos_corner = std::cos(limits.pass_corner_deg * M_PI / 180);

  Trajectory traj;
  traj.waypoints_ = path;
  // The runs: cut at waypoints where the direction turns more than pass_corner_deg (and around
  // segments of no motion).
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const Eigen::VectorXd d = path[k + 1] - path[k];
    bool join = !runs.empty() && limits.pass_corner_deg > 0 && runs.back().second == k;
    if (join) {
      const Eigen::VectorXd prev = path[k] - path[k - 1];
      join = prev.norm() > 1e-12 && d.norm() > 1e-12 && prev.dot(d) / (prev.norm() * d.norm()) >= cos_corner;
    }
    if (join) runs.back().second = k + 1;
    else runs.emplace_back(k, k + 1);
  }
  traj.times_.push_back(0);
  for (const auto& [first, last] : runs) {
    Trajectory::Segment seg;
    seg.t0 = traj.times_.back();
    seg.first = first;
    seg.last = last;
    double length = 0;
    for (std::size_t k = first; k < last; ++k) length += (path[k + 1] - path[k]).norm();
    seg.cum.push_back(0);
    double sum = 0;
    for (std::size_t k = first; k < last; ++k) {
      sum += (path[k + 1] - path[k]).norm();
      seg.cum.push_back(length > 0 ? sum / length : 1.0);
    }
    seg.cum.back() = 1.0;
    for (std::size_t k = first; k < last; ++k) traj.run_of_.push_back(traj.segments_.size());
    // The bounds of ds/dt and d2s/dt2 over the run's segments (dq/ds = d_k / (its share of s)).
    double s_dot = std::numeric_limits<double>::infinity(), s_ddot = std::numeric_limits<double>::infinity();
    for (std::size_t k = first; k < last; ++k) {
      const double share = seg.cum[k + 1 - first] - seg.cum[k - first];
      if (share <= 0) continue;
      const Eigen::VectorXd d = (path[k + 1] - path[k]) / share;
      for (int i = 0; i < n; ++i) {
        if (std::abs(d[i]) < 1e-15) continue;
        s_dot = std::min(s_dot, v_max[i] / std::abs(d[i]));
        s_ddot = std::min(s_ddot, a_max[i] / std::abs(d[i]));
      }
      // The tool's speed: |dp/ds| from fine chords (with 10% to spare: chords understate it).
      constexpr int kSamples = 128;
      double dp_ds = 0;
      Eigen::Vector3d prev = chain.Forward(path[k]).translation();
      for (int j = 1; j <= kSamples; ++j) {
        const Eigen::Vector3d p = chain.Forward(path[k] + (path[k + 1] - path[k]) * (static_cast<double>(j) / kSamples)).translation();
        dp_ds = std::max(dp_ds, (p - prev).norm() * kSamples * 1.1 / share);
        prev = p;
      }
      if (dp_ds > 0) s_dot = std::min(s_dot, limits.max_tcp_speed_mps / dp_ds);
    }
    if (!std::isfinite(s_dot)) {  // No motion.
      traj.segments_.push_back(seg);
      for (std::size_t k = first; k < last; ++k) traj.times_.push_back(seg.t0);
      continue;
    }
    // Trapezoid over s in [0, 1], or a triangle when the cruise speed is not reached.
    seg.s_ddot = s_ddot;
    if (s_dot * s_dot / s_ddot >= 1.0) {
      seg.accel_time = std::sqrt(1.0 / s_ddot);
      seg.duration = 2 * seg.accel_time;
    } else {
      seg.accel_time = s_dot / s_ddot;
      seg.duration = 2 * seg.accel_time + (1.0 - s_dot * seg.accel_time) / s_dot;
    }
    // The time each waypoint inside the run is passed (the profile inverted at its s).
    const double ta = seg.accel_time, a = seg.s_ddot, peak = a * ta, s_a = 0.5 * a * ta * ta;
    for (std::size_t k = first + 1; k <= last; ++k) {
      const double c = seg.cum[k - first];
      double tau = seg.duration;
      if (k < last) {
        if (c <= s_a) tau = std::sqrt(2 * c / a);
        else if (c <= 1 - s_a) tau = ta + (c - s_a) / peak;
        else tau = seg.duration - std::sqrt(std::max(0.0, 2 * (1 - c) / a));
      }
      traj.times_.push_back(seg.t0 + tau);
    }
    traj.segments_.push_back(seg);
  }
  return traj;
}

}  // namespace binpick::planning
