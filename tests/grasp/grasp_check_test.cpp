#include "binpick/grasp/grasp_check.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "binpick/module/spec/error.h"
#include "binpick/geometry/parallel.h"
#include "tests/grasp/test_meshes.h"

namespace binpick::grasp {
namespace {

using test::Vga;

using test::Box;

// A camera looking down +z at a floor 0.8 m away; the box lies on the floor, its top at 0.78 m.
// In the sensor frame the part's z points at the camera (-z_S): X_SO is a half turn about x.
struct Scene {
  geometry::TriangleMesh part = Box({0.06, 0.03, 0.02});
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  geometry::PointCloud cloud;

  Scene() {
    X_SO.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    X_SO.translation() = Eigen::Vector3d(0, 0, 0.79);
    for (double x = -0.15; x <= 0.15; x += 0.002) {
      for (double y = -0.15; y <= 0.15; y += 0.002) {
        if (std::abs(x) <= 0.03 && std::abs(y) <= 0.015) continue;  // Under the box.
        cloud.points.emplace_back(x, y, 0.8);
      }
    }
    // The box's surface as the camera sees it: everything but the bottom.
    const geometry::PointCloud s = geometry::SampleSurface(part, 4000, 5);
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.normals[i].z() < -0.5f) continue;
      cloud.points.push_back((X_SO.cast<float>() * s.points[i]));
    }
  }
  void AddPlane(double x0, double x1, double y0, double y1, double z0, double z1) {
    for (double x = x0; x <= x1 + 1e-9; x += 0.002) {
      for (double y = y0; y <= y1 + 1e-9; y += 0.002) {
        for (double z = z0; z <= z1 + 1e-9; z += 0.002) cloud.points.emplace_back(x, y, z);
      }
    }
  }
};

const Eigen::Vector3d kDown = Eigen::Vector3d::UnitZ();  // Into the bin, seen from the camera.

// Scene's box (its top 20 mm above the floor) as a depth camera 0.8 m above the floor sees it.
geometry::DepthImage BoxSeenFromAbove(const geometry::PinholeIntrinsics& K) {
  geometry::DepthImage depth(K.width, K.height);
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d at_top = K.Unproject(u, v, 0.78);
      const bool on_box = std::abs(at_top.x()) <= 0.03 && std::abs(at_top.y()) <= 0.015;
      depth.depth[static_cast<std::size_t>(v) * K.width + u] = on_box ? 0.78f : 0.8f;
    }
  }
  return depth;
}

std::vector<RegisteredGrasp> Grasps(const Scene& s) { return GenerateGrasps(s.part, ParallelGripper{}); }

TEST(GraspCheck, AFreePartIsGraspedFromAboveOnly) {
  const Scene s;
  const GraspChecker checker(s.cloud, kDown);
  const auto checked = checker.Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  ASSERT_FALSE(checked.empty());
  for (const auto& c : checked) {
    EXPECT_GE(c.X_SG.linear().col(2).dot(kDown), std::cos(M_PI / 4) - 1e-9);
    EXPECT_GT(c.clearance_m, 0.002);
    EXPECT_GT(c.graspability, 0.0);
    EXPECT_LE(c.graspability, 0.9 + 1e-12);
  }
  for (std::size_t i = 1; i < checked.size(); ++i) EXPECT_GE(checked[i - 1].graspability, checked[i].graspability);
}

TEST(GraspCheck, ATallWallAgainstThePartLeavesOnlyGraspsClosingAlongIt) {
  Scene s;
  s.AddPlane(-0.15, 0.15, 0.016, 0.016, 0.70, 0.80);  // 100 mm tall, touching the long side.
  const auto checked = GraspChecker(s.cloud, kDown).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  // Closing along the box's length with the palm away from the wall still works.
  for (const auto& c : checked) {
    EXPECT_LT(std::abs(c.X_SG.linear().col(0).y()), 0.5);
    EXPECT_GE(c.X_SG.linear().col(2).y(), -0.1);  // Never approaching from over the wall.
  }
}

