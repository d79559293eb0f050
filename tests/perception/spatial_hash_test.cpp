// SpatialHash's nearest-point query against brute force: its dense grid prunes rows of cells by
// the nearest point found so far, which must not lose the nearest.

#include "binpick/perception/internal/spatial_hash.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace binpick::perception::internal {
namespace {

int BruteNearest(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& p, float radius) {
  int best = -1;
  float best_d = radius * radius;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float d = (points[i] - p).squaredNorm();
    if (d <= best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// Queries at radii from a fraction of a cell to several cells, inside, at the edge of and
// beyond the points' box, agree with brute force on the distance found (the index too, unless
// two points are equally near).
void ExpectNearestAgrees(const std::vector<Eigen::Vector3f>& points, float cell, std::mt19937& rng) {
  const SpatialHash hash(points, cell);
  std::uniform_real_distribution<float> where(-0.06f, 0.16f);
  std::uniform_real_distribution<float> reach(0.1f, 3.5f);
  for (int q = 0; q < 4000; ++q) {
    const Eigen::Vector3f p(where(rng), where(rng), where(rng));
    const float radius = reach(rng) * cell;
    const int expected = BruteNearest(points, p, radius);
    const int got = hash.Nearest(p, radius);
    ASSERT_EQ(got < 0, expected < 0) << "query " << q << " radius " << radius;
    if (expected < 0) continue;
    EXPECT_FLOAT_EQ((points[static_cast<std::size_t>(got)] - p).norm(), (points[static_cast<std::size_t>(expected)] - p).norm())
        << "query " << q << " radius " << radius;
    EXPECT_FLOAT_EQ(hash.Distance(p, radius), (points[static_cast<std::size_t>(expected)] - p).norm());
  }
}

TEST(SpatialHash, NearestMatchesBruteForceOnADenseGrid) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> box(0.0f, 0.1f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 3000; ++i) points.emplace_back(box(rng), box(rng), box(rng));
  ExpectNearestAgrees(points, 0.004f, rng);
}

TEST(SpatialHash, NearestMatchesBruteForceOnASurface) {
  // Points on two planes, as a depth image's cloud: most cells empty, a few full.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> side(0.0f, 0.1f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 4000; ++i) points.emplace_back(side(rng), side(rng), 0.05f);
  for (int i = 0; i < 2000; ++i) points.emplace_back(side(rng), 0.03f, side(rng));
  ExpectNearestAgrees(points, 0.0038f, rng);
}

TEST(SpatialHash, NearestMatchesBruteForceWithFarOutliers) {
  // A few points far away make the grid a hash map of cells; the query must still agree.
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> box(0.0f, 0.1f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 2000; ++i) points.emplace_back(box(rng), box(rng), box(rng));
  points.emplace_back(500.0f, -300.0f, 40.0f);
  ExpectNearestAgrees(points, 0.002f, rng);
}

TEST(SpatialHash, NearestOfNothingIsNone) {
  const SpatialHash empty({}, 0.01f);
  EXPECT_EQ(empty.Nearest(Eigen::Vector3f::Zero(), 1.0f), -1);
  const SpatialHash one({Eigen::Vector3f(0.0f, 0.0f, 0.0f)}, 0.01f);
  EXPECT_EQ(one.Nearest(Eigen::Vector3f(0.05f, 0.0f, 0.0f), 0.049f), -1);
  EXPECT_EQ(one.Nearest(Eigen::Vector3f(0.05f, 0.0f, 0.0f), 0.051f), 0);
}

TEST(SpatialHash, NearestOfAFarOrNonFiniteQueryIsNone) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 100; ++i) points.emplace_back(0.001f * i, 0.0005f * i, 0.02f);
  const SpatialHash hash(points, 0.004f);
  EXPECT_EQ(hash.Nearest(Eigen::Vector3f(0.05f, 0.025f, 1e12f), 0.01f), -1);
  EXPECT_EQ(hash.Nearest(Eigen::Vector3f(0.05f, 0.025f, -1e12f), 0.01f), -1);
  EXPECT_EQ(hash.Nearest(Eigen::Vector3f(std::nanf(""), 0.0f, 0.02f), 0.01f), -1);
  EXPECT_EQ(hash.Nearest(Eigen::Vector3f(0.05f, std::numeric_limits<float>::infinity(), 0.02f), 0.01f), -1);
  EXPECT_EQ(hash.Nearest(Eigen::Vector3f(0.05f, 0.025f, 0.02f), -0.01f), -1);
  EXPECT_EQ(hash.Nearest(Eigen::Vector3f(0.05f, 0.025f, 0.02f), std::nanf("")), -1);
  EXPECT_EQ(hash.Nearest(Eigen::Vector3f(0.05f, 0.025f, 0.02f), 0.01f), 50);
}

}  // namespace
}  // namespace binpick::perception::internal
