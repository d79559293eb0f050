#include "binpick/geometry/resting_faces.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <unordered_set>

#include "binpick/geometry/errors.h"

namespace binpick::geometry {

namespace {

void CheckVertices(const TriangleMesh& mesh) {
  if (mesh.vertices.empty()) throw GeometryError("resting faces: the mesh has no vertices");
  for (const auto& v : mesh.vertices) {
    if (!v.allFinite()) throw GeometryError("resting faces: the mesh has a non-finite vertex");
  }
}

struct HullFace {
  int a = 0, b = 0, c = 0;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  double d = 0;
  bool alive = true;
};

HullFace MakeFace(const std::vector<Eigen::Vector3d>& p, int a, int b, int c) {
  HullFace f{a, b, c};
  f.n = (p[static_cast<std::size_t>(b)] - p[static_cast<std::size_t>(a)]).cross(p[static_cast<std::size_t>(c)] - p[static_cast<std::size_t>(a)]);
  const double len = f.n.norm();
  if (len > 0) f.n /= len;
  f.d = f.n.dot(p[static_cast<std::size_t>(a)]);
  return f;
}

// 2D convex hull (Andrew's monotone chain), counter-clockwise, no collinear points.
std::vector<Eigen::Vector2d> Hull2d(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (pts.size() < 3) return pts;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> h(2 * pts.size());
  std::size_t k = 0;
  for (const auto& q : pts) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], q) <= 0) --k;
    h[k++] = q;
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);
  return h;
}

}  // namespace

Eigen::Vector3d CentreOfMass(const TriangleMesh& mesh) {
  CheckVertices(mesh);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices) mean += v;
  mean /= static_cast<double>(mesh.vertices.size());
  // Tetrahedra from the vertices' mean (exact for a closed mesh, and better conditioned than
  // from the origin).
  double volume = 0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[static_cast<std::size_t>(t[0])] - mean;
    const Eigen::Vector3d b = mesh.vertices[static_cast<std::size_t>(t[1])] - mean;
    const Eigen::Vector3d c = mesh.vertices[static_cast<std::size_t>(t[2])] - mean;
    const double v = a.dot(b.cross(c)) / 6.0;
    volume += v;
    moment += v * (a + b + c) / 4.0;
  }
  const double scale = mesh.BoundingBox().sizes().maxCoeff();
  if (!(std::abs(volume) > 1e-9 * scale * scale * scale)) return mean;
  return mean + moment / volume;
}

std::vector<Eigen::Vector3i> ConvexHull(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) return {};
  // One point per micrometre cell (a mesh repeats each vertex for every triangle it is in).
  std::vector<Eigen::Vector3d> p;
  std::vector<int> original;
  {
    std::set<std::array<long long, 3>> seen;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d& q = points[i];
      if (!seen.insert({std::llround(q.x() * 1e6), std::llround(q.y() * 1e6), std::llround(q.z() * 1e6)}).second) continue;
      p.push_back(q);
      original.push_back(static_cast<int>(i));
    }
  }
  if (p.size() < 4) return {};
  Eigen::AlignedBox3d box;
  for (const auto& q : p) box.extend(q);
  const double eps = 1e-12 + 1e-9 * box.sizes().maxCoeff();
  // A first tetrahedron of extreme points.
  std::size_t i0 = 0, i1 = 0, i2 = 0, i3 = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i].x() < p[i0].x()) i0 = i;
  }
  double best = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (const double d = (p[i] - p[i0]).norm(); d > best) best = d, i1 = i;
  }
  if (best <= eps) return {};
  best = 0;
  const Eigen::Vector3d axis = (p[i1] - p[i0]).normalized();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (const double d = (p[i] - p[i0]).cross(axis).norm(); d > best) best = d, i2 = i;
  }
  if (best <= eps) return {};
  best = 0;
  const Eigen::Vector3d normal = (p[i1] - p[i0]).cross(p[i2] - p[i0]).normalized();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (const double d = std::abs((p[i] - p[i0]).dot(normal)); d > best) best = d, i3 = i;
  }
  if (best <= eps) return {};
  std::vector<HullFace> faces;
  const int a = static_cast<int>(i0), b = static_cast<int>(i1), c = static_cast<int>(i2), d = static_cast<int>(i3);
  if ((p[i3] - p[i0]).dot(normal) > 0) {  // d above abc: abc faces away from it reversed.
    faces = {MakeFace(p, a, c, b), MakeFace(p, a, b, d), MakeFace(p, b, c, d), MakeFace(p, c, a, d)};
  } else {
    faces = {MakeFace(p, a, b, c), MakeFace(p, a, d, b), MakeFace(p, b, d, c), MakeFace(p, c, d, a)};
  }
  // The farthest points first: the hull grows quickly and most later points fall inside.
  const Eigen::Vector3d centre = 0.25 * (p[i0] + p[i1] + p[i2] + p[i3]);
  std::vector<std::size_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return (p[x] - centre).squaredNorm() > (p[y] - centre).squaredNorm(); });
  std::vector<std::size_t> visible;
  std::unordered_set<std::uint64_t> edges;
  const auto key = [](int u, int v) { return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(u)) << 32) | static_cast<std::uint32_t>(v); };
  for (const std::size_t i : order) {
    if (i == i0 || i == i1 || i == i2 || i == i3) continue;
    visible.clear();
    for (std::size_t f = 0; f < faces.size(); ++f) {
      if (faces[f].alive && faces[f].n.dot(p[i]) - faces[f].d > eps) visible.push_back(f);
    }
    if (visible.empty()) continue;
    edges.clear();
    for (const std::size_t f : visible) {
      const HullFace& h = faces[f];
      edges.insert(key(h.a, h.b));
      edges.insert(key(h.b, h.c));
      edges.insert(key(h.c, h.a));
    }
    const int q = static_cast<int>(i);
    for (const std::size_t f : visible) {
      HullFace& h = faces[f];
      h.alive = false;
      for (const auto& [u, v] : {std::pair{h.a, h.b}, std::pair{h.b, h.c}, std::pair{h.c, h.a}}) {
        if (edges.count(key(v, u)) == 0) faces.push_back(MakeFace(p, u, v, q));  // A horizon edge.
      }
    }
    // Compact now and then: dead faces are skipped but still scanned.
    if (faces.size() > 4096) faces.erase(std::remove_if(faces.begin(), faces.end(), [](const HullFace& h) { return !h.alive; }), faces.end());
  }
  std::vector<Eigen::Vector3i> out;
  for (const HullFace& h : faces) {
    if (h.alive) out.emplace_back(original[static_cast<std::size_t>(h.a)], original[static_cast<std::size_t>(h.b)], original[static_cast<std::size_t>(h.c)]);
  }
  return out;
}