TEST(GraspCheck, APartBoxedInByWallsGetsNoGrasp) {
  Scene s;
  // Tall walls along the long side and at both ends, 1 mm off: no finger fits anywhere, and
  // closing across the 20 mm height needs a sideways approach.
  s.AddPlane(-0.15, 0.15, 0.016, 0.016, 0.70, 0.80);
  s.AddPlane(-0.031, -0.031, -0.15, 0.016, 0.70, 0.80);
  s.AddPlane(0.031, 0.031, -0.15, 0.016, 0.70, 0.80);
  EXPECT_TRUE(GraspChecker(s.cloud, kDown).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{}).empty());
}

TEST(GraspCheck, ALowWallLeavesOnlyTheGraspsClosingAlongIt) {
  Scene s;
  // 18 mm tall (2 mm below the box's top), 6 mm from its long side: the 10 mm finger does not
  // fit between them (nearer than the 4 mm own-surface distance, a wall could not be told from
  // the part), but a grasp that closes along the box's length keeps its fingers and palm off it.
  s.AddPlane(-0.15, 0.15, 0.021, 0.021, 0.782, 0.80);
  const GraspChecker checker(s.cloud, kDown);
  const auto checked = checker.Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  ASSERT_FALSE(checked.empty());
  for (const auto& c : checked) EXPECT_LT(std::abs(c.X_SG.linear().col(0).y()), 0.5) << c.X_SG.matrix() << " open " << c.opening_m;
  // Without the wall, grasps closing across the box (along y) pass too.
  const Scene free;
  const auto all = GraspChecker(free.cloud, kDown).Check(free.part, free.X_SO, 0.9, Grasps(free), ParallelGripper{});
  EXPECT_TRUE(std::any_of(all.begin(), all.end(), [](const CheckedGrasp& c) { return std::abs(c.X_SG.linear().col(0).y()) > 0.9; }));
}

TEST(GraspCheck, TheIndexedCheckEqualsTestingEveryPoint) {
  Scene s;
  s.AddPlane(-0.15, 0.15, 0.021, 0.021, 0.785, 0.80);
  const GraspChecker checker(s.cloud, kDown);
  const auto fast = checker.Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  const auto slow = checker.CheckBaseline(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  ASSERT_EQ(fast.size(), slow.size());
  ASSERT_FALSE(fast.empty());
  for (std::size_t i = 0; i < fast.size(); ++i) {
    EXPECT_TRUE(fast[i].X_SG.isApprox(slow[i].X_SG));
    EXPECT_EQ(fast[i].clearance_m, slow[i].clearance_m);
  }
}

TEST(GraspCheck, TheSameGraspsForAnyThreadCount) {
  Scene s;
  s.AddPlane(-0.15, 0.15, 0.021, 0.021, 0.785, 0.80);
  const GraspChecker checker(s.cloud, kDown);  // max_grasps 0: both parallel stages run.
  SetThreadCount(1);
  const auto one = checker.Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  ASSERT_FALSE(one.empty());
  for (const int threads : {2, 8}) {
    SetThreadCount(threads);
    const auto many = checker.Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
    ASSERT_EQ(many.size(), one.size()) << threads << " threads";
    for (std::size_t i = 0; i < one.size(); ++i) {
      EXPECT_EQ(many[i].X_SG.matrix(), one[i].X_SG.matrix()) << threads << " threads, grasp " << i;
      EXPECT_EQ(many[i].graspability, one[i].graspability) << threads << " threads, grasp " << i;
    }
  }
  SetThreadCount(0);
}

TEST(GraspCheck, ADepthImageGivesWhatItsCloudGives) {
  const geometry::PinholeIntrinsics K = Vga();
  geometry::DepthImage depth = BoxSeenFromAbove(K);
  depth.depth[5] = std::numeric_limits<float>::quiet_NaN();  // Unmeasured pixels are skipped.
  const Scene s;
  GraspCheckParams every;
  every.scene_voxel_m = 0;  // No thinning: the same points both ways.
  const auto from_depth = GraspChecker(depth, K, kDown, every).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  const auto from_cloud =
      GraspChecker(geometry::DepthToCloud(depth, K), kDown, every).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  ASSERT_FALSE(from_depth.empty());
  ASSERT_EQ(from_depth.size(), from_cloud.size());
  for (std::size_t i = 0; i < from_depth.size(); ++i) EXPECT_EQ(from_depth[i].clearance_m, from_cloud[i].clearance_m);
  // Thinned (the default), about the same grasps stay.
  const auto thinned = GraspChecker(depth, K, kDown).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  EXPECT_NEAR(static_cast<double>(thinned.size()), static_cast<double>(from_depth.size()), 0.2 * from_depth.size());
  geometry::DepthImage wrong(10, 10);
  EXPECT_THROW(GraspChecker(wrong, K, kDown), spec::SpecError);
}

TEST(GraspCheck, WhatTheCameraCannotSeeIsNotFreeSpace) {
  // The box on the floor seen from 0.8 m above; a thin bar high above the scene (0.5 m from the
  // camera, above the gripper's reach) hides the strip where a finger closing across the box's
  // width would come down. From the depth image the checker knows that strip is unseen.
  const geometry::PinholeIntrinsics K = Vga();
  geometry::DepthImage depth = BoxSeenFromAbove(K);
  for (int v = 250; v <= 266; ++v) {  // The bar, over y = 0.016..0.027 at the floor.
    for (int u = 0; u < K.width; ++u) depth.depth[static_cast<std::size_t>(v) * K.width + u] = 0.5f;
  }
  const Scene s;
  const auto closes_across = [](const CheckedGrasp& c) { return std::abs(c.X_SG.linear().col(0).y()) > 0.9; };
  const auto seen = GraspChecker(depth, K, kDown).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  const auto blind = GraspChecker(geometry::DepthToCloud(depth, K), kDown).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  // From points alone the strip looks free: grasps closing across the width pass.
  EXPECT_TRUE(std::any_of(blind.begin(), blind.end(), closes_across));
  // Knowing what the camera sees, none does; grasps closing along the length stay.
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::none_of(seen.begin(), seen.end(), closes_across));
}

