#include "binpick/grasp/graspability.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "binpick/module/spec/error.h"
#include "binpick/geometry/parallel.h"
#include "tests/grasp/test_meshes.h"

namespace binpick::grasp {
namespace {

using test::Vga;

// A VGA camera looking straight down at a floor 0.8 m away.
constexpr double kFloor = 0.8;

geometry::DepthImage Floor(const geometry::PinholeIntrinsics& K) {
  geometry::DepthImage d(K.width, K.height);
  for (float& z : d.depth) z = static_cast<float>(kFloor);
  return d;
}

// Raises an axis-aligned box (in metres on the floor plane, x right, y down) to `height`.
void AddBox(geometry::DepthImage& d, const geometry::PinholeIntrinsics& K, double x0, double y0, double x1, double y1,
            double height) {
  const double z = kFloor - height;
  for (int v = 0; v < d.height; ++v) {
    for (int u = 0; u < d.width; ++u) {
      // Where the pixel's ray meets the box top.
      const double x = (u - K.cx) * z / K.fx, y = (v - K.cy) * z / K.fy;
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1) d.at(u, v) = std::min(d.at(u, v), static_cast<float>(z));
    }
  }
}

Eigen::Vector2d Pixel(const geometry::PinholeIntrinsics& K, double x, double y, double height) {
  return K.Project(Eigen::Vector3d(x, y, kFloor - height));
}

TEST(Graspability, ALongNarrowBoxIsTakenAcrossItsWidth) {
  const auto K = Vga();
  auto depth = Floor(K);
  // 100 mm long (more than the 85 mm stroke), 20 mm wide, 30 mm tall.
  AddBox(depth, K, -0.05, -0.01, 0.05, 0.01, 0.03);
  const GraspabilityMap map = EvaluateGraspability(depth, K, ParallelGripper{});
  ASSERT_FALSE(map.candidates.empty());
  const Eigen::Vector2d a = Pixel(K, -0.05, -0.01, 0.03), b = Pixel(K, 0.05, 0.01, 0.03);
  for (const auto& c : map.candidates) {
    // On the box, never on the floor (the fingers cannot reach below it).
    EXPECT_GE(c.u, a.x() - 2);
    EXPECT_LE(c.u, b.x() + 2);
    EXPECT_GE(c.v, a.y() - 4);
    EXPECT_LE(c.v, b.y() + 4);
    // Closing across the box: its extent along the closing direction, 20 mm / |sin a|, fits the
    // stroke; the opening is that extent plus 5 mm clearance each side (to a map pixel or two).
    const double extent = 0.02 / std::abs(std::sin(c.angle_rad));
    EXPECT_LT(extent, 0.085 - 0.01);
    EXPECT_NEAR(c.opening_m, std::min(0.085, extent + 0.01), 0.007);
    // Fingertips at least a pad length below the box top, above the floor.
    EXPECT_GE(c.tip_depth_m, kFloor - 0.03 + 0.02 - 1e-6);
    EXPECT_LT(c.tip_depth_m, kFloor);
    EXPECT_NEAR(c.X_SG.translation().z(), c.tip_depth_m - 0.01, 1e-9);
  }
  EXPECT_GT(map.candidates.front().score, 0.9);
  // The map's value for a gripper pose: the candidate's own pose scores its value; turned to
  // close along the 100 mm length (wider than the stroke), nothing; off the image, nothing.
  const GraspCandidate& best = map.candidates.front();
  EXPECT_NEAR(MapScoreAt(map, K, best.X_SG), best.score, 1.0 / 255 + 1e-9);
  Eigen::Isometry3d along = best.X_SG;
  along.linear() = Eigen::Matrix3d::Identity();  // Closing along x_S, the box's length.
  EXPECT_LT(MapScoreAt(map, K, along), 0.1);
  Eigen::Isometry3d away = best.X_SG;
  away.translation() = Eigen::Vector3d(5, 0, 1);
  EXPECT_EQ(MapScoreAt(map, K, away), 0.0);
  ASSERT_EQ(map.by_orientation.size(), 16u);
}

TEST(Graspability, ABoxFlushAgainstAWallGetsNoParallelGrasp) {
  const auto K = Vga();
  auto depth = Floor(K);
  AddBox(depth, K, -0.05, -0.01, 0.05, 0.01, 0.03);
  // A 200 mm thick, 150 mm tall wall against the box's long side: no finger fits between them,
  // and the wall itself is wider than the stroke.
  AddBox(depth, K, -0.2, 0.01, 0.2, 0.21, 0.15);
  const GraspabilityMap map = EvaluateGraspability(depth, K, ParallelGripper{});
  const Eigen::Vector2d a = Pixel(K, -0.05, -0.01, 0.03), b = Pixel(K, 0.05, 0.01, 0.03);
  for (const auto& c : map.candidates) {
    const bool on_box = c.u >= a.x() - 2 && c.u <= b.x() + 2 && c.v >= a.y() - 2 && c.v <= b.y() + 2;
    EXPECT_FALSE(on_box) << "candidate at " << c.u << ", " << c.v << " angle " << c.angle_rad;
  }
}

TEST(Graspability, APartUnderAnOverhangGetsNoGrasp) {
  const auto K = Vga();
  auto depth = Floor(K);
  // The camera sees only the cover: a 150 x 150 mm plate 100 mm up, over a small part.
  AddBox(depth, K, -0.015, -0.01, 0.015, 0.01, 0.03);
  AddBox(depth, K, -0.075, -0.075, 0.075, 0.075, 0.10);
  const GraspabilityMap map = EvaluateGraspability(depth, K, ParallelGripper{});
  for (const auto& c : map.candidates) EXPECT_LT(c.tip_depth_m, kFloor - 0.05);  // Only ever on the plate's rim.
}

TEST(Graspability, TheFastMapEqualsDomaesPerLayerConvolution) {
  const auto K = Vga();
  auto depth = Floor(K);
  AddBox(depth, K, -0.12, -0.08, -0.06, -0.05, 0.03);
  AddBox(depth, K, -0.02, -0.02, 0.01, 0.04, 0.05);
  AddBox(depth, K, 0.03, 0.0, 0.09, 0.02, 0.02);
  AddBox(depth, K, 0.05, -0.1, 0.15, -0.03, 0.12);
  depth.at(100, 100) = 0;  // Unmeasured pixels on the way.
  depth.at(300, 200) = std::numeric_limits<float>::quiet_NaN();
  GraspabilityParams p;
  p.orientations = 8;
  const GraspabilityMap fast = EvaluateGraspability(depth, K, ParallelGripper{}, p);
  const GraspabilityMap slow = EvaluateGraspabilityBaseline(depth, K, ParallelGripper{}, p);
  ASSERT_EQ(fast.score.size(), slow.score.size());
  std::size_t differ = 0, graspable = 0;
  for (std::size_t i = 0; i < fast.score.size(); ++i) {
    differ += std::abs(fast.score[i] - slow.score[i]) > 1e-5f;
    graspable += fast.score[i] > 0.5f;
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(graspable, 100u);  // The comparison is not of two empty maps.
  ASSERT_EQ(fast.candidates.size(), slow.candidates.size());
  for (std::size_t i = 0; i < fast.candidates.size(); ++i) {
    EXPECT_EQ(fast.candidates[i].u, slow.candidates[i].u);
    EXPECT_EQ(fast.candidates[i].angle_rad, slow.candidates[i].angle_rad);
  }
}

TEST(Graspability, TheSameMapForAnyThreadCount) {
  const auto K = Vga();
  auto depth = Floor(K);
  AddBox(depth, K, -0.12, -0.08, -0.06, -0.05, 0.03);
  AddBox(depth, K, 0.03, 0.0, 0.09, 0.02, 0.02);
  SetThreadCount(1);
  const GraspabilityMap one = EvaluateGraspability(depth, K, ParallelGripper{});
  ASSERT_FALSE(one.candidates.empty());
  for (const int threads : {2, 8}) {
    SetThreadCount(threads);
    const GraspabilityMap many = EvaluateGraspability(depth, K, ParallelGripper{});
    EXPECT_EQ(many.score, one.score) << threads << " threads";
    ASSERT_EQ(many.candidates.size(), one.candidates.size()) << threads << " threads";
    for (std::size_t i = 0; i < one.candidates.size(); ++i) {
      EXPECT_EQ(many.candidates[i].u, one.candidates[i].u);
      EXPECT_EQ(many.candidates[i].v, one.candidates[i].v);
      EXPECT_EQ(many.candidates[i].angle_rad, one.candidates[i].angle_rad);
    }
  }
  SetThreadCount(0);
}

TEST(Graspability, TheRegionOfInterestSetsTheTopAndKeepsTheWallsAsObstacles) {
  const auto K = Vga();
  auto depth = Floor(K);
  // A bin whose 150 mm walls rise far above the 30 mm part inside: the scene's top is the rim,
  // and fingertip levels below the rim never reach the part.
  AddBox(depth, K, -0.02, -0.01, 0.02, 0.01, 0.03);
  AddBox(depth, K, -0.16, -0.16, -0.12, 0.16, 0.15);
  AddBox(depth, K, 0.12, -0.16, 0.16, 0.16, 0.15);
  AddBox(depth, K, -0.16, -0.16, 0.16, -0.12, 0.15);
  AddBox(depth, K, -0.16, 0.12, 0.16, 0.16, 0.15);
  const Eigen::Vector2d part = Pixel(K, 0, 0, 0.03);
  const auto near_part = [&](const GraspabilityMap& map) {
    return std::any_of(map.candidates.begin(), map.candidates.end(), [&](const GraspCandidate& c) {
      return std::hypot(c.u - part.x(), c.v - part.y()) < 20;
    });
  };
  EXPECT_FALSE(near_part(EvaluateGraspability(depth, K, ParallelGripper{})));
  // The bin's interior, a few pixels inside the rim, as the region: the part is the top, the
  // walls still block fingers.
  const Eigen::Vector2d a = Pixel(K, -0.12, -0.12, 0.15), b = Pixel(K, 0.12, 0.12, 0.15);
  GraspabilityParams p;
  p.roi_u0 = static_cast<int>(a.x()) + 4;
  p.roi_v0 = static_cast<int>(a.y()) + 4;
  p.roi_u1 = static_cast<int>(b.x()) - 4;
  p.roi_v1 = static_cast<int>(b.y()) - 4;
  const GraspabilityMap inside = EvaluateGraspability(depth, K, ParallelGripper{}, p);
  EXPECT_TRUE(near_part(inside));
  for (const auto& c : inside.candidates) {
    EXPECT_GE(c.u, p.roi_u0 - 1);
    EXPECT_LT(c.u, p.roi_u1 + 1);
  }
  p.roi_u1 = K.width + 1;
  EXPECT_THROW((void)EvaluateGraspability(depth, K, ParallelGripper{}, p), spec::SpecError);
}

TEST(Graspability, EmptyAndBrokenDepthGiveNoCandidatesNotACrash) {
  const auto K = Vga();
  geometry::DepthImage empty(K.width, K.height);
  const GraspabilityMap a = EvaluateGraspability(empty, K, ParallelGripper{});
  EXPECT_TRUE(a.candidates.empty());
  EXPECT_EQ(a.score.size(), static_cast<std::size_t>(a.width) * a.height);
  geometry::DepthImage nan(K.width, K.height);
  for (float& z : nan.depth) z = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(EvaluateGraspability(nan, K, ParallelGripper{}).candidates.empty());
  EXPECT_TRUE(EvaluateGraspability(nan, K, SuctionGripper{}).candidates.empty());
  geometry::DepthImage small(10, 10);
  EXPECT_THROW((void)EvaluateGraspability(small, K, ParallelGripper{}), spec::SpecError);
}

TEST(Graspability, BadParametersAndGrippersNameTheField) {
  const auto K = Vga();
  const auto depth = Floor(K);
  GraspabilityParams p;
  p.orientations = 0;
  try {
    (void)EvaluateGraspability(depth, K, ParallelGripper{}, p);
    FAIL();
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("orientations"), std::string::npos) << e.what();
  }
  ParallelGripper g;
  g.stroke_m = -1;
  try {
    (void)EvaluateGraspability(depth, K, g);
    FAIL();
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("gripper.stroke_m"), std::string::npos) << e.what();
  }
  SuctionGripper s;
  s.min_flat_patch_m = 0.01;  // Smaller than the cup.
  EXPECT_THROW((void)EvaluateGraspability(depth, K, s), spec::SpecError);
}

