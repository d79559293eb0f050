#include "binpick/grasp/grasp_generation.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "binpick/module/spec/error.h"
#include "tests/grasp/test_meshes.h"

namespace binpick::grasp {
namespace {

using test::Box;
using test::Prism;

TEST(GraspGeneration, AMeshIsCheckedOutwardByItsOwnSampling) {
  // The helpers' winding: sampled normals point away from the centre.
  for (const auto& mesh : {Box({0.06, 0.03, 0.02}), Prism(48, 0.02, 0.1)}) {
    const geometry::PointCloud s = geometry::SampleSurface(mesh, 200, 3);
    for (std::size_t i = 0; i < s.size(); ++i) EXPECT_GT(s.normals[i].dot(s.points[i]), 0.0f);
  }
}

TEST(GraspGeneration, ABoxIsGraspedAcrossOpposingFacesWithinTheFrictionCone) {
  const geometry::TriangleMesh box = Box({0.06, 0.03, 0.02});
  const ParallelGripper g;
  const auto grasps = GenerateGrasps(box, g);
  ASSERT_GE(grasps.size(), 20u);
  const double cone = std::cos(std::atan(0.5));
  for (const auto& grasp : grasps) {
    const Eigen::Vector3d x = grasp.X_OG.linear().col(0), z = grasp.X_OG.linear().col(2);
    EXPECT_NEAR(x.dot(z), 0.0, 1e-9);
    // The closing line is within the cone of a face normal (the box's faces are axis-aligned).
    EXPECT_GE(x.cwiseAbs().maxCoeff(), cone - 1e-9);
    // The part's extent along the closing direction fits the opening less the clearance.
    const Eigen::Vector3d size(0.06, 0.03, 0.02);
    int axis = 0;
    x.cwiseAbs().maxCoeff(&axis);
    EXPECT_LE(size[axis], grasp.opening_m - 2 * g.clearance_m + 0.002);
    EXPECT_LE(grasp.opening_m, g.stroke_m + 1e-12);
    // The TCP is inside the box, and the open gripper clears it (an independent FCL call).
    EXPECT_TRUE((grasp.X_OG.translation().cwiseAbs().array() <= (size / 2).array() + 1e-9).all());
    EXPECT_FALSE(OpenGripperTouches(box, g, grasp.X_OG, grasp.opening_m));
    EXPECT_GE(grasp.quality, 0.0);
    EXPECT_LE(grasp.quality, 1.0);
  }
  // The check is not vacuous: closed onto the part, the same gripper touches it.
  EXPECT_TRUE(OpenGripperTouches(box, g, grasps.front().X_OG, 0.001));
}

TEST(GraspGeneration, ACylinderIsGraspedAcrossItsDiameterNotAlongItsAxis) {
  // 40 mm across, 100 mm long: along the axis it exceeds the 85 mm stroke.
  const auto grasps = GenerateGrasps(Prism(48, 0.02, 0.1), ParallelGripper{});
  ASSERT_FALSE(grasps.empty());
  // Each closing line runs across the curved side, inside the friction cone (mu 0.5) of its
  // normals, which are square to the axis.
  const double sin_cone = std::sin(std::atan(0.5));
  for (const auto& grasp : grasps) EXPECT_LT(std::abs(grasp.X_OG.linear().col(0).z()), sin_cone + 1e-6);
}

TEST(GraspGeneration, EveryFaceOfABoxHasGraspsFromAbove) {
  // A box may lie in a bin on any of its six faces; the camera and the gripper come from above.
  // The registered grasps must offer, for each, some whose approach is within 30 degrees of
  // straight down onto the face the box shows.
  const geometry::TriangleMesh box = Box({0.06, 0.03, 0.02});
  const auto grasps = GenerateGrasps(box, ParallelGripper{});
  const double cos30 = std::cos(30 * M_PI / 180);
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {-1.0, 1.0}) {
      // The face whose outward normal is n lies up: the gripper approaches along -n.
      const Eigen::Vector3d n = sign * Eigen::Vector3d::Unit(axis);
      int from_above = 0;
      for (const auto& g : grasps) from_above += g.X_OG.linear().col(2).dot(-n) >= cos30;
      EXPECT_GE(from_above, 5) << "face " << (sign > 0 ? "+" : "-") << "xyz"[axis];
    }
  }
}

TEST(GraspGeneration, GraspsFromAboveTakeTheUpperPartOfTheSides) {
  // A box 60 mm tall, lying on its floor: the fingers of a grasp from straight above should
  // reach little past its top, to stay off the floor and out of what lies beside it. Among the
  // grasps from straight above, the median TCP lies in the upper half.
  const double height = 0.06;
  const geometry::TriangleMesh box = Box({0.03, 0.04, height});
  const auto grasps = GenerateGrasps(box, ParallelGripper{});
  std::vector<double> below_top;
  for (const auto& g : grasps) {
    if (g.X_OG.linear().col(2).dot(-Eigen::Vector3d::UnitZ()) >= std::cos(20 * M_PI / 180)) {
      below_top.push_back(height / 2 - g.X_OG.translation().z());
    }
  }
  ASSERT_GE(below_top.size(), 5u);
  std::nth_element(below_top.begin(), below_top.begin() + below_top.size() / 2, below_top.end());
  EXPECT_LT(below_top[below_top.size() / 2], height / 2);
}

TEST(GraspGeneration, APartWiderThanTheStrokeEverywhereGetsNoParallelGrasp) {
  EXPECT_TRUE(GenerateGrasps(Box({0.1, 0.1, 0.1}), ParallelGripper{}).empty());
}

TEST(GraspGeneration, SuctionTakesFlatFacesAndNotNarrowOrCurvedOnes) {
  const geometry::TriangleMesh box = Box({0.06, 0.04, 0.03});
  const auto grasps = GenerateGrasps(box, SuctionGripper{});
  ASSERT_GE(grasps.size(), 10u);
  for (const auto& grasp : grasps) {
    // Approach against a face normal, the lip on that face, at least the patch radius from its
    // edges.
    const Eigen::Vector3d z = grasp.X_OG.linear().col(2);
    int axis = 0;
    z.cwiseAbs().maxCoeff(&axis);
    EXPECT_GT(std::abs(z[axis]), 0.999);
    const Eigen::Vector3d p = grasp.X_OG.translation();
    const Eigen::Vector3d half(0.03, 0.02, 0.015);
    EXPECT_NEAR(std::abs(p[axis]), half[axis], 1e-6);
    EXPECT_LT(p[axis] * z[axis], 0);  // Approaching from outside.
    for (int k = 0; k < 3; ++k) {
      if (k != axis) {
        EXPECT_LE(std::abs(p[k]), half[k] - 0.012 + 0.003);
      }
    }
  }
  // A 12 mm rod: its ends are smaller than the 24 mm patch, its side curves within it.
  EXPECT_TRUE(GenerateGrasps(Prism(48, 0.006, 0.1), SuctionGripper{}).empty());
}

TEST(GraspGeneration, BadParametersNameTheField) {
  GraspGenerationParams p;
  GraspGenerationParams q;
  q.directions = 0;
  EXPECT_THROW((void)GenerateGrasps(Box({0.05, 0.03, 0.02}), ParallelGripper{}, q), spec::SpecError);
  p.friction = 0;
  try {
    (void)GenerateGrasps(Box({0.05, 0.03, 0.02}), ParallelGripper{}, p);
    FAIL();
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("friction"), std::string::npos);
  }
  EXPECT_THROW((void)GenerateGrasps(geometry::TriangleMesh{}, ParallelGripper{}), std::exception);
}

}  // namespace
}  // namespace binpick::grasp