TEST(GraspCheck, AGraspMustAlsoHoldThePartsTwin) {
  // Pretend the box has a twin 20 mm along its length (a detection may be either): grasps near
  // one end of the box would close on air at the twin.
  const Scene s;
  GraspCheckParams p;
  p.max_grasps = 0;
  PartSurface surface(s.part, p.own_surface_m);
  const auto plain = GraspChecker(s.cloud, kDown, p).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{}, &surface);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.02, 0, 0);
  surface.twins = {T};
  const auto robust = GraspChecker(s.cloud, kDown, p).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{}, &surface);
  const auto holds_on_twin = [&](const CheckedGrasp& c) {
    const Eigen::Isometry3d X = T.inverse() * c.X_OG;
    return ContactsHold(ClosingContacts(s.part, ParallelGripper{}, X, c.opening_m), X, 0.5);
  };
  ASSERT_FALSE(robust.empty());
  EXPECT_LT(robust.size(), plain.size());
  EXPECT_FALSE(std::all_of(plain.begin(), plain.end(), holds_on_twin));
  EXPECT_TRUE(std::all_of(robust.begin(), robust.end(), holds_on_twin));
}

TEST(GraspCheck, KnownObstaclesBlockWhatTheSensorMissed) {
  // The cloud without the floor (as if unmeasured), the floor given as the cell's mesh: a grasp
  // whose fingertips go below the floor's top passes the cloud test and fails the obstacle.
  Scene s;
  geometry::PointCloud part_only;
  for (const auto& q : s.cloud.points) {
    if (q.z() < 0.7995f) part_only.points.push_back(q);
  }
  const geometry::TriangleMesh floor = Box({0.3, 0.3, 0.01});
  Eigen::Isometry3d X_SF = Eigen::Isometry3d::Identity();
  X_SF.translation() = Eigen::Vector3d(0, 0, 0.805);  // Its top at z = 0.8.
  // A registered grasp with its TCP 2 mm above the part's bottom: tips 8 mm into the floor.
  RegisteredGrasp low;
  low.X_OG.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  low.X_OG.translation() = Eigen::Vector3d(0, 0, -0.008);
  low.opening_m = 0.04;
  low.quality = 1;
  GraspChecker blind(part_only, kDown);
  ASSERT_EQ(blind.Check(s.part, s.X_SO, 0.9, {low}, ParallelGripper{}).size(), 1u);
  GraspChecker known(part_only, kDown);
  known.AddObstacle(floor, X_SF);
  EXPECT_TRUE(known.Check(s.part, s.X_SO, 0.9, {low}, ParallelGripper{}).empty());
  EXPECT_THROW(known.AddObstacle(geometry::TriangleMesh{}, X_SF), std::exception);
}

