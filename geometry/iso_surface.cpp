#include "binpick/geometry/iso_surface.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "binpick/geometry/parallel.h"

namespace binpick::geometry {

namespace {

constexpr int kBlock = 8;  // Cells per block edge.

// Kuhn's six tetrahedra of a cube along its diagonal 0-7; corner c of the cube is at
// (c & 1, (c >> 1) & 1, (c >> 2) & 1).
constexpr std::array<std::array<int, 4>, 6> kTets{{{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}}};

// A grid edge: its two grid points' ids (each under 2^31), the lower in the high half.
using EdgeKey = std::uint64_t;

struct BlockMesh {
  std::vector<std::array<EdgeKey, 3>> triangles;                 // Per triangle, the edges its vertices lie on.
  std::vector<std::pair<EdgeKey, Eigen::Vector3d>> vertices;     // Each edge crossed, first seen here, and where.
};

// A vertex of a triangle under construction: its edge and position.
struct Crossing {
  EdgeKey key = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

}  // namespace

TriangleMesh MeshFromDistance(const std::function<double(const Eigen::Vector3d&)>& f, const Eigen::AlignedBox3d& bounds,
                              double cell_m) {
  if (!(cell_m > 0 && std::isfinite(cell_m))) throw GeometryError("iso surface: the cell must be positive and finite");
  if (bounds.isEmpty() || !bounds.min().allFinite() || !bounds.max().allFinite()) {
    throw GeometryError("iso surface: the bounds are empty or not finite");
  }
  const Eigen::Vector3d origin = bounds.min() - Eigen::Vector3d::Constant(2 * cell_m);
  std::array<std::int64_t, 3> cells{};
  for (int a = 0; a < 3; ++a) {
    cells[a] = static_cast<std::int64_t>(std::ceil(bounds.sizes()[a] / cell_m)) + 4;
    cells[a] = (cells[a] + kBlock - 1) / kBlock * kBlock;
  }
  const std::int64_t nx = cells[0] + 1, ny = cells[1] + 1, nz = cells[2] + 1;
  if (static_cast<double>(nx) * static_cast<double>(ny) * static_cast<double>(nz) > 2147483648.0) {
    throw GeometryError("iso surface: the grid would have more than 2^31 points; use a larger cell");
  }
  const auto id = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return static_cast<std::uint64_t>(i + nx * (j + ny * k)); };
  const auto point = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return Eigen::Vector3d(origin + cell_m * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)));
  };
  const std::int64_t bx = cells[0] / kBlock, by = cells[1] / kBlock, bz = cells[2] / kBlock;
  const auto blocks = static_cast<std::size_t>(bx * by * bz);
  const double reach = 0.5 * std::sqrt(3.0) * kBlock * cell_m + cell_m;
  std::vector<BlockMesh> meshed(blocks);
  ParallelFor(blocks, [&](std::size_t b) {
    const auto bi = static_cast<std::int64_t>(b) % bx, bj = (static_cast<std::int64_t>(b) / bx) % by,
               bk = static_cast<std::int64_t>(b) / (bx * by);
    const std::int64_t i0 = bi * kBlock, j0 = bj * kBlock, k0 = bk * kBlock;
    const Eigen::Vector3d centre = point(i0, j0, k0) + Eigen::Vector3d::Constant(0.5 * kBlock * cell_m);
    const double fc = f(centre);
    if (std::isfinite(fc) && std::abs(fc) > reach) return;
    // The block's grid values; exactly zero counts as just outside, so that no crossing sits on a
    // grid point.
    constexpr int kN = kBlock + 1;
    std::array<double, kN * kN * kN> value{};
    for (int k = 0; k < kN; ++k) {
      for (int j = 0; j < kN; ++j) {
        for (int i = 0; i < kN; ++i) {
          double v = f(point(i0 + i, j0 + j, k0 + k));
          if (!std::isfinite(v)) v = 1.0;  // Nothing measurable there: outside.
          if (v == 0.0) v = 1e-12;
          value[static_cast<std::size_t>(i + kN * (j + kN * k))] = v;
        }
      }
    }
    BlockMesh& out = meshed[b];
    std::unordered_set<EdgeKey> seen;
    for (int k = 0; k < kBlock; ++k) {
      for (int j = 0; j < kBlock; ++j) {
        for (int i = 0; i < kBlock; ++i) {
          std::array<double, 8> fv{};
          std::array<std::uint64_t, 8> gid{};
          std::array<Eigen::Vector3d, 8> gp;
          bool in = false, outside = false;
          for (int c = 0; c < 8; ++c) {
            const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
            fv[c] = value[static_cast<std::size_t>((i + di) + kN * ((j + dj) + kN * (k + dk)))];
            gid[c] = id(i0 + i + di, j0 + j + dj, k0 + k + dk);
            gp[c] = point(i0 + i + di, j0 + j + dj, k0 + k + dk);
            (fv[c] < 0 ? in : outside) = true;
          }
          if (!in || !outside) continue;
          const auto vertex = [&](int a, int c) {
            // The crossing on edge a-c (a inside, c outside, or the other way round), from the
            // lower id's end, so that both blocks sharing the edge compute it alike.
            const int lo = gid[a] < gid[c] ? a : c, hi = lo == a ? c : a;
            const double t = std::clamp(fv[lo] / (fv[lo] - fv[hi]), 1e-3, 1 - 1e-3);
            const Crossing x{(gid[lo] << 32) | gid[hi], gp[lo] + t * (gp[hi] - gp[lo])};
            if (seen.insert(x.key).second) out.vertices.emplace_back(x.key, x.p);
            return x;
          };
          const auto emit = [&](const Crossing& a, const Crossing& b2, const Crossing& c, const Eigen::Vector3d& towards_outside) {
            if ((b2.p - a.p).cross(c.p - a.p).dot(towards_outside) < 0) out.triangles.push_back({a.key, c.key, b2.key});
            else out.triangles.push_back({a.key, b2.key, c.key});
          };
          for (const auto& tet : kTets) {
            std::array<int, 4> inside{}, outs{};
            int n_in = 0, n_out = 0;
            for (int c : tet) (fv[c] < 0 ? inside[n_in++] : outs[n_out++]) = c;
            if (n_in == 0 || n_out == 0) continue;
            if (n_in == 1 || n_out == 1) {
              const bool lone_inside = n_in == 1;
              const int lone = lone_inside ? inside[0] : outs[0];
              const std::array<int, 3> others = lone_inside ? std::array<int, 3>{outs[0], outs[1], outs[2]}
                                                            : std::array<int, 3>{inside[0], inside[1], inside[2]};
              const Eigen::Vector3d dir = lone_inside ? Eigen::Vector3d(gp[others[0]] - gp[lone]) : Eigen::Vector3d(gp[lone] - gp[others[0]]);
              const Crossing x0 = vertex(lone, others[0]), x1 = vertex(lone, others[1]), x2 = vertex(lone, others[2]);
              emit(x0, x1, x2, dir);
            } else {
              // Two in (a, b), two out (c, d): the quad a-c, a-d, b-d, b-c.
              const int a = inside[0], b2 = inside[1], c = outs[0], d = outs[1];
              const Eigen::Vector3d dir = gp[c] - gp[a];
              const Crossing ac = vertex(a, c), ad = vertex(a, d), bd = vertex(b2, d), bc = vertex(b2, c);
              emit(ac, ad, bd, dir);
              emit(ac, bd, bc, dir);
            }
          }
        }
      }
    }
  });
  TriangleMesh mesh;
  std::unordered_map<EdgeKey, int> index;
  for (const BlockMesh& b : meshed) {
    for (const auto& [key, p] : b.vertices) {
      if (index.emplace(key, static_cast<int>(mesh.vertices.size())).second) mesh.vertices.push_back(p);
    }
  }
  for (const BlockMesh& b : meshed) {
    for (const auto& t : b.triangles) mesh.triangles.emplace_back(index.at(t[0]), index.at(t[1]), index.at(t[2]));
  }
  return mesh;
}

bool IsWatertight(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) return false;
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return false;
    for (int e = 0; e < 3; ++e) {
      if (++directed[{t[e], t[(e + 1) % 3]}] > 1) return false;
    }
  }
  for (const auto& [edge, n] : directed) {
    const auto back = directed.find({edge.second, edge.first});
    if (back == directed.end() || back->second != n) return false;
  }
  return true;
}

double SignedVolume(const TriangleMesh& mesh) {
  double v = 0.0;
  for (const auto& t : mesh.triangles) v += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]])) / 6.0;
  return v;
}

}  // namespace binpick::geometry
