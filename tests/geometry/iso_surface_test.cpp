#include "binpick/geometry/iso_surface.h"

#include <cmath>

#include <gtest/gtest.h>

#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"

namespace binpick::geometry {
namespace {

double Sphere(const Eigen::Vector3d& p) { return p.norm() - 0.02; }

double BoxDistance(const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = p.cwiseAbs() - Eigen::Vector3d(0.03, 0.02, 0.01);
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

TEST(IsoSurface, ASphereIsClosedWoundOutwardAndHasItsVolume) {
  const TriangleMesh m = MeshFromDistance(Sphere, Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.021), Eigen::Vector3d::Constant(0.021)), 0.001);
  ASSERT_FALSE(m.triangles.empty());
  EXPECT_TRUE(IsWatertight(m));
  const double exact = 4.0 / 3.0 * M_PI * std::pow(0.02, 3);
  EXPECT_NEAR(SignedVolume(m), exact, 0.01 * exact);
  // Every vertex lies on the sphere to well within a cell.
  for (const auto& v : m.vertices) EXPECT_NEAR(v.norm(), 0.02, 2e-4);
  // Outward: each triangle's normal points away from the centre.
  for (std::size_t i = 0; i < m.triangles.size(); ++i) EXPECT_GT(m.TriangleNormal(i).dot(m.vertices[m.triangles[i][0]]), 0);
}

TEST(IsoSurface, ABoxsFacesArePlanarAndItsVolumeNearlyExact) {
  const TriangleMesh m = MeshFromDistance(BoxDistance, Eigen::AlignedBox3d(Eigen::Vector3d(-0.03, -0.02, -0.01), Eigen::Vector3d(0.03, 0.02, 0.01)), 0.0007);
  EXPECT_TRUE(IsWatertight(m));
  // The corners are cut off by under a cell; the faces are exact.
  EXPECT_NEAR(SignedVolume(m), 0.06 * 0.04 * 0.02, 0.02 * 0.06 * 0.04 * 0.02);
  int on_top = 0;
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    if (m.TriangleNormal(i).z() > 0.999) {
      ++on_top;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(m.vertices[m.triangles[i][k]].z(), 0.01, 1e-12);
    }
  }
  EXPECT_GT(on_top, 100);
}

TEST(IsoSurface, TheSameMeshForAnyThreadCount) {
  const auto make = [] {
    return MeshFromDistance([](const Eigen::Vector3d& p) { return std::max(Sphere(p), -BoxDistance(p + Eigen::Vector3d(0.02, 0, 0))); },
                            Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.021), Eigen::Vector3d::Constant(0.021)), 0.0009);
  };
  SetThreadCount(1);
  const TriangleMesh one = make();
  SetThreadCount(3);
  const TriangleMesh three = make();
  SetThreadCount(0);
  EXPECT_TRUE(IsWatertight(one));
  ASSERT_EQ(one.vertices.size(), three.vertices.size());
  ASSERT_EQ(one.triangles.size(), three.triangles.size());
  for (std::size_t i = 0; i < one.vertices.size(); ++i) EXPECT_EQ(one.vertices[i], three.vertices[i]);
  for (std::size_t i = 0; i < one.triangles.size(); ++i) EXPECT_EQ(one.triangles[i], three.triangles[i]);
}

TEST(IsoSurface, WatertightnessIsJudgedAndBadInputRefused) {
  const TriangleMesh m = MeshFromDistance(Sphere, Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.021), Eigen::Vector3d::Constant(0.021)), 0.002);
  ASSERT_TRUE(IsWatertight(m));
  TriangleMesh open = m;
  open.triangles.pop_back();
  EXPECT_FALSE(IsWatertight(open));
  TriangleMesh flipped = m;
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  EXPECT_FALSE(IsWatertight(flipped));
  TriangleMesh inside_out = m;
  for (auto& t : inside_out.triangles) std::swap(t[1], t[2]);
  EXPECT_TRUE(IsWatertight(inside_out));
  EXPECT_LT(SignedVolume(inside_out), 0);
  EXPECT_FALSE(IsWatertight(TriangleMesh{}));
  // Nothing inside: no surface.
  EXPECT_TRUE(MeshFromDistance([](const Eigen::Vector3d&) { return 1.0; }, Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones() * 0.01), 0.001).triangles.empty());
  const Eigen::AlignedBox3d box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  EXPECT_THROW((void)MeshFromDistance(Sphere, box, 0.0), GeometryError);
  EXPECT_THROW((void)MeshFromDistance(Sphere, box, std::nan("")), GeometryError);
  EXPECT_THROW((void)MeshFromDistance(Sphere, Eigen::AlignedBox3d(), 0.001), GeometryError);
  EXPECT_THROW((void)MeshFromDistance(Sphere, Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones() * 10), 0.001), GeometryError);
}

}  // namespace
}  // namespace binpick::geometry
