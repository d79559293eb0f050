#pragma once
/// @file
/// Timing for a joint path: every segment between two waypoints is a straight joint-space move
/// with a trapezoidal speed profile (accelerate, cruise, decelerate; or a triangle when short),
/// all joints in step, starting and ending at rest, within each joint's velocity and
/// acceleration limits and a limit on the tool centre point's speed (the module lowers it in
/// collaborative work; default 250 mm/s, ISO 10218-1's reduced speed). Stopping at every
/// waypoint keeps the executed motion on the checked path exactly; it is not time-optimal.

#include <vector>

#include <Eigen/Core>

#include "planning/robot_model.h"

namespace binpick::planning {

struct TimingLimits {
  /// Per joint, rad/s; empty: the chain's URDF velocity limits.
  Eigen::VectorXd max_velocity;
  /// Per joint, rad/s^2; empty: `default_acceleration` for every joint (UR publishes none; 2.5
  /// rad/s^2 is a moderate value under the controller's maximum).
  Eigen::VectorXd max_acceleration;
  double default_acceleration = 2.5;
  double max_tcp_speed_mps = 0.25;  ///< The tool's point (the chain's tip), m/s.
  /// Throws spec::SpecError naming the bad field.
  void Validate(int dof) const;
};

/// A timed path: waypoints with their times; Sample gives positions and velocities between them.
class Trajectory {
 public:
  [[nodiscard]] double duration() const { return times_.empty() ? 0 : times_.back(); }
  [[nodiscard]] const std::vector<double>& times() const { return times_; }
  [[nodiscard]] const std::vector<Eigen::VectorXd>& waypoints() const { return waypoints_; }
  /// Position (and velocity) at time t (clamped to [0, duration]).
  [[nodiscard]] Eigen::VectorXd Position(double t) const;
  [[nodiscard]] Eigen::VectorXd Velocity(double t) const;

 private:
  friend Trajectory TimeParameterize(const KinematicChain&, const std::vector<Eigen::VectorXd>&, const TimingLimits&);
  struct Segment {
    double t0 = 0, duration = 0;
    double accel_time = 0, s_ddot = 0;  // Profile of s in [0, 1].
  };
  // s(t) and ds/dt on segment k at local time tau.
  [[nodiscard]] std::pair<double, double> Profile(const Segment& seg, double tau) const;
  [[nodiscard]] std::size_t SegmentAt(double t) const;

  std::vector<double> times_;
  std::vector<Eigen::VectorXd> waypoints_;
  std::vector<Segment> segments_;
};

/// Times `path` (at least one waypoint, each of the chain's size, finite). Throws spec::SpecError
/// for a bad path or limits.
Trajectory TimeParameterize(const KinematicChain& chain, const std::vector<Eigen::VectorXd>& path,
                            const TimingLimits& limits = {});

}  // namespace binpick::planning
