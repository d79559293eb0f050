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

PlanarRegion FitRegion(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& n) {
  PlanarRegion out;
  if (points.empty()) return out;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<float>(points.size());
  const Eigen::Vector3f a = n.unitOrthogonal(), b = n.cross(a);
  std::vector<Eigen::Vector2f> q;
  q.reserve(points.size());
  for (const auto& p : points) q.push_back({a.dot(p - mean), b.dot(p - mean)});
  float best_area = std::numeric_limits<float>::infinity(), best_turn = 0;
  Eigen::Vector2f best_lo = Eigen::Vector2f::Zero(), best_hi = Eigen::Vector2f::Zero();
  for (int deg = 0; deg < 90; ++deg) {
    const float t = static_cast<float>(deg * M_PI / 180.0), c = std::cos(t), s = std::sin(t);
    Eigen::Vector2f lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
    for (const auto& x : q) {
      const Eigen::Vector2f r(c * x.x() + s * x.y(), -s * x.x() + c * x.y());
      lo = lo.cwiseMin(r);
      hi = hi.cwiseMax(r);
    }
    const float area = (hi - lo).prod();
    if (area < best_area) {
      best_area = area;
      best_turn = t;
      best_lo = lo;
      best_hi = hi;
    }
  }
  const float c = std::cos(best_turn), s = std::sin(best_turn);
  Eigen::Vector3f x = c * a + s * b;
  const Eigen::Vector3f y = -s * a + c * b;
  const Eigen::Vector2f mid = 0.5f * (best_lo + best_hi), side = best_hi - best_lo;
  out.length = side.x();
  out.width = side.y();
  if (out.width > out.length) {
    std::swap(out.length, out.width);
    x = y;
  }
  out.F.linear().col(0) = x;
  out.F.linear().col(1) = n.cross(x);
  out.F.linear().col(2) = n;
  out.F.translation() = mean + mid.x() * (c * a + s * b) + mid.y() * y;
  return out;
}

std::vector<PlanarRegion> ModelFaces(const std::vector<OrientedPoint>& dense, double diameter) {
  const float tol = 0.005f * static_cast<float>(diameter);
  std::vector<PlanarRegion> faces;
  std::vector<bool> taken(dense.size(), false);
  const float cos_max = std::cos(static_cast<float>(5.0 * M_PI / 180.0));
  const auto member = [&](const OrientedPoint& seed, std::size_t j) {
    return !taken[j] && seed.n.dot(dense[j].n) > cos_max && std::abs(seed.n.dot(dense[j].p - seed.p)) < tol;
  };
  const std::size_t least = std::max<std::size_t>(3, dense.size() / 200);  // 2%, of every 4th.
  for (;;) {
    std::size_t best = 0, best_seed = 0;
    for (std::size_t i = 0; i < dense.size(); i += 64) {
      if (taken[i]) continue;
      std::size_t n = 0;
      for (std::size_t j = 0; j < dense.size(); j += 4) n += member(dense[i], j);
      if (n > best) {
        best = n;
        best_seed = i;
      }
    }
    if (best < least) break;
    const OrientedPoint seed = dense[best_seed];
    std::vector<Eigen::Vector3f> points;
    Eigen::Vector3f n = Eigen::Vector3f::Zero();
    for (std::size_t j = 0; j < dense.size(); ++j) {
      if (!member(seed, j)) continue;
      taken[j] = true;
      points.push_back(dense[j].p);
      n += dense[j].n;
    }
    faces.push_back(FitRegion(points, n.normalized()));
  }
  return faces;
}