TEST(GraspCheck, ACoveredPartGetsNoGrasp) {
  Scene s;
  s.AddPlane(-0.1, 0.1, -0.1, 0.1, 0.75, 0.75);  // A plate 30 mm above the box's top.
  const GraspChecker checker(s.cloud, kDown);
  EXPECT_TRUE(checker.Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{}).empty());
}

std::vector<RegisteredGrasp> SuctionGrasps(const Scene& s) { return GenerateGrasps(s.part, SuctionGripper{}); }

TEST(GraspCheck, SuctionTakesTheFreeTopFaceOnly) {
  const Scene s;
  const GraspChecker checker(s.cloud, kDown);
  const auto grasps = SuctionGrasps(s);
  ASSERT_FALSE(grasps.empty());
  const auto checked = checker.Check(s.part, s.X_SO, 0.8, grasps, SuctionGripper{});
  ASSERT_FALSE(checked.empty());
  for (const auto& c : checked) {
    // On the top face (z = 0.78 in S), approached straight down.
    EXPECT_NEAR(c.X_SG.translation().z(), 0.78, 1e-6);
    EXPECT_GT(c.X_SG.linear().col(2).dot(kDown), 0.999);
    EXPECT_GT(c.graspability, 0.0);
    EXPECT_LE(c.graspability, 0.8 + 1e-12);
  }
  // The indexed check is the every-point one.
  const auto slow = checker.CheckBaseline(s.part, s.X_SO, 0.8, grasps, SuctionGripper{});
  ASSERT_EQ(slow.size(), checked.size());
  for (std::size_t i = 0; i < slow.size(); ++i) EXPECT_EQ(slow[i].clearance_m, checked[i].clearance_m);
}

TEST(GraspCheck, SuctionIsRefusedUnderACoverAndBesideATallNeighbour) {
  Scene covered;
  covered.AddPlane(-0.1, 0.1, -0.1, 0.1, 0.75, 0.75);  // A plate 30 mm above the top.
  EXPECT_TRUE(GraspChecker(covered.cloud, kDown).Check(covered.part, covered.X_SO, 0.9, SuctionGrasps(covered),
                                                       SuctionGripper{}).empty());
  // A wall 3 mm off the box's long side: rising 60 mm above the top, the 40 mm body (above the
  // 20 mm bellows) hits it wherever the cup sits on the 30 mm face; rising 15 mm, it stays below
  // the body and beside the 20 mm cup, and the grasps stay too.
  Scene tall, low;
  tall.AddPlane(-0.05, 0.05, 0.018, 0.018, 0.72, 0.80);
  low.AddPlane(-0.05, 0.05, 0.018, 0.018, 0.765, 0.80);
  EXPECT_TRUE(GraspChecker(tall.cloud, kDown).Check(tall.part, tall.X_SO, 0.9, SuctionGrasps(tall), SuctionGripper{}).empty());
  const auto beside = GraspChecker(low.cloud, kDown).Check(low.part, low.X_SO, 0.9, SuctionGrasps(low), SuctionGripper{});
  EXPECT_FALSE(beside.empty());
  for (const auto& c : beside) EXPECT_LT(c.clearance_m, 0.01);  // The wall is near the cup.
}

TEST(GraspCheck, TheTargetsOwnPointsAreNotObstacles) {
  const Scene s;
  GraspCheckParams blind;
  blind.own_surface_m = 0;  // Every point an obstacle: the part's own surface limits the clearance.
  const auto with = GraspChecker(s.cloud, kDown).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  const auto without = GraspChecker(s.cloud, kDown, blind).Check(s.part, s.X_SO, 0.9, Grasps(s), ParallelGripper{});
  ASSERT_FALSE(with.empty());
  double best_with = 0, best_without = 0;
  for (const auto& c : with) best_with = std::max(best_with, c.clearance_m);
  for (const auto& c : without) best_without = std::max(best_without, c.clearance_m);
  EXPECT_LE(best_without, ParallelGripper{}.clearance_m + 0.001);
  EXPECT_GT(best_with, best_without + 0.002);
}

