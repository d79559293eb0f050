#include "binpick/evaluation/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "binpick/datasets/scenes.h"

namespace binpick::evaluation {
namespace {

std::vector<Eigen::Vector3d> BoxVertices(const Eigen::Vector3d& size) { return datasets::BoxMesh(size).vertices; }

Eigen::Isometry3d At(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

TEST(Metrics, MssdIsTheLargestVertexDisplacement) {
  const auto v = BoxVertices({0.1, 0.06, 0.02});
  const std::vector<Eigen::Isometry3d> identity{Eigen::Isometry3d::Identity()};
  EXPECT_DOUBLE_EQ(Mssd(At(0, 0, 1), At(0, 0, 1), v, identity), 0.0);
  EXPECT_NEAR(Mssd(At(0.003, 0, 1), At(0, 0, 1), v, identity), 0.003, 1e-12);
  // A 90 degree turn about z moves the corner (0.05, 0.03) to (-0.03, 0.05): |d| = sqrt(0.08^2 + 0.02^2).
  Eigen::Isometry3d turned = At(0, 0, 1);
  turned.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(Mssd(turned, At(0, 0, 1), v, identity), std::hypot(0.08, 0.02), 1e-12);
}

TEST(Metrics, SymmetriesMakeLookAlikePosesCorrect) {
  const auto box = datasets::BoxMesh({0.1, 0.06, 0.02});
  datasets::BopModelInfo info = datasets::ModelInfoOf(box, 1);
  Eigen::Isometry3d flip = Eigen::Isometry3d::Identity();
  flip.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  info.symmetries_discrete = {flip};
  const auto syms = SymmetryTransforms(info, 0.01 * info.diameter_m);
  ASSERT_EQ(syms.size(), 2u);
  Eigen::Isometry3d turned = At(0, 0, 1);
  turned.linear() = flip.linear();
  EXPECT_NEAR(Mssd(turned, At(0, 0, 1), box.vertices, syms), 0.0, 1e-12);
  // A cylinder-like part: any turn about its axis is a symmetry, sampled finely enough that
  // the error of an arbitrary turn stays below 1% of the diameter.
  datasets::BopModelInfo cylinder = info;
  cylinder.symmetries_discrete.clear();
  cylinder.symmetries_continuous = {{Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero()}};
  const auto csyms = SymmetryTransforms(cylinder, 0.01 * cylinder.diameter_m);
  EXPECT_GT(csyms.size(), 300u);
  Eigen::Isometry3d arbitrary = At(0, 0, 1);
  arbitrary.linear() = Eigen::AngleAxisd(1.2345, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT(Mssd(arbitrary, At(0, 0, 1), box.vertices, csyms), 0.01 * cylinder.diameter_m);
  EXPECT_GT(Mssd(arbitrary, At(0, 0, 1), box.vertices, {Eigen::Isometry3d::Identity()}), 0.05);
}

TEST(Metrics, MspdIsInPixels) {
  const auto v = BoxVertices({0.1, 0.06, 0.02});
  const geometry::PinholeIntrinsics K{640, 480, 500, 500, 319.5, 239.5};
  // 2 mm sideways at 1 m depth: 1 px at f = 500 for every vertex at z = 1 (+-1 cm: a bit more).
  const double e = Mspd(At(0.002, 0, 1), At(0, 0, 1), v, {Eigen::Isometry3d::Identity()}, K);
  EXPECT_NEAR(e, 500 * 0.002 / 0.99, 1e-9);
  EXPECT_TRUE(std::isinf(Mspd(At(0, 0, -1), At(0, 0, 1), v, {Eigen::Isometry3d::Identity()}, K)));
}

TEST(Metrics, MatchingTakesEstimatesBestScoreFirst) {
  // Two instances; estimate 0 (score 0.9) is near instance 1, estimate 1 (score 0.8) is near
  // both but nearer instance 1, which is taken: it falls back to instance 0.
  const std::vector<double> scores{0.9, 0.8};
  const std::vector<std::vector<double>> errors{{0.05, 0.001}, {0.004, 0.002}};
  EXPECT_EQ(MatchPoses(scores, errors, {true, true}, 0.005), (std::vector<bool>{true, true}));
  EXPECT_EQ(MatchPoses(scores, errors, {true, true}, 0.003), (std::vector<bool>{false, true}));
  // More estimates than instances: only the best n count.
  EXPECT_EQ(MatchPoses({0.1, 0.9}, {{0.001}, {0.5}}, {true}, 0.01), (std::vector<bool>{false}));
}

TEST(Metrics, RecallAndAverageRecall) {
  RecallAccumulator recall(MssdThresholds(0.1));
  ASSERT_EQ(MssdThresholds(0.1).size(), 10u);
  EXPECT_NEAR(MssdThresholds(0.1).back(), 0.05, 1e-15);
  EXPECT_NEAR(MspdThresholds(1280).front(), 10.0, 1e-15);
  // Image 1: one instance found with error 0.012 (recall from threshold 0.015 on).
  recall.Add({1.0}, {{0.012}}, {true});
  // Image 2: an instance that does not count (barely visible) and one that is missed.
  recall.Add({1.0}, {{0.2, 0.3}}, {false, true});
  EXPECT_EQ(recall.instances(), 2);
  const auto r = recall.Recalls();
  EXPECT_EQ(r[0], 0.0);   // 0.005
  EXPECT_EQ(r[1], 0.0);   // 0.010
  EXPECT_EQ(r[2], 0.5);   // 0.015
  EXPECT_EQ(r[9], 0.5);   // 0.050
  EXPECT_NEAR(recall.AverageRecall(), 0.5 * 8 / 10, 1e-15);
}

}  // namespace
}  // namespace binpick::evaluation
