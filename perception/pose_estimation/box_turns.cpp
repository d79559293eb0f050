#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

namespace internal {

// The turns of the model's principal box onto itself, in the model frame about the box's
// centre: the half turns about its three axes and, where two of its extents are equal to 5%,
// the quarter turns about the third axis and the half turns about the diagonals between the
// two. A box-like part seen at a right place in a wrong one of these turns explains most of
// what is seen (obj_25 of T-LESS: most of its misses were such turns).
std::vector<Eigen::Isometry3f> BoxTurns(const std::vector<OrientedPoint>& samples) {
  if (samples.size() < 3) return {};
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& op : samples) mean += op.p;
  mean /= static_cast<float>(samples.size());
  Eigen::Matrix3f covariance = Eigen::Matrix3f::Zero();
  for (const auto& op : samples) covariance += (op.p - mean) * (op.p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eigen(covariance);
  Eigen::Matrix3f axes = eigen.eigenvectors();
  if (axes.determinant() < 0) axes.col(0) = -axes.col(0);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (const auto& op : samples) {
    const Eigen::Vector3f q = axes.transpose() * (op.p - mean);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector3f extent = hi - lo;
  const Eigen::Vector3f centre = mean + axes * (0.5f * (lo + hi));
  const float pi = static_cast<float>(M_PI);
  std::vector<Eigen::Matrix3f> in_box;
  for (int a = 0; a < 3; ++a) in_box.push_back(Eigen::AngleAxisf(pi, Eigen::Vector3f::Unit(a)).toRotationMatrix());
  for (int a = 0; a < 3; ++a) {
    const int j = (a + 1) % 3, k = (a + 2) % 3;
    if (std::abs(extent[j] - extent[k]) > 0.05f * std::max(extent[j], extent[k])) continue;
    for (float quarter : {0.5f, -0.5f}) in_box.push_back(Eigen::AngleAxisf(quarter * pi, Eigen::Vector3f::Unit(a)).toRotationMatrix());
    for (float sign : {1.0f, -1.0f}) {
      const Eigen::Vector3f diagonal = (Eigen::Vector3f::Unit(j) + sign * Eigen::Vector3f::Unit(k)).normalized();
      in_box.push_back(Eigen::AngleAxisf(pi, diagonal).toRotationMatrix());
    }
  }
  std::vector<Eigen::Isometry3f> turns;
  for (const Eigen::Matrix3f& R : in_box) {
    Eigen::Isometry3f S = Eigen::Isometry3f::Identity();
    S.linear() = axes * R * axes.transpose();
    S.translation() = centre - S.linear() * centre;
    turns.push_back(S);
  }
  return turns;
}

// Each turn S moved to where the turned model best overlays the model (point-to-plane ICP of
// the model onto itself from S, its correspondence radius shrinking from 0.1 to 0.02 x
// diameter), less the turns that are exact symmetries. Turning a box about its box's centre
// puts a part with a boss at one end (obj_25's cable gland) off by the boss; a detection of the
// wrong turn converges to the overlay instead.
std::vector<Eigen::Isometry3f> SelfAligned(std::vector<Eigen::Isometry3f> turns, const std::vector<OrientedPoint>& model,
                                           float diameter) {
  const SpatialHash hash(Positions(model), 0.1f * diameter);
  const std::size_t step = std::max<std::size_t>(1, model.size() / 1000);
  constexpr int kIterations = 16;
  for (Eigen::Isometry3f& S : turns) {
    for (int it = 0; it < kIterations; ++it) {
      const float radius = std::max(0.02f, 0.1f * (1.0f - static_cast<float>(it) / (0.75f * kIterations))) * diameter;
      Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
      int pairs = 0;
      for (std::size_t i = 0; i < model.size(); i += step) {
        const Eigen::Vector3f p = S * model[i].p;
        const int j = hash.Nearest(p, radius);
        if (j < 0) continue;
        const OrientedPoint& q = model[static_cast<std::size_t>(j)];
        if (q.n.dot(S.linear() * model[i].n) < 0.7f) continue;
        const Eigen::Vector3d pd = p.cast<double>(), nd = q.n.cast<double>();
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = pd.cross(nd);
        J.tail<3>() = nd;
        A += J * J.transpose();
        b -= J * (pd - q.p.cast<double>()).dot(nd);
        ++pairs;
      }
      if (pairs < 12) break;
      const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
      if (!x.allFinite()) break;
      S = Exp(x) * S;
    }
  }
  // A turn the surface maps onto itself to within its sampling (an exact symmetry that symmetry
  // detection missed, as the half turns of a square bar about its square's axes) would only
  // cost confidence: the test would compare a pose with itself. Such turns are dropped.
  const float far = 0.05f * diameter;
  const auto mean_distance = [&](const Eigen::Isometry3f& S) {
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < model.size(); i += step) {
      const Eigen::Vector3f p = S * model[i].p;
      const int j = hash.Nearest(p, far);
      sum += j < 0 ? far : (model[static_cast<std::size_t>(j)].p - p).norm();
      ++n;
    }
    return n > 0 ? sum / n : 0.0;
  };
  // The samples' own spacing: how far a sample's nearest other sample lies, on average.
  double spacing = 0;
  int counted = 0;
  for (std::size_t i = 0; i < model.size(); i += step) {
    float nearest = far;
    hash.ForEachWithin(model[i].p, far, [&](int j) {
      if (static_cast<std::size_t>(j) != i) nearest = std::min(nearest, (model[static_cast<std::size_t>(j)].p - model[i].p).norm());
    });
    spacing += nearest;
    ++counted;
  }
  spacing /= std::max(1, counted);
  // On a plain box the turned samples lie 0.98 to 1.02 spacings from the nearest sample;
  // obj_25's nearest turn (its twin) 1.14, its others 2.7 to 3.2.
  turns.erase(std::remove_if(turns.begin(), turns.end(), [&](const Eigen::Isometry3f& S) { return mean_distance(S) < 1.05 * spacing; }),
              turns.end());
  return turns;
}

}  // namespace internal

}  // namespace binpick::perception
