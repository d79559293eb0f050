#include <array>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

Rendering PoseEstimator::Impl::Render(const Eigen::Isometry3f& X, const geometry::PinholeIntrinsics& K) const {
  Rendering r;
  std::vector<float>& zbuf = r.z;
  int &u0 = r.u0, &v0 = r.v0, &u1 = r.u1, &v1 = r.v1;
  const float inf = std::numeric_limits<float>::infinity();
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  u0 = K.width;
  v0 = K.height;
  u1 = -1;
  v1 = -1;
  if (!mesh_triangles.empty()) {
    // Project every vertex once: (u, v, z).
    std::vector<Eigen::Vector3f> q(mesh_vertices.size());
    for (std::size_t i = 0; i < mesh_vertices.size(); ++i) {
      const Eigen::Vector3f p = X * mesh_vertices[i];
      q[i] = Eigen::Vector3f(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy, p.z());
      if (p.z() > 0) {
        u0 = std::min(u0, static_cast<int>(std::floor(q[i].x())));
        v0 = std::min(v0, static_cast<int>(std::floor(q[i].y())));
        u1 = std::max(u1, static_cast<int>(std::ceil(q[i].x())) + 1);
        v1 = std::max(v1, static_cast<int>(std::ceil(q[i].y())) + 1);
      }
    }
    u0 = std::max(u0 - 1, 0);
    v0 = std::max(v0 - 1, 0);
    u1 = std::min(u1 + 1, K.width);
    v1 = std::min(v1 + 1, K.height);
    if (u1 <= u0 || v1 <= v0) {
      u1 = u0;
      v1 = v0;
      zbuf.clear();
      return r;
    }
    const int bw = u1 - u0;
    zbuf.assign(static_cast<std::size_t>(bw) * (v1 - v0), inf);
    for (const auto& t : mesh_triangles) {
      const Eigen::Vector3f& a = q[static_cast<std::size_t>(t[0])];
      const Eigen::Vector3f& b = q[static_cast<std::size_t>(t[1])];
      const Eigen::Vector3f& c = q[static_cast<std::size_t>(t[2])];
      if (!(a.z() > 0 && b.z() > 0 && c.z() > 0)) continue;
      // Signed area in the image (y down): counter-clockwise outward faces seen from the front
      // come out negative.
      const float area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
      if (!(area < 0)) continue;  // Back face or degenerate.
      const int tu0 = std::max(u0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
      const int tu1 = std::min(u1 - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
      const int tv0 = std::max(v0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
      const int tv1 = std::min(v1 - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
      if (tu0 > tu1 || tv0 > tv1) continue;
      const float inv = 1.0f / area;
      const float iza = 1.0f / a.z(), izb = 1.0f / b.z(), izc = 1.0f / c.z();
      // Rows of a narrow triangle are scanned whole; a wide one's are cut to their span: where
      // the row crosses the edges, a pixel wider each side (CAD meshes are full of long thin
      // triangles, whose bounding boxes are mostly empty). The weights below decide each pixel
      // in it, so the span need only hold every pixel inside.
      const bool narrow = tu1 - tu0 < 8;
      struct Edge {
        float y0 = 1, y1 = 0;  // Rows from, to (as set, none).
        float x0 = 0, slope = 0;  // x at y0, dx / dy.
      };
      std::array<Edge, 3> edges;
      if (!narrow) {
        const std::array<std::pair<const Eigen::Vector3f*, const Eigen::Vector3f*>, 3> sides{
            std::pair{&a, &b}, std::pair{&b, &c}, std::pair{&c, &a}};
        for (std::size_t k = 0; k < 3; ++k) {
          const Eigen::Vector3f& P = sides[k].first->y() <= sides[k].second->y() ? *sides[k].first : *sides[k].second;
          const Eigen::Vector3f& Q = &P == sides[k].first ? *sides[k].second : *sides[k].first;
          const float dy = Q.y() - P.y();
          // A level edge's ends are the other two edges' ends: they hold its row's span.
          if (dy > 0) edges[k] = {P.y(), Q.y(), P.x(), (Q.x() - P.x()) / dy};
        }
      }
      for (int v = tv0; v <= tv1; ++v) {
        int su0 = tu0, su1 = tu1;
        if (!narrow) {
          const float y = static_cast<float>(v);
          float lo = std::numeric_limits<float>::infinity(), hi = -lo;
          for (const Edge& e : edges) {
            if (y < e.y0 || y > e.y1) continue;
            const float x = e.x0 + (y - e.y0) * e.slope;
            lo = std::min(lo, x);
            hi = std::max(hi, x);
          }
          if (lo <= hi) {
            su0 = std::max(tu0, static_cast<int>(std::floor(lo)) - 1);
            su1 = std::min(tu1, static_cast<int>(std::ceil(hi)) + 1);
          }
        }
        // Without a branch per pixel, so that the loop is vectorised: every pixel of the span
        // is written, those outside the triangle with their own depth.
        const float py = static_cast<float>(v);
        float* row = zbuf.data() + static_cast<std::size_t>(v - v0) * bw;
        for (int u = su0; u <= su1; ++u) {
          const float px = static_cast<float>(u);
          // Barycentric weights; pixel centres on an edge belong to the triangle.
          const float wa = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) * inv;
          const float wb = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) * inv;
          const float wc = 1.0f - wa - wb;
          const bool inside = !(wa < 0) && !(wb < 0) && !(wc < 0);
          const float z = 1.0f / (wa * iza + wb * izb + wc * izc);  // Perspective-correct.
          float& cell = row[u - u0];
          cell = inside ? std::min(cell, z) : cell;
        }
      }
    }
    return r;
  }
  std::vector<std::array<float, 3>> splats;  // u, v, z
  for (const auto& mp : dense_model) {
    const Eigen::Vector3f p = X * mp.p;
    if ((X.linear() * mp.n).dot(p) >= 0 || p.z() <= 0) continue;
    const float u = fx * p.x() / p.z() + cx, v = fy * p.y() / p.z() + cy;
    if (!(u > -1 && v > -1 && u < K.width && v < K.height)) continue;
    splats.push_back({u, v, p.z()});
  }
  zbuf.clear();
  if (splats.empty()) {
    u0 = v0 = u1 = v1 = 0;
    return r;
  }
  for (const auto& sp : splats) {
    u0 = std::min(u0, static_cast<int>(sp[0]) - 3);
    v0 = std::min(v0, static_cast<int>(sp[1]) - 3);
    u1 = std::max(u1, static_cast<int>(sp[0]) + 4);
    v1 = std::max(v1, static_cast<int>(sp[1]) + 4);
  }
  u0 = std::max(u0, 0);
  v0 = std::max(v0, 0);
  u1 = std::min(u1, K.width);
  v1 = std::min(v1, K.height);
  const int bw = u1 - u0;
  zbuf.assign(static_cast<std::size_t>(bw) * (v1 - v0), inf);
  for (const auto& sp : splats) {
    // Cover the sample's share of the surface, no more: an oversized splat spills past the
    // outline onto the background and reads as "seen through".
    const int half = std::clamp(static_cast<int>(0.5 * K.fx * sample_spacing / sp[2] + 0.5), 0, 3);
    const int cu = static_cast<int>(std::lround(sp[0])), cv = static_cast<int>(std::lround(sp[1]));
    for (int v = std::max(cv - half, v0); v <= std::min(cv + half, v1 - 1); ++v) {
      for (int u = std::max(cu - half, u0); u <= std::min(cu + half, u1 - 1); ++u) {
        float& z = zbuf[static_cast<std::size_t>(v - v0) * bw + (u - u0)];
        z = std::min(z, sp[2]);
      }
    }
  }
  return r;
}

}  // namespace binpick::perception
