#include "perception/ws_recognition.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "datasets/depth_sensor.h"
#include "datasets/scenes.h"
#include "module/spec/error.h"
#include "perception/geometry/errors.h"
#include "perception/geometry/parallel.h"
#include "perception/internal/octree.h"
#include "tests/support/scratch_dir.h"

namespace binpick::perception {
namespace {

using Eigen::Vector3d;

// A table (top at z = 0) with two boxes on it, seen from above by a VGA camera.
struct Scene {
  std::vector<datasets::SceneObject> objects;
  datasets::Camera camera;
};

datasets::SceneObject BoxAt(const Vector3d& size, const Vector3d& centre, std::int32_t label) {
  datasets::SceneObject o;
  o.mesh = std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh(size));
  o.X_WO = Eigen::Translation3d(centre) * Eigen::Isometry3d::Identity();
  o.label = label;
  return o;
}

Scene MakeScene(const Vector3d& camera_at = {0, 0, 0.8}) {
  Scene s;
  s.objects.push_back(BoxAt({1.5, 1.5, 0.04}, {0, 0, -0.02}, -2));
  s.objects.push_back(BoxAt({0.10, 0.08, 0.06}, {0.05, 0.02, 0.03}, 0));
  s.objects.push_back(BoxAt({0.05, 0.05, 0.12}, {-0.12, -0.06, 0.06}, 1));
  s.camera = datasets::CameraPreset("vga");
  // Looking down: optical z along world -z, image x along world x.
  s.camera.X_WS = Eigen::Translation3d(camera_at) * Eigen::AngleAxisd(M_PI, Vector3d::UnitX());
  return s;
}

geometry::DepthImage Render(const Scene& s, std::uint64_t seed = 7) {
  const datasets::DepthSensor sensor(s.objects);
  return sensor.Render(s.camera, datasets::SensorArtefacts::Typical(seed)).depth;
}

std::vector<Eigen::Vector3f> PointsW(const geometry::DepthImage& d, const datasets::Camera& c) {
  std::vector<Eigen::Vector3f> out;
  for (int v = 0; v < d.height; ++v) {
    for (int u = 0; u < d.width; ++u) {
      if (d.at(u, v) > 0) out.push_back((c.X_WS * c.K.Unproject(u, v, d.at(u, v))).cast<float>());
    }
  }
  return out;
}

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

spec::Area3D Area(const Vector3d& a, const Vector3d& b) {
  spec::Area3D area;
  area.start.position = {a.x(), a.y(), a.z()};
  area.end.position = {b.x(), b.y(), b.z()};
  return area;
}

FixedSensor SensorOf(const Scene& s, const std::string& name = "overhead") { return {name, s.camera.K, s.camera.X_WS}; }

TEST(WsRecognizer, PublishesPresencePerAreaAndDecimatedPoints) {
  const Scene s = MakeScene();
  WsRecognizerOptions options;
  options.areas = {Area({0.0, -0.02, 0.04}, {0.1, 0.06, 0.1}),    // Over the low box's top.
                   Area({0.3, 0.3, 0.05}, {0.45, 0.45, 0.3})};   // Empty air.
  options.max_point_infos = 500;
  WsRecognizer ws({SensorOf(s)}, options);
  std::vector<spec::WsRecognitionResult> seen;
  auto subscription = ws.Subscribe([&](const spec::WsRecognitionResult& r) { seen.push_back(r); });
  const WsFrameReport report = ws.ProcessFrame("overhead", Render(s));
  std::printf("VGA frame: %zu points, map %.1f ms, whole frame %.1f ms, %zu occupied voxels\n", report.insert.points,
              report.insert.milliseconds, report.milliseconds, report.occupied_voxels);
  ASSERT_EQ(seen.size(), 1u);
  const auto& obstacles = seen[0].obstacles;
  ASSERT_GE(obstacles.size(), 2u);
  EXPECT_TRUE(std::get<spec::HumanObstaclePresence>(obstacles[0]).present);
  EXPECT_FALSE(std::get<spec::HumanObstaclePresence>(obstacles[1]).present);
  const std::size_t points = obstacles.size() - 2;
  EXPECT_LE(points, 500u);
  EXPECT_GE(points, 400u);
  EXPECT_GT(report.occupied_voxels, 500u);
  // Points are in the sensor frame: in front of the camera, within its range.
  for (std::size_t i = 2; i < obstacles.size(); ++i) {
    const Vector3d p_S = spec::ToVector3(std::get<spec::PointInfo>(obstacles[i]).position);
    EXPECT_GT(p_S.z(), 0.6);
    EXPECT_LT(p_S.z(), 0.9);
  }
  EXPECT_EQ(ws.last_result().obstacles.size(), obstacles.size());
  subscription.Reset();
  (void)ws.ProcessFrame("overhead", Render(s, 8));
  EXPECT_EQ(seen.size(), 1u);
}

TEST(WsRecognizer, SelfFilterDropsTheRobotAndTheHeldPart) {
  const Scene s = MakeScene();
  WsRecognizerOptions options;
  options.areas = {Area({-0.15, -0.09, 0.10}, {-0.09, -0.03, 0.14}),  // The tall box's top.
                   Area({0.0, -0.02, 0.04}, {0.1, 0.06, 0.1})};       // The low box's top.
  WsRecognizer ws({SensorOf(s)}, options);
  FilterShape link;
  link.kind = FilterShape::Kind::kCapsule;
  link.name = "forearm";
  link.X_WB = Eigen::Translation3d(-0.12, -0.06, 0.06) * Eigen::Isometry3d::Identity();
  link.size = {0.04, 0.12, 0};  // Radius 4 cm (+1 cm padding), 12 cm axis: covers the tall box.
  ws.SetRobotShapes({link});
  FilterShape part;
  part.kind = FilterShape::Kind::kBox;
  part.X_WB = Eigen::Translation3d(0.05, 0.02, 0.03) * Eigen::Isometry3d::Identity();
  part.size = {0.10, 0.08, 0.06};
  ws.SetHeldPart(part);
  const WsFrameReport report = ws.ProcessFrame("overhead", Render(s));
  EXPECT_GT(report.insert.filtered, 1000u);
  const auto r = ws.last_result();
  EXPECT_FALSE(std::get<spec::HumanObstaclePresence>(r.obstacles[0]).present);
  EXPECT_FALSE(std::get<spec::HumanObstaclePresence>(r.obstacles[1]).present);
  // Without the filter both are there.
  ws.SetRobotShapes({});
  ws.SetHeldPart(std::nullopt);
  (void)ws.ProcessFrame("overhead", Render(s, 9));
  const auto r2 = ws.last_result();
  EXPECT_TRUE(std::get<spec::HumanObstaclePresence>(r2.obstacles[0]).present);
  EXPECT_TRUE(std::get<spec::HumanObstaclePresence>(r2.obstacles[1]).present);
}

TEST(WsRecognizer, SnapshotStaysAsItWasWhileTheNextFrameGoesIn) {
  Scene s = MakeScene();
  WsRecognizer ws({SensorOf(s)});
  (void)ws.ProcessFrame("overhead", Render(s));
  const auto before = ws.Snapshot();
  EXPECT_EQ(ws.Snapshot(), before);  // No frame since: the same copy.
  EXPECT_EQ(before->At({0.05, 0.02, 0.058}), Occupancy::kOccupied);
  // The low box is taken away; after a few frames the map sees the table through it.
  s.objects.erase(s.objects.begin() + 1);
  for (int i = 0; i < 5; ++i) (void)ws.ProcessFrame("overhead", Render(s, 20 + static_cast<std::uint64_t>(i)));
  EXPECT_EQ(before->At({0.05, 0.02, 0.058}), Occupancy::kOccupied);
  const auto after = ws.Snapshot();
  EXPECT_NE(after, before);
  EXPECT_EQ(after->At({0.05, 0.02, 0.058}), Occupancy::kFree);
  binpick::testing::ScratchDir dir("binpick_ws");
  ws.SaveMap(dir.str() + "/ws.bt");
  EXPECT_EQ(OccupancyMap::ReadBt(dir.str() + "/ws.bt").At({0.05, 0.02, 0.058}), Occupancy::kFree);
}

TEST(WsRecognizer, TwoSensorsFillOneMap) {
  const Scene a = MakeScene({0, 0, 0.8});
  Scene b = MakeScene({0.3, 0.0, 0.8});
  WsRecognizer ws({SensorOf(a, "left"), SensorOf(b, "right")});
  (void)ws.ProcessFrame("left", Render(a));
  const std::size_t one = ws.Snapshot()->OccupiedVoxels().size();
  (void)ws.ProcessFrame("right", Render(b));
  EXPECT_GT(ws.Snapshot()->OccupiedVoxels().size(), one);
}

TEST(WsRecognizer, BadInputGetsClearErrors) {
  const Scene s = MakeScene();
  EXPECT_THROW(WsRecognizer({}), spec::SpecError);
  EXPECT_THROW(WsRecognizer({SensorOf(s), SensorOf(s)}), spec::SpecError);  // Duplicate name.
  FixedSensor bad = SensorOf(s);
  bad.K.fx = 0;
  EXPECT_THROW(WsRecognizer({bad}), spec::SpecError);
  bad = SensorOf(s);
  bad.X_WS.translation().x() = std::nan("");
  EXPECT_THROW(WsRecognizer({bad}), spec::SpecError);
  WsRecognizerOptions inverted;
  inverted.areas = {Area({0.1, 0, 0}, {0.0, 0.1, 0.1})};
  try {
    WsRecognizer ws({SensorOf(s)}, inverted);
    FAIL() << "an inverted area was accepted";
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("areas[0]"), std::string::npos) << e.what();
  }

