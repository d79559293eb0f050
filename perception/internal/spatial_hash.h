#pragma once
// Points bucketed in cubic cells for radius and nearest-neighbour queries. Shared by the pose
// estimator (voting neighbourhoods, ICP correspondences) and symmetry detection.

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace binpick::perception::internal {

/// The cell of p, packed into 63 bits (21 per axis; coordinates wrap every 2^21 cells, far beyond
/// any scene).
inline std::int64_t CellKey(const Eigen::Vector3f& p, float cell) {
  const auto q = [&](float v) { return static_cast<std::int64_t>(std::floor(v / cell)) & 0x1FFFFF; };
  return (q(p.x()) << 42) | (q(p.y()) << 21) | q(p.z());
}

class SpatialHash {
 public:
  /// Buckets `positions` (copied) in cells of `cell` metres.
  SpatialHash(std::vector<Eigen::Vector3f> positions, float cell)
      : positions_(std::move(positions)), cell_(cell) {
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      buckets_[CellKey(positions_[i], cell_)].push_back(static_cast<int>(i));
    }
  }

  /// Calls fn(index) for every point within `radius` of p.
  template <class Fn>
  void ForEachWithin(const Eigen::Vector3f& p, float radius, Fn&& fn) const {
    const int r = static_cast<int>(std::ceil(radius / cell_));
    const float r2 = radius * radius;
    const Eigen::Vector3f base = p / cell_;
    const int cx = static_cast<int>(std::floor(base.x())), cy = static_cast<int>(std::floor(base.y())),
              cz = static_cast<int>(std::floor(base.z()));
    for (int dx = -r; dx <= r; ++dx) {
      for (int dy = -r; dy <= r; ++dy) {
        for (int dz = -r; dz <= r; ++dz) {
          const Eigen::Vector3f c((cx + dx + 0.5f) * cell_, (cy + dy + 0.5f) * cell_, (cz + dz + 0.5f) * cell_);
          const auto it = buckets_.find(CellKey(c, cell_));
          if (it == buckets_.end()) continue;
          for (int i : it->second) {
            if ((positions_[static_cast<std::size_t>(i)] - p).squaredNorm() <= r2) fn(i);
          }
        }
      }
    }
  }

  /// The nearest point within `radius`, or -1.
  [[nodiscard]] int Nearest(const Eigen::Vector3f& p, float radius) const {
    int best = -1;
    float best_d = radius * radius;
    ForEachWithin(p, radius, [&](int i) {
      const float d = (positions_[static_cast<std::size_t>(i)] - p).squaredNorm();
      if (d <= best_d) {
        best_d = d;
        best = i;
      }
    });
    return best;
  }

  /// Distance to the nearest point, or `cap` when none is within `cap`.
  [[nodiscard]] float Distance(const Eigen::Vector3f& p, float cap) const {
    const int i = Nearest(p, cap);
    return i < 0 ? cap : (positions_[static_cast<std::size_t>(i)] - p).norm();
  }

 private:
  std::vector<Eigen::Vector3f> positions_;
  float cell_;
  std::unordered_map<std::int64_t, std::vector<int>> buckets_;
};

}  // namespace binpick::perception::internal
