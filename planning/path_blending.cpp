#include "binpick/planning/path_blending.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "binpick/module/spec/error.h"

namespace binpick::planning {

BlendedPath BlendCorners(const std::vector<Eigen::VectorXd>& path, double max_deviation, double max_turn_deg) {
  if (!(std::isfinite(max_deviation) && max_deviation > 0)) throw spec::SpecError("max_deviation", "must be positive");
  return BlendCorners(path, std::vector<double>(path.size(), max_deviation), max_turn_deg);
}

BlendedPath BlendCorners(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& max_deviation,
                         double max_turn_deg) {
  if (max_deviation.size() != path.size()) {
    throw spec::SpecError("max_deviation", "needs one value per waypoint (" + std::to_string(path.size()) + ")");
  }
  for (double d : max_deviation) {
    if (!(std::isfinite(d) && d >= 0)) throw spec::SpecError("max_deviation", "must be finite and >= 0");
  }
  if (!(std::isfinite(max_turn_deg) && max_turn_deg > 0)) throw spec::SpecError("max_turn_deg", "must be positive");
  for (std::size_t k = 0; k < path.size(); ++k) {
    if (path[k].size() != path.front().size() || !path[k].allFinite()) {
      throw spec::SpecError("path[" + std::to_string(k) + "]", "needs " + std::to_string(path.front().size()) + " finite joint values");
    }
  }
  BlendedPath out;
  if (path.size() < 3) {
    out.waypoints = path;
    return out;
  }
  const double max_turn = max_turn_deg * M_PI / 180;
  out.waypoints.push_back(path.front());
  for (std::size_t k = 1; k + 1 < path.size(); ++k) {
    const Eigen::VectorXd in = path[k] - path[k - 1], on = path[k + 1] - path[k];
    const double l_in = in.norm(), l_on = on.norm();
    if (l_in <= 1e-9 || l_on <= 1e-9) {
      out.waypoints.push_back(path[k]);
      continue;
    }
    const Eigen::VectorXd d1 = in / l_in, d2 = on / l_on;
    const double turn = std::acos(std::clamp(d1.dot(d2), -1.0, 1.0));
    if (max_deviation[k] <= 0 || turn <= max_turn || turn > 170 * M_PI / 180) {
      out.waypoints.push_back(path[k]);
      continue;
    }
    // Tangent length from the deviation (corner to the arc's middle: r (1 / cos(turn / 2) - 1))
    // and from 45% of each neighbouring segment
    // (two arcs on one segment leave some of it straight between them).
    const double half = 0.5 * turn;
    const double r_dev = max_deviation[k] / (1 / std::cos(half) - 1);
    const double tangent = std::min({r_dev * std::tan(half), 0.45 * l_in, 0.45 * l_on});
    const double r = tangent / std::tan(half);
    const Eigen::VectorXd start = path[k] - tangent * d1;
    const Eigen::VectorXd towards_centre = (d2 - d1).normalized();
    const Eigen::VectorXd centre = path[k] + towards_centre * (r / std::cos(half));
    const Eigen::VectorXd e1 = (start - centre) / r;  // Unit, from the centre to the arc's start.
    const int steps = std::max(2, static_cast<int>(std::ceil(turn / max_turn)));
    const std::size_t first = out.waypoints.size();
    for (int i = 0; i <= steps; ++i) {
      const double a = turn * i / steps;
      out.waypoints.push_back(centre + r * (std::cos(a) * e1 + std::sin(a) * d1));
    }
    out.arcs.push_back({k, first, out.waypoints.size() - 1});
  }
  out.waypoints.push_back(path.back());
  return out;
}

}  // namespace binpick::planning
