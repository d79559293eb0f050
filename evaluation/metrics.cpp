#include "binpick/evaluation/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "binpick/geometry/errors.h"

namespace binpick::evaluation {

std::vector<Eigen::Isometry3d> SymmetryTransforms(const datasets::BopModelInfo& info, double max_step_m) {
  if (!(max_step_m > 0)) throw geometry::GeometryError("symmetries: max_step_m must be positive");
  std::vector<Eigen::Isometry3d> discrete{Eigen::Isometry3d::Identity()};
  for (const auto& S : info.symmetries_discrete) discrete.push_back(S);
  std::vector<Eigen::Isometry3d> continuous{Eigen::Isometry3d::Identity()};
  for (const auto& c : info.symmetries_continuous) {
    const double norm = c.axis.norm();
    if (!(norm > 0)) throw geometry::GeometryError("symmetries: a continuous symmetry has a zero axis");
    const Eigen::Vector3d axis = c.axis / norm;
    // A vertex at distance r from the axis moves r * angle; the farthest is within the
    // model's radius (half the diameter) plus the offset.
    const double radius = 0.5 * info.diameter_m + c.offset_m.norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(2 * M_PI * radius / max_step_m)));
    std::vector<Eigen::Isometry3d> next;
    for (const auto& base : continuous) {
      for (int i = 0; i < steps; ++i) {
        Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
        R.linear() = Eigen::AngleAxisd(2 * M_PI * i / steps, axis).toRotationMatrix();
        // Rotation about the axis through `offset`.
        R.translation() = c.offset_m - R.linear() * c.offset_m;
        next.push_back(R * base);
      }
    }
    continuous = std::move(next);
  }
  std::vector<Eigen::Isometry3d> all;
  for (const auto& C : continuous) {
    for (const auto& D : discrete) all.push_back(C * D);
  }
  return all;
}

double Mssd(const Eigen::Isometry3d& X_est, const Eigen::Isometry3d& X_gt,
            const std::vector<Eigen::Vector3d>& vertices,
            const std::vector<Eigen::Isometry3d>& symmetries) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& S : symmetries) {
    const Eigen::Isometry3d X_gt_S = X_gt * S;
    double worst = 0.0;
    for (const auto& x : vertices) {
      worst = std::max(worst, (X_est * x - X_gt_S * x).squaredNorm());
      if (worst >= best * best) break;  // This symmetry cannot win.
    }
    best = std::min(best, std::sqrt(worst));
  }
  return best;
}

double Mspd(const Eigen::Isometry3d& X_est, const Eigen::Isometry3d& X_gt,
            const std::vector<Eigen::Vector3d>& vertices,
            const std::vector<Eigen::Isometry3d>& symmetries, const geometry::PinholeIntrinsics& K) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& S : symmetries) {
    const Eigen::Isometry3d X_gt_S = X_gt * S;
    double worst = 0.0;
    for (const auto& x : vertices) {
      const Eigen::Vector3d a = X_est * x;
      const Eigen::Vector3d b = X_gt_S * x;
      if (a.z() <= 0 || b.z() <= 0) {
        worst = std::numeric_limits<double>::infinity();
        break;
      }
      worst = std::max(worst, (K.Project(a) - K.Project(b)).norm());
      if (worst >= best) break;
    }
    best = std::min(best, worst);
  }
  return best;
}

std::vector<bool> MatchPoses(const std::vector<double>& scores,
                             const std::vector<std::vector<double>>& errors,
                             const std::vector<bool>& counts, double threshold) {
  const std::size_t n_gt = counts.size();
  std::vector<bool> matched(n_gt, false);
  std::vector<std::size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  // BOP19: only as many estimates as there are instances of the object in the image.
  if (order.size() > n_gt) order.resize(n_gt);
  for (std::size_t e : order) {
    std::size_t best_g = n_gt;
    double best_error = std::numeric_limits<double>::infinity();
    for (std::size_t g = 0; g < n_gt; ++g) {
      if (matched[g] || errors[e][g] >= threshold) continue;
      if (errors[e][g] < best_error) {
        best_error = errors[e][g];
        best_g = g;
      }
    }
    if (best_g < n_gt) matched[best_g] = true;
  }
  return matched;
}

std::vector<double> MssdThresholds(double diameter_m) {
  std::vector<double> t;
  for (int i = 1; i <= 10; ++i) t.push_back(0.05 * i * diameter_m);
  return t;
}

std::vector<double> MspdThresholds(int image_width) {
  std::vector<double> t;
  for (int i = 1; i <= 10; ++i) t.push_back(5.0 * i * image_width / 640.0);
  return t;
}

void RecallAccumulator::Add(const std::vector<double>& scores,
                            const std::vector<std::vector<double>>& errors,
                            const std::vector<bool>& counts) {
  for (bool c : counts) instances_ += c;
  for (std::size_t t = 0; t < thresholds_.size(); ++t) {
    const std::vector<bool> matched = MatchPoses(scores, errors, counts, thresholds_[t]);
    for (std::size_t g = 0; g < counts.size(); ++g) matched_[t] += matched[g] && counts[g];
  }
}

std::vector<double> RecallAccumulator::Recalls() const {
  std::vector<double> r;
  for (int m : matched_) r.push_back(instances_ > 0 ? static_cast<double>(m) / instances_ : 0.0);
  return r;
}

double RecallAccumulator::AverageRecall() const {
  const auto r = Recalls();
  return r.empty() ? 0.0 : std::accumulate(r.begin(), r.end(), 0.0) / static_cast<double>(r.size());
}

}  // namespace binpick::evaluation
