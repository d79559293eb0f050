#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

#include <Eigen/Eigenvalues>

#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

namespace internal {

std::vector<OrientedPoint> SceneFromDepth(const DepthFrame& frame, float max_jump_per_pixel, int step) {
  const auto& d = frame.depth;
  // A surface as steep as one that jumps max_jump_per_pixel between neighbouring pixels jumps
  // step times that between samples.
  const float max_jump = max_jump_per_pixel * static_cast<float>(step);
  const auto& K = frame.K;
  const auto point = [&](int u, int v) -> Eigen::Vector3f {
    return K.Unproject(u, v, d.at(u, v)).cast<float>();
  };
  const auto rows = [&](int v_begin, int v_end, std::vector<OrientedPoint>& out) {
    for (int v = v_begin; v < v_end; v += step) {
      for (int u = step; u + step < d.width; u += step) {
        // Written as !(x > 0) so that NaN and infinities count as missing too.
        const auto usable = [](float x) { return x > 0 && std::isfinite(x); };
        const float z = d.at(u, v);
        if (!usable(z)) continue;
        const float zl = d.at(u - step, v), zr = d.at(u + step, v), zu = d.at(u, v - step), zd = d.at(u, v + step);
        if (!usable(zl) || !usable(zr) || !usable(zu) || !usable(zd)) continue;
        if (std::abs(zl - z) > max_jump || std::abs(zr - z) > max_jump || std::abs(zu - z) > max_jump ||
            std::abs(zd - z) > max_jump) {
          continue;  // A depth edge: no reliable normal.
        }
        const Eigen::Vector3f p = point(u, v);
        if (frame.roi_R && !frame.roi_R->contains(frame.X_RS * p.cast<double>())) continue;
        Eigen::Vector3f n = (point(u + step, v) - point(u - step, v)).cross(point(u, v + step) - point(u, v - step));
        const float norm = n.norm();
        if (!(norm > 0)) continue;
        n /= norm;
        if (n.dot(p) > 0) n = -n;
        out.push_back({p, n});
      }
    }
  };
  // Rows of the step grid from `step` to height - step, in one block per worker, joined in
  // order.
  const int first = step, last = d.height - step;
  if (last <= first) return {};
  const std::size_t grid_rows = static_cast<std::size_t>((last - first + step - 1) / step);
  const int workers = RangeWorkers(grid_rows, 16);
  std::vector<std::vector<OrientedPoint>> blocks(static_cast<std::size_t>(workers));
  ParallelRanges(grid_rows, workers, [&](int w, std::size_t begin, std::size_t end) {
    rows(first + static_cast<int>(begin) * step, first + static_cast<int>(end) * step, blocks[static_cast<std::size_t>(w)]);
  });
  std::vector<OrientedPoint> out = std::move(blocks[0]);
  for (int w = 1; w < workers; ++w) out.insert(out.end(), blocks[static_cast<std::size_t>(w)].begin(), blocks[static_cast<std::size_t>(w)].end());
  return out;
}

std::vector<OrientedPoint> SceneBoundary(const DepthFrame& frame, int step, float min_jump, float cell) {
  const auto& d = frame.depth;
  const auto& K = frame.K;
  const auto usable = [](float x) { return x > 0 && std::isfinite(x); };
  std::vector<Eigen::Vector3f> raw;
  constexpr int kShadowSteps = 8;
  for (int v = step; v + step < d.height; v += step) {
    for (int u = step; u + step < d.width; u += step) {
      const float z = d.at(u, v);
      if (!usable(z)) continue;
      bool boundary = false;
      for (const auto& [du, dv] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        for (int k = 1; k <= kShadowSteps && !boundary; ++k) {
          const int ou = u + k * step * du, ov = v + k * step * dv;
          if (ou < 0 || ov < 0 || ou >= d.width || ov >= d.height) break;
          const float zz = d.at(ou, ov);
          if (!usable(zz)) continue;
          boundary = zz > z + min_jump;
          break;
        }
        if (boundary) break;
      }
      if (!boundary) continue;
      const Eigen::Vector3f p = K.Unproject(u, v, z).cast<float>();
      if (frame.roi_R && !frame.roi_R->contains(frame.X_RS * p.cast<double>())) continue;
      raw.push_back(p);
    }
  }
  std::unordered_map<std::int64_t, std::pair<Eigen::Vector3f, int>> cells;
  for (const auto& p : raw) {
    auto& [sum, count] = cells.try_emplace(CellKey(p, cell), Eigen::Vector3f::Zero(), 0).first->second;
    sum += p;
    ++count;
  }
  const SpatialHash hash(raw, cell);
  std::vector<OrientedPoint> out;
  for (const auto& [key, value] : cells) {
    const Eigen::Vector3f mean = value.first / static_cast<float>(value.second);
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
    int n = 0;
    hash.ForEachWithin(mean, cell, [&](int i) {
      c += raw[static_cast<std::size_t>(i)];
      cov += raw[static_cast<std::size_t>(i)] * raw[static_cast<std::size_t>(i)].transpose();
      ++n;
    });
    if (n < 3) continue;
    c /= static_cast<float>(n);
    cov = cov / static_cast<float>(n) - c * c.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eig(cov);
    const Eigen::Vector3f l = eig.eigenvalues();  // Ascending.
    if (!(l(2) > 4 * l(1))) continue;
    out.push_back({mean, eig.eigenvectors().col(2).normalized()});
  }
  SortByPosition(out);
  return out;
}

int PixelStep(const DepthFrame& frame, float spacing) {
  std::vector<float> z;
  for (std::size_t i = 0; i < frame.depth.depth.size(); i += 97) {
    const float d = frame.depth.depth[i];
    if (d > 0 && std::isfinite(d)) z.push_back(d);
  }
  if (z.empty()) return 1;
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  const double footprint = z[z.size() / 2] / frame.K.fx;
  return std::clamp(static_cast<int>(spacing / footprint), 1, 4);
}

namespace {

// Whether q lies on the plane through plane.p along plane.n: within `voxel` of it, with an
// agreeing normal.
bool OnPlane(const OrientedPoint& plane, const OrientedPoint& q, float voxel) {
  return std::abs(plane.n.dot(q.p - plane.p)) < voxel && plane.n.dot(q.n) > 0.95f;
}

}  // namespace

std::optional<OrientedPoint> DominantPlane(const std::vector<OrientedPoint>& points, float voxel) {
  if (points.size() < 100) return std::nullopt;
  constexpr int kTrials = 200;
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  std::array<std::size_t, kTrials> seeds;
  for (std::size_t& seed : seeds) {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    seed = state % points.size();
  }
  std::array<std::size_t, kTrials> counts;
  ParallelFor(kTrials, [&](std::size_t t) {
    std::size_t count = 0;
    for (const auto& q : points) count += OnPlane(points[seeds[t]], q, voxel);
    counts[t] = count;
  });
  const auto best = std::max_element(counts.begin(), counts.end());  // The first of the best.
  if (*best * 10 < points.size() * 4) return std::nullopt;
  return points[seeds[static_cast<std::size_t>(best - counts.begin())]];
}

std::vector<OrientedPoint> WithoutPlane(std::vector<OrientedPoint> points, const OrientedPoint& plane, float voxel) {
  points.erase(std::remove_if(points.begin(), points.end(), [&](const OrientedPoint& q) { return OnPlane(plane, q, voxel); }),
               points.end());
  return points;
}

void CheckFrame(const DepthFrame& frame) {
  frame.K.Validate();
  if (frame.depth.width != frame.K.width || frame.depth.height != frame.K.height ||
      frame.depth.depth.size() != static_cast<std::size_t>(frame.K.width) * frame.K.height) {
    throw GeometryError("pose estimation: depth image and intrinsics differ in size");
  }
  if (frame.projector_S && !frame.projector_S->allFinite()) {
    throw GeometryError("pose estimation: the projector position is not finite");
  }
}

}  // namespace internal

std::vector<OrientedPoint> PoseEstimator::Impl::ScenePoints(const DepthFrame& frame) const {
  return SceneFromDepth(frame, 0.25f * voxel + 0.002f, PixelStep(frame, FineVoxel()));
}

}  // namespace binpick::perception
