#include "binpick/subsystems/ws_recognition.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "binpick/geometry/errors.h"
#include "binpick/module/spec/error.h"
#include "tests/support/box_scene.h"
#include "tests/support/scratch_dir.h"

namespace binpick::subsystems {
namespace {

using Eigen::Vector3d;
using testing::MakeScene;
using testing::Render;
using testing::Scene;

spec::Area3D Area(const Vector3d& a, const Vector3d& b) {
  spec::Area3D area;
  area.start.position = {a.x(), a.y(), a.z()};
  area.end.position = {b.x(), b.y(), b.z()};
  return area;
}

sensor::FixedSensor SensorOf(const Scene& s, const std::string& name = "overhead") { return {name, s.camera.K, s.camera.X_WS}; }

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
  EXPECT_EQ(before->At({0.05, 0.02, 0.058}), perception::Occupancy::kOccupied);
  // The low box is taken away; after a few frames the map sees the table through it.
  s.objects.erase(s.objects.begin() + 1);
  for (int i = 0; i < 5; ++i) (void)ws.ProcessFrame("overhead", Render(s, 20 + static_cast<std::uint64_t>(i)));
  EXPECT_EQ(before->At({0.05, 0.02, 0.058}), perception::Occupancy::kOccupied);
  const auto after = ws.Snapshot();
  EXPECT_NE(after, before);
  EXPECT_EQ(after->At({0.05, 0.02, 0.058}), perception::Occupancy::kFree);
  binpick::testing::ScratchDir dir("binpick_ws");
  ws.SaveMap(dir.str() + "/ws.bt");
  EXPECT_EQ(perception::OccupancyMap::ReadBt(dir.str() + "/ws.bt").At({0.05, 0.02, 0.058}), perception::Occupancy::kFree);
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
  sensor::FixedSensor bad = SensorOf(s);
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
}  // namespace binpick::subsystems