std::vector<RestingFace> RestingFaces(const TriangleMesh& mesh, double min_margin_m) {
  CheckVertices(mesh);
  const std::vector<Eigen::Vector3i> hull = ConvexHull(mesh.vertices);
  if (hull.empty()) return {};
  const Eigen::Vector3d com = CentreOfMass(mesh);
  const double plane_tol = 1e-6 + 1e-5 * mesh.BoundingBox().sizes().maxCoeff();
  const double cos_tol = std::cos(0.5 * M_PI / 180);
  struct Group {
    Eigen::Vector3d n_sum = Eigen::Vector3d::Zero();  // Area-weighted.
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    double d = 0, area = 0;
    std::vector<int> vertices;
  };
  std::vector<Group> groups;
  for (const auto& t : hull) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d cr = (mesh.vertices[static_cast<std::size_t>(t[1])] - a).cross(mesh.vertices[static_cast<std::size_t>(t[2])] - a);
    const double area = 0.5 * cr.norm();
    if (area <= 0) continue;
    const Eigen::Vector3d n = cr.normalized();
    const double d = n.dot(a);
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& x) { return x.n.dot(n) > cos_tol && std::abs(x.d - d) < plane_tol; });
    if (g == groups.end()) {
      groups.emplace_back();
      g = groups.end() - 1;
    }
    g->n_sum += area * n;
    g->n = g->n_sum.normalized();
    g->area += area;
    g->d = g->n.dot(a);
    for (int k = 0; k < 3; ++k) g->vertices.push_back(t[k]);
  }
  std::vector<RestingFace> out;
  for (const Group& g : groups) {
    // The facet's plane basis, and its vertices and the centre of mass in it.
    const Eigen::Vector3d u = g.n.unitOrthogonal(), v = g.n.cross(u);
    std::vector<Eigen::Vector2d> pts;
    for (const int i : g.vertices) {
      const Eigen::Vector3d& x = mesh.vertices[static_cast<std::size_t>(i)];
      pts.emplace_back(u.dot(x), v.dot(x));
    }
    const std::vector<Eigen::Vector2d> poly = Hull2d(std::move(pts));
    if (poly.size() < 3) continue;
    const Eigen::Vector2d c(u.dot(com), v.dot(com));
    double margin = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const Eigen::Vector2d e = poly[(k + 1) % poly.size()] - poly[k];
      const double len = e.norm();
      if (len <= 0) continue;
      margin = std::min(margin, (e.x() * (c - poly[k]).y() - e.y() * (c - poly[k]).x()) / len);  // Left of a CCW edge: inside.
    }
    if (!(margin >= min_margin_m)) continue;
    RestingFace f;
    f.normal = g.n;
    f.offset_m = g.d;
    f.margin_m = margin;
    f.area_m2 = g.area;
    out.push_back(f);
  }
  std::sort(out.begin(), out.end(), [](const RestingFace& a, const RestingFace& b) { return a.margin_m > b.margin_m; });
  return out;
}

}  // namespace binpick::geometry
