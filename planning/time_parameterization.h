#pragma once
/// @file
/// Timing for a joint path: the path is cut at its corners into runs, and each run is one
/// trapezoidal speed profile along its length (accelerate, cruise, decelerate; or a triangle
/// when short), all joints in step, starting and ending at rest, within each joint's velocity
/// and acceleration limits and a limit on the tool centre point's speed (the module lowers it in
/// collaborative work; default 250 mm/s, ISO 10218-1's reduced speed). A waypoint where the
/// joint-space direction turns by more than `pass_corner_deg` is a corner (by default every
/// waypoint is: each segment starts and ends at rest); below it, the run passes through at
/// speed (a straight tool line's many nearly collinear waypoints). Either way the executed
/// motion stays on the checked path exactly; it is not time-optimal.

#include <vector>

#include <Eigen/Core>

#include "binpick/planning/robot_model.h"

namespace binpick::planning {

struct TimingLimits {
  /// Per joint, rad/s; empty: the chain's URDF velocity limits.
  Eigen::VectorXd max_velocity;
  /// Per joint, rad/s^2; empty: `default_acceleration` for every joint (UR publishes none; 2.5
  /// rad/s^2 is a moderate value under the controller's maximum).
  Eigen::VectorXd max_acceleration;
  double default_acceleration = 2.5;
  double max_tcp_speed_mps = 0.25;  ///< The tool's point (the chain's tip), m/s.
  /// Waypoints where the path turns by less than this are passed at speed, deg (0: stop at
  /// every waypoint). The joint velocity's direction changes there by that angle at once.
  double pass_corner_deg = 0;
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
  // One run between two corners: a profile of s in [0, 1] over waypoints [first, last], the
  // waypoint k at s = cum[k - first].
  struct Segment {
    double t0 = 0, duration = 0;
    double accel_time = 0, s_ddot = 0;
    std::size_t first = 0, last = 1;
    std::vector<double> cum;
  };
  // s(t) and ds/dt on a run at local time tau.
  [[nodiscard]] std::pair<double, double> Profile(const Segment& seg, double tau) const;
  // The waypoint segment k (waypoints k, k + 1) at time t.
  [[nodiscard]] std::size_t SegmentAt(double t) const;
  // Position and velocity on waypoint segment k at time t.
  [[nodiscard]] std::pair<Eigen::VectorXd, Eigen::VectorXd> State(double t) const;

  std::vector<double> times_;
  std::vector<Eigen::VectorXd> waypoints_;
  std::vector<Segment> segments_;     // Runs.
  std::vector<std::size_t> run_of_;   // Waypoint segment -> run.
};

/// Times `path` (at least one waypoint, each of the chain's size, finite). Throws spec::SpecError
/// for a bad path or limits.
Trajectory TimeParameterize(const KinematicChain& chain, const std::vector<Eigen::VectorXd>& path,
                            const TimingLimits& limits = {});

}  // namespace binpick::planning
