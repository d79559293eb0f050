#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "binpick/geometry/iso_surface.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/mesh.h"
#include "binpick/geometry/resting_faces.h"

namespace binpick::geometry {
namespace {

// A closed prism: the polygon `base` (counter-clockwise in x, z) extruded from y = 0 to y = depth.
TriangleMesh Prism(const std::vector<Eigen::Vector2d>& base, double depth) {
  TriangleMesh m;
  const int n = static_cast<int>(base.size());
  for (const auto& p : base) m.vertices.emplace_back(p.x(), 0, p.y());
  for (const auto& p : base) m.vertices.emplace_back(p.x(), depth, p.y());
  // Counter-clockwise in (x, z) seen from -y... the y = 0 cap faces -y.
  for (int i = 1; i + 1 < n; ++i) {
    m.triangles.emplace_back(0, i, i + 1);
    m.triangles.emplace_back(n, n + i + 1, n + i);
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.triangles.emplace_back(i, n + i, j);
    m.triangles.emplace_back(j, n + i, n + j);
  }
  return m;
}

TriangleMesh Box(const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
  TriangleMesh m = Prism({{-0.5 * size.x(), -0.5 * size.z()}, {0.5 * size.x(), -0.5 * size.z()}, {0.5 * size.x(), 0.5 * size.z()},
                          {-0.5 * size.x(), 0.5 * size.z()}},
                         size.y());
  for (auto& v : m.vertices) v += centre - Eigen::Vector3d(0, 0.5 * size.y(), 0);
  return m;
}

TEST(CentreOfMass, OfABoxIsItsCentreAndOfAFlatMeshTheVerticesMean) {
  const TriangleMesh box = Box({0.1, 0.06, 0.02}, {0.3, -0.2, 0.05});
  ASSERT_GT(SignedVolume(box), 0) << "the test's box must be wound outward";
  EXPECT_LT((CentreOfMass(box) - Eigen::Vector3d(0.3, -0.2, 0.05)).norm(), 1e-12);
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {0.3, 0, 0}, {0, 0.3, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_LT((CentreOfMass(flat) - Eigen::Vector3d(0.1, 0.1, 0)).norm(), 1e-12);
  // A solid with its mass off the bounding box's centre: an L of two boxes.
  TriangleMesh l = Box({0.1, 0.02, 0.02}, {0.05, 0, 0});
  const TriangleMesh up = Box({0.02, 0.02, 0.08}, {0.01, 0, 0.05});
  const int n = static_cast<int>(l.vertices.size());
  l.vertices.insert(l.vertices.end(), up.vertices.begin(), up.vertices.end());
  for (auto t : up.triangles) l.triangles.push_back(t + Eigen::Vector3i::Constant(n));
  // Volumes 4e-5 at x = 0.05 and 3.2e-5 at x = 0.01.
  EXPECT_NEAR(CentreOfMass(l).x(), (4e-5 * 0.05 + 3.2e-5 * 0.01) / 7.2e-5, 1e-9);
}

TEST(ConvexHull, EnclosesEveryPointAndHasEulersFaceCount) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 400; ++i) pts.push_back(0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());  // On a sphere.
  for (int i = 0; i < 400; ++i) pts.push_back(0.03 * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());  // Inside.
  const std::vector<Eigen::Vector3i> hull = ConvexHull(pts);
  std::set<int> used;
  for (const auto& t : hull) {
    const Eigen::Vector3d n = (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]).normalized();
    for (const auto& p : pts) ASSERT_LE(n.dot(p - pts[t[0]]), 1e-9);
    for (int k = 0; k < 3; ++k) used.insert(t[k]);
  }
  // Every sphere point is a hull vertex, no inner one is; a closed triangulated hull of V
  // vertices has 2V - 4 triangles.
  EXPECT_EQ(used.size(), 400u);
  for (int i : used) EXPECT_LT(i, 400);
  EXPECT_EQ(hull.size(), 2 * used.size() - 4);
}

TEST(ConvexHull, OfPointsOnAPlaneIsEmpty) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 50; ++i) pts.emplace_back(std::cos(i), std::sin(3 * i), 0.2);
  EXPECT_TRUE(ConvexHull(pts).empty());
  EXPECT_TRUE(ConvexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}).empty());
}

TEST(RestingFaces, ABoxRestsOnEachOfItsSixFacesWithHalfItsShorterSideToSpare) {
  const TriangleMesh box = Box({0.1, 0.06, 0.02}, {0.01, 0.02, 0.03});
  const std::vector<RestingFace> faces = RestingFaces(box);
  ASSERT_EQ(faces.size(), 6u);
  // Steadiest first: the two large faces (0.1 x 0.06: 30 mm to the nearer edge), then the
  // four others (10 mm: half the 20 mm thickness).
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(std::abs(faces[k].normal.z()), 1.0, 1e-9);
    EXPECT_NEAR(faces[k].margin_m, 0.03, 1e-9);
    EXPECT_NEAR(faces[k].area_m2, 0.006, 1e-9);
  }
  for (int k = 2; k < 6; ++k) EXPECT_NEAR(faces[k].margin_m, 0.01, 1e-9);
  for (const auto& f : faces) {
    // The plane touches the box: the farthest vertex along the normal lies on it.
    double far = -1;
    for (const auto& v : box.vertices) far = std::max(far, f.normal.dot(v));
    EXPECT_NEAR(far, f.offset_m, 1e-12);
  }
  EXPECT_EQ(RestingFaces(box, 0.02).size(), 2u);
}

TEST(RestingFaces, AFaceOverWhichTheCentreOfMassDoesNotLieIsNoRestingFace) {
  // An obtuse triangle extruded: the short side next to the obtuse corner tips over.
  const TriangleMesh prism = Prism({{0, 0}, {0.1, 0}, {0.12, 0.03}}, 0.05);
  ASSERT_GT(SignedVolume(prism), 0);
  const std::vector<RestingFace> faces = RestingFaces(prism);
  EXPECT_EQ(faces.size(), 4u);  // Two triangles, the long sides.
  const Eigen::Vector3d tipping = Eigen::Vector3d(0.03, 0, -0.02).normalized();  // Outward normal of (0.1,0)-(0.12,0.03).
  for (const auto& f : faces) EXPECT_LT(f.normal.dot(tipping), 0.99) << f.normal.transpose();
}

TEST(RestingFaces, BadMeshesGetAClearErrorAndAFlatOneNoFaces) {
  EXPECT_THROW((void)RestingFaces(TriangleMesh{}), GeometryError);
  TriangleMesh bad = Box({0.1, 0.1, 0.1}, {0, 0, 0});
  bad.vertices[3].x() = std::nan("");
  EXPECT_THROW((void)RestingFaces(bad), GeometryError);
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {0.3, 0, 0}, {0, 0.3, 0}, {0.3, 0.3, 0}};
  flat.triangles = {{0, 1, 2}, {1, 3, 2}};
  EXPECT_TRUE(RestingFaces(flat).empty());
}

}  // namespace
}  // namespace binpick::geometry