  WsRecognizer ws({SensorOf(s)});
  try {
    (void)ws.ProcessFrame("side", Render(s));
    FAIL() << "an unknown sensor was accepted";
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown sensor 'side' (known: overhead)"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)ws.ProcessFrame("overhead", geometry::DepthImage(320, 240)), spec::SpecError);
  FilterShape nan_shape;
  nan_shape.size = {std::nan(""), 0, 0};
  EXPECT_THROW(ws.SetRobotShapes({nan_shape}), spec::SpecError);
  EXPECT_EQ(ws.Snapshot()->size(), 0u);  // Nothing went in.

  // NaN and negative depths are skipped and counted; an empty frame changes nothing.
  geometry::DepthImage d = Render(s);
  d.at(10, 10) = std::nanf("");
  d.at(11, 10) = -1.0f;
  const WsFrameReport report = ws.ProcessFrame("overhead", d);
  EXPECT_EQ(report.invalid_pixels, 2u);
  const std::size_t nodes = ws.Snapshot()->size();
  const WsFrameReport empty = ws.ProcessFrame("overhead", geometry::DepthImage(640, 480));
  EXPECT_EQ(empty.insert.points, 0u);
  EXPECT_EQ(ws.Snapshot()->size(), nodes);
}

}  // namespace
}  // namespace binpick::perception