TEST(Graspability, SuctionTakesTheMiddleOfAFlatTopAlongItsNormal) {
  const auto K = Vga();
  auto depth = Floor(K);
  AddBox(depth, K, -0.03, -0.03, 0.03, 0.03, 0.04);
  const GraspabilityMap map = EvaluateGraspability(depth, K, SuctionGripper{});
  ASSERT_FALSE(map.candidates.empty());
  const GraspCandidate& best = map.candidates.front();
  const Eigen::Vector2d centre = Pixel(K, 0, 0, 0.04);
  // The floor, 40 mm below the top, is as deep as the layers reach: only the top is taken.
  for (const auto& c : map.candidates) EXPECT_NEAR(c.tip_depth_m, kFloor - 0.04, 0.001);
  EXPECT_NEAR(best.u, centre.x(), 6.0);
  EXPECT_NEAR(best.v, centre.y(), 6.0);
  EXPECT_NEAR(best.tip_depth_m, kFloor - 0.04, 0.001);
  EXPECT_GT(best.X_SG.linear().col(2).z(), std::cos(2 * M_PI / 180));
}

TEST(Graspability, SuctionFollowsATiltedPlaneAndRefusesRoughOrSmallPatches) {
  const auto K = Vga();
  // A plane tilted 20 degrees about the camera's y axis: z = 0.8 + tan(20 deg) x.
  geometry::DepthImage tilted(K.width, K.height);
  const double t = std::tan(20 * M_PI / 180);
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      // Ray (x/z, y/z, 1) meets z = 0.8 + t x  =>  z = 0.8 / (1 - t (u - cx) / fx).
      tilted.at(u, v) = static_cast<float>(0.8 / (1 - t * (u - K.cx) / K.fx));
    }
  }
  const GraspabilityMap map = EvaluateGraspability(tilted, K, SuctionGripper{});
  ASSERT_FALSE(map.candidates.empty());
  const Eigen::Vector3d approach = map.candidates.front().X_SG.linear().col(2);
  EXPECT_NEAR(std::acos(approach.z()) * 180 / M_PI, 20.0, 2.0);
  EXPECT_LT(approach.x(), 0);  // Against the normal (t, 0, -1).

  // A bumpy top (3 mm ridges every 4 mm) is not flat enough anywhere.
  auto rough = Floor(K);
  AddBox(rough, K, -0.04, -0.04, 0.04, 0.04, 0.04);
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      if (rough.at(u, v) < kFloor - 0.01 && (u / 3) % 2 == 0) rough.at(u, v) += 0.003f;
    }
  }
  for (const auto& c : EvaluateGraspability(rough, K, SuctionGripper{}).candidates) {
    EXPECT_GT(c.tip_depth_m, kFloor - 0.01);  // Only ever on the floor.
  }
  // A 12 mm top is smaller than the 24 mm patch the cup needs.
  auto small = Floor(K);
  AddBox(small, K, -0.006, -0.006, 0.006, 0.006, 0.04);
  for (const auto& c : EvaluateGraspability(small, K, SuctionGripper{}).candidates) {
    EXPECT_GT(c.tip_depth_m, kFloor - 0.01);
  }
}

}  // namespace
}  // namespace binpick::grasp