namespace {

// PlanarRegions' merging (see there): `regions` partition the points on `grid` (gw x gh, point
// index or -1); the merged regions of at least `least` points.
std::vector<CoplanarGroup> MergeCoplanar(std::vector<std::vector<std::size_t>> regions,
                                         const std::vector<OrientedPoint>& points,
                                         const std::vector<std::int32_t>& grid, int gw, int gh, float tol,
                                         std::size_t least) {
  // Each region's moments, from which the plane of any union follows, and its plane's normal
  // (fitted when the region is made or grows).
  struct Moments {
    double n = 0;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum_normals = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    void Add(const Moments& o) {
      n += o.n;
      sum += o.sum;
      sum_normals += o.sum_normals;
      outer += o.outer;
    }
    // Fits `normal`: the least-squares plane's (towards the points' normals); returns the RMS
    // distance from that plane.
    double Fit() {
      const Eigen::Vector3d c = sum / n;
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(outer / n - c * c.transpose());
      normal = eig.eigenvectors().col(0);
      if (normal.dot(sum_normals) < 0) normal = -normal;
      return std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
    }
  };
  std::vector<int> label(points.size(), -1);
  std::vector<Moments> moments(regions.size());
  std::vector<int> parent(regions.size());
  for (std::size_t r = 0; r < regions.size(); ++r) {
    parent[r] = static_cast<int>(r);
    for (std::size_t i : regions[r]) {
      label[i] = static_cast<int>(r);
      const Eigen::Vector3d p = points[i].p.cast<double>();
      moments[r].n += 1;
      moments[r].sum += p;
      moments[r].sum_normals += points[i].n.cast<double>();
      moments[r].outer += p * p.transpose();
    }
    moments[r].Fit();
  }
  const auto root = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    }
    return x;
  };
  const double rms_max = 0.3 * tol, cos_max = std::cos(10.0 * M_PI / 180.0);
  for (bool merged = true; merged;) {
    merged = false;
    for (int v = 0; v < gh; ++v) {
      for (int u = 0; u < gw; ++u) {
        const std::int32_t i = grid[static_cast<std::size_t>(v) * gw + static_cast<std::size_t>(u)];
        if (i < 0) continue;
        for (const auto& [du, dv] : {std::pair{1, 0}, std::pair{0, 1}}) {
          if (u + du >= gw || v + dv >= gh) continue;
          const std::int32_t j = grid[static_cast<std::size_t>(v + dv) * gw + static_cast<std::size_t>(u + du)];
          if (j < 0) continue;
          const int a = root(label[static_cast<std::size_t>(i)]), b = root(label[static_cast<std::size_t>(j)]);
          if (a == b) continue;
          const Moments &ma = moments[static_cast<std::size_t>(a)], &mb = moments[static_cast<std::size_t>(b)];
          Moments both = ma;
          both.Add(mb);
          if (both.Fit() > rms_max) continue;
          if (ma.n >= 10 && mb.n >= 10 && ma.normal.dot(mb.normal) < cos_max) continue;
          parent[static_cast<std::size_t>(b)] = a;
          moments[static_cast<std::size_t>(a)] = both;
          merged = true;
        }
      }
    }
  }
  std::vector<CoplanarGroup> by_root(regions.size());
  for (std::size_t r = 0; r < regions.size(); ++r) {
    CoplanarGroup& to = by_root[static_cast<std::size_t>(root(static_cast<int>(r)))];
    to.points.insert(to.points.end(), regions[r].begin(), regions[r].end());
    to.parts.push_back(std::move(regions[r]));
  }
  std::vector<CoplanarGroup> out;
  for (CoplanarGroup& g : by_root) {
    if (g.points.size() < least) continue;
    if (g.parts.size() == 1) g.parts.clear();
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace

std::vector<CoplanarGroup> PlanarRegions(const std::vector<OrientedPoint>& points,
                                         const geometry::PinholeIntrinsics& K, int step, float tol, std::size_t least) {
  const int gw = (K.width + step - 1) / step, gh = (K.height + step - 1) / step;
  std::vector<std::int32_t> grid(static_cast<std::size_t>(gw) * gh, -1);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d uv = K.Project(points[i].p.cast<double>());
    const long u = std::lround(uv.x()) / step, v = std::lround(uv.y()) / step;
    if (u < 0 || v < 0 || u >= gw || v >= gh) continue;
    grid[static_cast<std::size_t>(v) * gw + static_cast<std::size_t>(u)] = static_cast<std::int32_t>(i);
  }
  const float cos_max = std::cos(static_cast<float>(15.0 * M_PI / 180.0));
  std::vector<bool> visited(grid.size(), false);
  std::vector<std::vector<std::size_t>> regions;
  std::vector<std::size_t> members, queue;
  for (std::size_t g0 = 0; g0 < grid.size(); ++g0) {
    if (grid[g0] < 0 || visited[g0]) continue;
    visited[g0] = true;
    members.assign(1, static_cast<std::size_t>(grid[g0]));
    queue.assign(1, g0);
    Eigen::Vector3f sum_p = points[members[0]].p, sum_n = points[members[0]].n;
    while (!queue.empty()) {
      const std::size_t g = queue.back();
      queue.pop_back();
      const Eigen::Vector3f mean = sum_p / static_cast<float>(members.size());
      const Eigen::Vector3f n = sum_n.normalized();
      const int gu = static_cast<int>(g % static_cast<std::size_t>(gw));
      const int gv = static_cast<int>(g / static_cast<std::size_t>(gw));
      for (const auto& [du, dv] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        const int nu = gu + du, nv = gv + dv;
        if (nu < 0 || nv < 0 || nu >= gw || nv >= gh) continue;
        const std::size_t ng = static_cast<std::size_t>(nv) * gw + static_cast<std::size_t>(nu);
        if (grid[ng] < 0 || visited[ng]) continue;
        const OrientedPoint& q = points[static_cast<std::size_t>(grid[ng])];
        if (q.n.dot(n) < cos_max || std::abs(n.dot(q.p - mean)) > tol) continue;
        visited[ng] = true;
        members.push_back(static_cast<std::size_t>(grid[ng]));
        queue.push_back(ng);
        sum_p += q.p;
        sum_n += q.n;
      }
    }
    regions.push_back(members);
  }
  return MergeCoplanar(std::move(regions), points, grid, gw, gh, tol, least);
}

}  // namespace internal

}  // namespace binpick::perception
