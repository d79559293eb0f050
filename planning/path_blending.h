#pragma once
/// @file
/// Rounding a joint path's corners, so that a timed motion need not stop at them.
///
/// A waypoint where the path turns by more than `max_turn_deg` is replaced by a circular arc in
/// joint space, tangent to both neighbouring segments (the blend of Kunz and Stilman, "Time-
/// optimal trajectory generation for path following with bounded acceleration and velocity",
/// RSS 2012), sampled so that consecutive chords turn by at most `max_turn_deg`: timed with
/// `pass_corner_deg` above that (time_parameterization.h), the robot passes the arc at the
/// speed its curvature allows. The arc stays within `max_deviation` (joint-space length, rad)
/// of the corner and uses at most 45% of each neighbouring segment. Turns of more than 170 deg
/// (the path going back on itself) stay corners.
///
/// The arcs leave the path that was checked: the caller checks them (`arcs` says which
/// waypoints of the result are new) before using the result.

#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace binpick::planning {

struct BlendArc {
  std::size_t corner = 0;       ///< The waypoint of the input path it replaces.
  std::size_t first = 0, last = 0;  ///< The result's waypoints [first, last] that make it (its
                                    ///< two ends lie on the input's segments).
};
struct BlendedPath {
  std::vector<Eigen::VectorXd> waypoints;
  std::vector<BlendArc> arcs;
};

/// With one deviation per waypoint of `path` (those of the two ends unused; 0 keeps that corner).
/// Throws spec::SpecError for waypoints of different sizes or not finite, a negative or not finite
/// deviation, a deviation list of another length, or a turn that is not positive.
BlendedPath BlendCorners(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& max_deviation,
                         double max_turn_deg);
/// The same deviation (positive) at every corner.
BlendedPath BlendCorners(const std::vector<Eigen::VectorXd>& path, double max_deviation, double max_turn_deg);

}  // namespace binpick::planning
