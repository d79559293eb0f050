// The occupancy map (OctoMap behind binpick's own insertion), against OctoMap's own insertion.
#include "binpick/perception/occupancy_map.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"
#include "binpick/module/spec/error.h"
#include "binpick/perception/internal/octree.h"
#include "tests/support/box_scene.h"
#include "tests/support/scratch_dir.h"

namespace binpick::perception {
namespace {

using Eigen::Vector3d;
using testing::MakeScene;
using testing::PointsW;
using testing::Render;
using testing::Scene;

void StockInsert(octomap::OcTree& tree, const std::vector<Eigen::Vector3f>& points, const Vector3d& origin,
                 double range) {
  octomap::Pointcloud cloud;
  for (const auto& p : points) cloud.push_back(p.x(), p.y(), p.z());
  tree.insertPointCloud(cloud, octomap::point3d(static_cast<float>(origin.x()), static_cast<float>(origin.y()),
                                                static_cast<float>(origin.z())),
                        range, false, true);
}

TEST(OccupancyMap, BuildsTheTreeOctoMapsInsertPointCloudBuilds) {
  // Two frames from two viewpoints (the second updates a map with pruned free space), a
  // range that cuts the table's far corners for the second.
  OccupancyMapOptions options;
  options.max_range_m = 1.0;
  OccupancyMap map(options);
  internal::Octree stock(options.resolution_m);
  internal::Configure(stock, options);
  for (const Vector3d& at : {Vector3d(0, 0, 0.8), Vector3d(0.25, -0.1, 0.9)}) {
    const Scene s = MakeScene(at);
    const auto points = PointsW(Render(s), s.camera);
    const InsertStats stats = InsertPoints(map, points, at);
    EXPECT_EQ(stats.points, points.size());
    EXPECT_GT(stats.endpoints, 1000u);
    StockInsert(stock, points, at, options.max_range_m);
  }
  const internal::TreeAgreement g = internal::CompareTrees(map.impl().tree, stock);
  ASSERT_GT(g.occupied, 10000u);
  ASSERT_GT(g.free, 1000000u);
  EXPECT_GE(g.occupied_share(), 0.99);
  EXPECT_GE(g.free_share(), 0.99);
  // In fact the same tree.
  EXPECT_EQ(g.occupied_same, g.occupied);
  EXPECT_EQ(g.free_same, g.free);
  EXPECT_EQ(map.size(), stock.size());
}

TEST(OccupancyMap, TheSameTreeForAnyThreadCount) {
  const Scene s = MakeScene();
  const auto points = PointsW(Render(s), s.camera);
  SetThreadCount(1);
  OccupancyMap one;
  (void)InsertPoints(one, points, Vector3d(0, 0, 0.8));
  for (const int threads : {2, 8}) {
    SetThreadCount(threads);
    OccupancyMap many;
    (void)InsertPoints(many, points, Vector3d(0, 0, 0.8));
    const internal::TreeAgreement g = internal::CompareTrees(many.impl().tree, one.impl().tree);
    ASSERT_GT(g.occupied, 1000u);
    EXPECT_EQ(g.occupied_same, g.occupied) << threads << " threads";
    EXPECT_EQ(g.free_same, g.free) << threads << " threads";
    EXPECT_EQ(many.size(), one.size()) << threads << " threads";
  }
  SetThreadCount(0);
}

TEST(OccupancyMap, MarksHitsOccupiedAndTheRaysFree) {
  const Scene s = MakeScene();
  OccupancyMap map;
  InsertPoints(map, PointsW(Render(s), s.camera), s.camera.X_WS.translation());
  EXPECT_EQ(map.At({0.05, 0.02, 0.058}), Occupancy::kOccupied);   // The low box's top.
  EXPECT_EQ(map.At({0.05, 0.02, 0.2}), Occupancy::kFree);         // Above it.
  EXPECT_EQ(map.At({0.05, 0.02, 0.03}), Occupancy::kUnknown);     // Inside it: never seen.
  EXPECT_EQ(map.At({0.0, 0.0, 0.9}), Occupancy::kUnknown);        // Behind the camera.
  EXPECT_EQ(map.At({std::nan(""), 0.0, 0.5}), Occupancy::kUnknown);
  const auto in_box = map.OccupiedVoxelsIn(Eigen::AlignedBox3d(Vector3d(0.0, -0.02, 0.05), Vector3d(0.1, 0.06, 0.07)));
  EXPECT_GT(in_box.size(), 100u);
  EXPECT_TRUE(map.OccupiedVoxelsIn(Eigen::AlignedBox3d(Vector3d(0.3, 0.3, 0.2), Vector3d(0.4, 0.4, 0.3))).empty());
}

TEST(OccupancyMap, RangeDropsFarHitsAndKeepsTheirFreeSpace) {
  const Scene s = MakeScene();
  OccupancyMapOptions options;
  options.max_range_m = 0.75;  // The table (0.8 m) is out of range, the box tops are not.
  OccupancyMap map(options);
  InsertPoints(map, PointsW(Render(s), s.camera), s.camera.X_WS.translation());
  EXPECT_EQ(map.At({0.3, 0.3, 0.0}), Occupancy::kUnknown);
  EXPECT_EQ(map.At({0.15, 0.15, 0.4}), Occupancy::kFree);
  EXPECT_EQ(map.At({-0.12, -0.06, 0.118}), Occupancy::kOccupied);  // The tall box's top at 0.68 m.
}

TEST(OccupancyMap, DroppedPointsClearSpaceButAreNoHits) {
  const Scene s = MakeScene();
  const auto points = PointsW(Render(s), s.camera);
  std::vector<bool> drop(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) drop[i] = points[i].z() > 0.1;  // The tall box's top.
  OccupancyMap map;
  const InsertStats stats = InsertPoints(map, points, s.camera.X_WS.translation(), &drop);
  EXPECT_GT(stats.filtered, 500u);
  EXPECT_NE(map.At({-0.12, -0.06, 0.118}), Occupancy::kOccupied);
  EXPECT_EQ(map.At({-0.12, -0.06, 0.3}), Occupancy::kFree);
  EXPECT_EQ(map.At({0.05, 0.02, 0.058}), Occupancy::kOccupied);
}

TEST(OccupancyMap, BadInputIsRefusedOrSkipped) {
  OccupancyMap map;
  std::vector<Eigen::Vector3f> points{{0.f, 0.f, 0.f}, {std::nanf(""), 0.f, 0.f}, {INFINITY, 0.f, 1.f}};
  EXPECT_THROW(InsertPoints(map, points, Vector3d(std::nan(""), 0, 1)), spec::SpecError);
  std::vector<bool> wrong(2);
  EXPECT_THROW(InsertPoints(map, points, Vector3d(0, 0, 1), &wrong), spec::SpecError);
  EXPECT_EQ(map.size(), 0u);  // Nothing half-applied.
  const InsertStats stats = InsertPoints(map, points, Vector3d(0, 0, 1));
  EXPECT_EQ(stats.points, 1u);  // The NaN and infinite points are skipped.
  EXPECT_EQ(map.At({0, 0, 0.001}), Occupancy::kOccupied);
  EXPECT_EQ(InsertPoints(map, {}, Vector3d(0, 0, 1)).points, 0u);
  OccupancyMapOptions bad;
  bad.resolution_m = 0;
  EXPECT_THROW(OccupancyMap{bad}, spec::SpecError);
  bad = {};
  bad.prob_hit = 0.3;
  EXPECT_THROW(OccupancyMap{bad}, spec::SpecError);
}

TEST(OccupancyMap, WritesAndReadsBt) {
  const Scene s = MakeScene();
  OccupancyMap map;
  InsertPoints(map, PointsW(Render(s), s.camera), s.camera.X_WS.translation());
  binpick::testing::ScratchDir dir("binpick_bt");
  const std::string path = dir.str() + "/map.bt";
  map.WriteBt(path);
  const OccupancyMap back = OccupancyMap::ReadBt(path);
  EXPECT_DOUBLE_EQ(back.resolution(), map.resolution());
  EXPECT_EQ(back.At({0.05, 0.02, 0.058}), Occupancy::kOccupied);
  EXPECT_EQ(back.At({0.05, 0.02, 0.2}), Occupancy::kFree);
  EXPECT_EQ(back.OccupiedVoxels().size(), map.OccupiedVoxels().size());
  EXPECT_EQ(map.ToBt().substr(0, 28), "# Octomap OcTree binary file");

  EXPECT_THROW(OccupancyMap::ReadBt(dir.str() + "/missing.bt"), geometry::GeometryError);
  std::ofstream(dir.str() + "/junk.bt") << "not a map\n";
  EXPECT_THROW(OccupancyMap::ReadBt(dir.str() + "/junk.bt"), geometry::GeometryError);
  const std::string bytes = map.ToBt();
  std::ofstream(dir.str() + "/cut.bt", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_THROW(OccupancyMap::ReadBt(dir.str() + "/cut.bt"), geometry::GeometryError);
  EXPECT_THROW(map.WriteBt(dir.str() + "/no/such/dir/map.bt"), geometry::GeometryError);
}

}  // namespace
}  // namespace binpick::perception