TEST(GraspCheck, SymmetriesAddTheirGraspsAndBadInputIsRefused) {
  const Scene s;
  const auto grasps = Grasps(s);
  Eigen::Isometry3d half_turn = Eigen::Isometry3d::Identity();
  half_turn.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto both = WithSymmetries(grasps, {half_turn});
  ASSERT_EQ(both.size(), 2 * grasps.size());
  EXPECT_TRUE(both[grasps.size()].X_OG.isApprox(half_turn * grasps[0].X_OG));
  EXPECT_THROW(GraspChecker(s.cloud, Eigen::Vector3d::Zero()), spec::SpecError);
  const GraspChecker checker(s.cloud, kDown);
  EXPECT_THROW((void)checker.Check(s.part, s.X_SO, 1.5, grasps, ParallelGripper{}), spec::SpecError);
  // Surface samples drawn once give what each check draws itself; drawn for another own-point
  // distance, they are refused.
  const PartSurface surface(s.part, GraspCheckParams{}.own_surface_m);
  const auto drawn = checker.Check(s.part, s.X_SO, 0.9, grasps, ParallelGripper{});
  const auto shared = checker.Check(s.part, s.X_SO, 0.9, grasps, ParallelGripper{}, &surface);
  ASSERT_EQ(drawn.size(), shared.size());
  for (std::size_t i = 0; i < drawn.size(); ++i) EXPECT_EQ(drawn[i].clearance_m, shared[i].clearance_m);
  const PartSurface other(s.part, 0.01);
  EXPECT_THROW((void)checker.Check(s.part, s.X_SO, 0.9, grasps, ParallelGripper{}, &other), spec::SpecError);
  geometry::PointCloud nan = s.cloud;
  nan.points.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f);
  EXPECT_FALSE(GraspChecker(nan, kDown).Check(s.part, s.X_SO, 0.9, grasps, ParallelGripper{}).empty());
  EXPECT_TRUE(GraspChecker(geometry::PointCloud{}, kDown).Check(s.part, s.X_SO, 0.9, {}, ParallelGripper{}).empty());
}

TEST(GraspCheck, TurningAboutASymmetryAxisBringsTheApproachNearestTheOpening) {
  // A grasp approaching along -x of a part symmetric about the z axis through (0.01, 0, 0).
  RegisteredGrasp g;
  g.X_OG.linear() << 0, 0, -1, 0, 1, 0, 1, 0, 0;  // Columns: x_G = (0, 0, 1), z_G = (-1, 0, 0).
  g.X_OG.translation() = Eigen::Vector3d(0.03, 0, 0.005);
  const SymmetryAxis axis{Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.01, 0, 0)};
  const Eigen::Vector3d toward(0, 1, 0);
  const auto t = TurnedAboutAxis(g, axis, toward);
  ASSERT_TRUE(t.has_value());
  EXPECT_TRUE(t->X_OG.linear().col(2).isApprox(toward, 1e-9));
  // A turn about the axis: the distance to it and the height along it are kept.
  const auto off_axis = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(p.x() - 0.01, p.y()).norm(); };
  EXPECT_NEAR(off_axis(t->X_OG.translation()), off_axis(g.X_OG.translation()), 1e-12);
  EXPECT_NEAR(t->X_OG.translation().z(), 0.005, 1e-12);
  // Toward a direction with a component along the axis: the nearest turn is still the one that
  // points the approach's part square to the axis along the direction's.
  const auto tilted = TurnedAboutAxis(g, axis, Eigen::Vector3d(0, 1, 1).normalized());
  ASSERT_TRUE(tilted.has_value());
  EXPECT_TRUE(tilted->X_OG.linear().col(2).isApprox(toward, 1e-9));
  // Already there (under the least turn), or approaching along the axis: no copy.
  EXPECT_FALSE(TurnedAboutAxis(*t, axis, toward, 0.01).has_value());
  RegisteredGrasp along = g;
  along.X_OG.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  EXPECT_FALSE(TurnedAboutAxis(along, axis, toward).has_value());
}

}  // namespace
}  // namespace binpick::grasp
