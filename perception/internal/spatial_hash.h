#pragma once
// Points bucketed in cubic cells for radius and nearest-neighbour queries. Shared by the pose
// estimator (voting neighbourhoods, ICP correspondences), normal estimation and symmetry
// detection.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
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

/// Points in cubic cells. The cells of the points' bounding box are a dense grid (z fastest, so
/// that a query reads each row of cells as one run) unless the box has far more cells than there
/// are points (a few outliers far away); then they are a hash map. Queries visit points in the
/// same order either way: by cell (x, then y, then z) and, within a cell, by index.
class SpatialHash {
 public:
  /// Buckets `positions` (copied) in cells of `cell` metres.
  SpatialHash(std::vector<Eigen::Vector3f> positions, float cell)
      : positions_(std::move(positions)), cell_(cell) {
    if (positions_.empty()) return;
    std::vector<Eigen::Array3i> cells(positions_.size());
    lo_ = Eigen::Array3i::Constant(std::numeric_limits<int>::max());
    Eigen::Array3i hi = Eigen::Array3i::Constant(std::numeric_limits<int>::min());
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      cells[i] = Cell(positions_[i]);
      lo_ = lo_.min(cells[i]);
      hi = hi.max(cells[i]);
    }
    const Eigen::Array3<std::int64_t> dims = (hi - lo_).cast<std::int64_t>() + 1;
    const std::int64_t total = dims.prod();
    const std::int64_t limit = std::max<std::int64_t>(std::int64_t{1} << 20, 8 * static_cast<std::int64_t>(positions_.size()));
    if (dims.minCoeff() <= 0 || total > limit) {  // Sparse: a hash map of cells.
      for (std::size_t i = 0; i < positions_.size(); ++i) {
        buckets_[CellKey(positions_[i], cell_)].push_back(static_cast<int>(i));
      }
      return;
    }
    dims_ = dims.cast<int>();
    // Counting sort by cell, stable (indices ascending within a cell).
    starts_.assign(static_cast<std::size_t>(total) + 1, 0);
    std::vector<std::uint32_t> slot(positions_.size());
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      slot[i] = Index(cells[i] - lo_);
      ++starts_[slot[i] + 1];
    }
    for (std::size_t c = 1; c < starts_.size(); ++c) starts_[c] += starts_[c - 1];
    order_.resize(positions_.size());
    sorted_.resize(positions_.size());
    std::vector<std::uint32_t> fill(starts_.begin(), starts_.end() - 1);
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      const std::uint32_t k = fill[slot[i]]++;
      order_[k] = static_cast<int>(i);
      sorted_[k] = positions_[i];
    }
  }

  /// Calls fn(index) for every point within `radius` of p.
  template <class Fn>
  void ForEachWithin(const Eigen::Vector3f& p, float radius, Fn&& fn) const {
    Visit(p, radius, [&](int i, float) { fn(i); });
  }

  /// The nearest point within `radius`, or -1.
  [[nodiscard]] int Nearest(const Eigen::Vector3f& p, float radius) const {
    int best = -1;
    if (!p.allFinite() || !(radius >= 0)) return best;
    float best_d = radius * radius;
    if (starts_.empty()) {
      Visit(p, radius, [&](int i, float d) {
        if (d <= best_d) {
          best_d = d;
          best = i;
        }
      });
      return best;
    }
    // Dense grid: rows of cells from p's outward, each skipped (or its run of cells cut) where
    // it lies farther than the nearest point found so far. The ICP queries at twice the cell
    // size would otherwise read 125 cells each.
    const int r = static_cast<int>(std::ceil(radius / cell_));
    const Eigen::Array3i c = Cell(p);
    const Eigen::Array3i q = c - lo_;
    const Eigen::Array3f f = p.array() / cell_ - c.cast<float>();  // p within its cell, in [0, 1).
    // How far p lies from the cell k cells away along an axis.
    const auto gap = [&](int k, float fk) { return (k > 0 ? k - fk : k < 0 ? -k - 1 + fk : 0.0f) * cell_; };
    for (int i = 0; i <= 2 * r; ++i) {
      const int dx = (i & 1) ? -(i + 1) / 2 : i / 2;
      const int x = q.x() + dx;
      if (x < 0 || x >= dims_.x()) continue;
      const float gx = gap(dx, f.x());
      if (gx * gx > best_d) continue;
      for (int j = 0; j <= 2 * r; ++j) {
        const int dy = (j & 1) ? -(j + 1) / 2 : j / 2;
        const int y = q.y() + dy;
        if (y < 0 || y >= dims_.y()) continue;
        const float gy = gap(dy, f.y());
        const float rest = best_d - gx * gx - gy * gy;
        if (rest < 0) continue;
        // The cells within the rest of the distance along z, as offsets from p's (at most r).
        const float span = std::sqrt(rest) / cell_, reach = static_cast<float>(r);
        const int z0 = std::max(0, q.z() + static_cast<int>(std::clamp(std::floor(f.z() - span), -reach, reach)));
        const int z1 = std::min(dims_.z() - 1, q.z() + static_cast<int>(std::clamp(std::floor(f.z() + span), -reach, reach)));
        if (z0 > z1) continue;
        const std::size_t row = (static_cast<std::size_t>(x) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(y)) *
                                static_cast<std::size_t>(dims_.z());
        const std::uint32_t end = starts_[row + static_cast<std::size_t>(z1) + 1];
        for (std::uint32_t k = starts_[row + static_cast<std::size_t>(z0)]; k < end; ++k) {
          const float d2 = (sorted_[k] - p).squaredNorm();
          if (d2 <= best_d) {
            best_d = d2;
            best = order_[k];
          }
        }
      }
    }
    return best;
  }

  /// Distance to the nearest point, or `cap` when none is within `cap`.
  [[nodiscard]] float Distance(const Eigen::Vector3f& p, float cap) const {
    const int i = Nearest(p, cap);
    return i < 0 ? cap : (positions_[static_cast<std::size_t>(i)] - p).norm();
  }

 private:
  // ForEachWithin, passing fn(index, squared distance) as well.
  template <class Fn>
  void Visit(const Eigen::Vector3f& p, float radius, Fn&& fn) const {
    if (positions_.empty()) return;
    const int r = static_cast<int>(std::ceil(radius / cell_));
    const float r2 = radius * radius;
    const Eigen::Array3i c = Cell(p);
    if (starts_.empty()) {
      for (int dx = -r; dx <= r; ++dx) {
        for (int dy = -r; dy <= r; ++dy) {
          for (int dz = -r; dz <= r; ++dz) {
            const Eigen::Vector3f centre((c.x() + dx + 0.5f) * cell_, (c.y() + dy + 0.5f) * cell_, (c.z() + dz + 0.5f) * cell_);
            const auto it = buckets_.find(CellKey(centre, cell_));
            if (it == buckets_.end()) continue;
            for (int i : it->second) {
              const float d2 = (positions_[static_cast<std::size_t>(i)] - p).squaredNorm();
              if (d2 <= r2) fn(i, d2);
            }
          }
        }
      }
      return;
    }
    const Eigen::Array3i q = c - lo_;
    const int z0 = std::max(q.z() - r, 0), z1 = std::min(q.z() + r, dims_.z() - 1);
    if (z0 > z1) return;
    for (int x = std::max(q.x() - r, 0); x <= std::min(q.x() + r, dims_.x() - 1); ++x) {
      for (int y = std::max(q.y() - r, 0); y <= std::min(q.y() + r, dims_.y() - 1); ++y) {
        const std::size_t row = (static_cast<std::size_t>(x) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(y)) *
                                static_cast<std::size_t>(dims_.z());
        const std::uint32_t end = starts_[row + static_cast<std::size_t>(z1) + 1];
        for (std::uint32_t k = starts_[row + static_cast<std::size_t>(z0)]; k < end; ++k) {
          const float d2 = (sorted_[k] - p).squaredNorm();
          if (d2 <= r2) fn(order_[k], d2);
        }
      }
    }
  }

  [[nodiscard]] Eigen::Array3i Cell(const Eigen::Vector3f& p) const {
    const auto q = [&](float v) {
      const float f = std::floor(v / cell_);
      return static_cast<int>(std::clamp(f, -1e9f, 1e9f));
    };
    return {q(p.x()), q(p.y()), q(p.z())};
  }
  [[nodiscard]] std::uint32_t Index(const Eigen::Array3i& q) const {
    return static_cast<std::uint32_t>((static_cast<std::int64_t>(q.x()) * dims_.y() + q.y()) * dims_.z() + q.z());
  }

  std::vector<Eigen::Vector3f> positions_;
  float cell_;
  // Dense grid: cell (x, y, z) - lo_ holds order_[starts_[c] .. starts_[c + 1]), c = Index(...).
  Eigen::Array3i lo_ = Eigen::Array3i::Zero();
  Eigen::Array3i dims_ = Eigen::Array3i::Zero();
  std::vector<std::uint32_t> starts_;
  std::vector<int> order_;
  std::vector<Eigen::Vector3f> sorted_;  // positions_ in order_.
  // Sparse: cell key -> indices.
  std::unordered_map<std::int64_t, std::vector<int>> buckets_;
};

}  // namespace binpick::perception::internal
