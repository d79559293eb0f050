#include "binpick/perception/symmetry.h"

#include <gtest/gtest.h>

#include <cmath>

#include "binpick/datasets/scenes.h"
#include "binpick/geometry/errors.h"

namespace binpick::perception {
namespace {

// A closed prism of `sides` sides (radius r, height h) along z, centred at `centre`.
geometry::TriangleMesh Prism(int sides, double r, double h, const Eigen::Vector3d& centre) {
  geometry::TriangleMesh m;
  for (int k = 0; k < sides; ++k) {
    const double a = 2 * M_PI * k / sides;
    m.vertices.push_back(centre + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), -h / 2));
    m.vertices.push_back(centre + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), h / 2));
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.push_back(centre + Eigen::Vector3d(0, 0, -h / 2));
  m.vertices.push_back(centre + Eigen::Vector3d(0, 0, h / 2));
  for (int k = 0; k < sides; ++k) {
    const int a0 = 2 * k, a1 = 2 * k + 1, b0 = 2 * ((k + 1) % sides), b1 = b0 + 1;
    m.triangles.emplace_back(a0, b0, b1);
    m.triangles.emplace_back(a0, b1, a1);
    m.triangles.emplace_back(bottom, b0, a0);
    m.triangles.emplace_back(bottom + 1, a1, b1);
  }
  return m;
}

TEST(Symmetry, BoxHasThreeHalfTurns) {
  const SymmetryReport r = DetectSymmetries(datasets::BoxMesh({0.1, 0.06, 0.03}));
  EXPECT_TRUE(r.continuous.empty());
  EXPECT_EQ(r.discrete.size(), 3u);  // Half turns about x, y and z.
  for (const auto& S : r.discrete) EXPECT_NEAR(Eigen::AngleAxisd(S.linear()).angle(), M_PI, 1e-9);
}

TEST(Symmetry, CylinderIsContinuousAboutItsAxisEvenOffCentre) {
  const Eigen::Vector3d centre(0.01, -0.02, 0.03);
  const SymmetryReport r = DetectSymmetries(Prism(96, 0.02, 0.08, centre));
  ASSERT_EQ(r.continuous.size(), 1u);
  EXPECT_GT(std::abs(r.continuous[0].axis.z()), 0.999);
  // The axis passes through the centre.
  const Eigen::Vector3d d = r.continuous[0].offset_m - centre;
  EXPECT_LT((d - d.dot(r.continuous[0].axis) * r.continuous[0].axis).norm(), 1e-6);
  bool described = false;
  for (const auto& line : r.description) described = described || line.rfind("continuous about", 0) == 0;
  EXPECT_TRUE(described);
}

TEST(Symmetry, HexagonalPrismIsSixFold) {
  const SymmetryReport r = DetectSymmetries(Prism(6, 0.03, 0.02, Eigen::Vector3d::Zero()));
  EXPECT_TRUE(r.continuous.empty());
  bool six = false;
  for (const auto& line : r.description) six = six || line.rfind("6-fold", 0) == 0;
  EXPECT_TRUE(six);
  // Six turns about z, times the half turns about the in-plane axes: the dihedral group of 12.
  EXPECT_EQ(r.discrete.size(), 11u);
}

// A nut's half turns about the axes square to its own are found however it lies in its frame:
// the principal axes in that plane (two equal eigenvalues) point anywhere, so the flips are
// searched for in the plane. A hex prism, turned 17 degrees about its axis and
// then tilted: the dihedral group of 12; a cylinder symmetric end to end: continuous and one
// flip; a stepped cylinder: continuous only.
geometry::TriangleMesh Moved(geometry::TriangleMesh m, const Eigen::Isometry3d& X) {
  for (auto& v : m.vertices) v = X * v;
  return m;
}

TEST(Symmetry, FlipsSquareToAnAxisOfHigherOrderAreFoundInThatPlane) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 0.5).normalized()) * Eigen::AngleAxisd(17 * M_PI / 180, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.01, 0.02, -0.005);
  const SymmetryReport nut = DetectSymmetries(Moved(Prism(6, 0.03, 0.02, Eigen::Vector3d::Zero()), X));
  EXPECT_TRUE(nut.continuous.empty());
  ASSERT_EQ(nut.discrete.size(), 11u);
  int flips = 0;
  for (const auto& S : nut.discrete) {
    const Eigen::AngleAxisd aa(S.linear());
    if (std::abs(aa.angle() - M_PI) < 1e-6 && std::abs(aa.axis().dot(X.linear().col(2))) < 0.01) ++flips;
  }
  EXPECT_EQ(flips, 6);

  const SymmetryReport pin = DetectSymmetries(Moved(Prism(96, 0.02, 0.08, Eigen::Vector3d::Zero()), X));
  ASSERT_EQ(pin.continuous.size(), 1u);
  ASSERT_EQ(pin.discrete.size(), 1u);
  EXPECT_NEAR(Eigen::AngleAxisd(pin.discrete[0].linear()).angle(), M_PI, 1e-6);
  EXPECT_LT(std::abs(Eigen::AngleAxisd(pin.discrete[0].linear()).axis().dot(pin.continuous[0].axis)), 1e-6);

  geometry::TriangleMesh stepped = Prism(96, 0.02, 0.08, Eigen::Vector3d::Zero());
  const geometry::TriangleMesh head = Prism(96, 0.03, 0.01, Eigen::Vector3d(0, 0, 0.045));
  const int base = static_cast<int>(stepped.vertices.size());
  stepped.vertices.insert(stepped.vertices.end(), head.vertices.begin(), head.vertices.end());
  for (const auto& t : head.triangles) stepped.triangles.emplace_back(t + Eigen::Vector3i::Constant(base));
  const SymmetryReport bolt = DetectSymmetries(Moved(stepped, X));
  EXPECT_EQ(bolt.continuous.size(), 1u);
  EXPECT_TRUE(bolt.discrete.empty());
}

TEST(Symmetry, AnAsymmetricPartHasNone) {
  geometry::TriangleMesh box = datasets::BoxMesh({0.1, 0.06, 0.03});
  geometry::TriangleMesh bump = datasets::BoxMesh({0.02, 0.02, 0.02});
  const int base = static_cast<int>(box.vertices.size());
  for (const auto& v : bump.vertices) box.vertices.push_back(v + Eigen::Vector3d(0.035, 0.015, 0.025));
  for (const auto& t : bump.triangles) box.triangles.emplace_back(t + Eigen::Vector3i::Constant(base));
  const SymmetryReport r = DetectSymmetries(box);
  EXPECT_TRUE(r.continuous.empty());
  EXPECT_TRUE(r.discrete.empty());
  EXPECT_THROW(DetectSymmetries(geometry::TriangleMesh{}), geometry::GeometryError);
}

}  // namespace
}  // namespace binpick::perception
