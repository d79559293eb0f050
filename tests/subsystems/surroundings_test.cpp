#include "binpick/subsystems/surroundings_recognition.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "binpick/module/spec/error.h"
#include "tests/subsystems/surroundings_cell.h"

namespace binpick::subsystems {
namespace {

using binpick::testing::SurroundingsCell;

bool Intruded(const spec::SurroundingRecognitionResult& r, spec::AreaCategory c) {
  for (const auto& info : r.intrusions) {
    if (info.category == c) return info.intruded;
  }
  ADD_FAILURE() << "no intrusion info for the category";
  return false;
}

datasets::SceneObject Crate(const Eigen::Vector3d& centre) {
  datasets::SceneObject o;
  o.mesh = std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.3, 0.3, 0.4}));
  o.X_WO = Eigen::Translation3d(centre) * Eigen::Isometry3d::Identity();
  o.label = 5;
  return o;
}

SurroundingsOptions Fast() {
  SurroundingsOptions o;
  o.background_frames = 5;
  return o;
}

TEST(IntrusionDetector, RefusesAreasItCannotWatchAndSetsTheRest) {
  const SurroundingsCell cell;
  IntrusionDetector detector(cell.Sensor());
  spec::AreaSettingList list = cell.Areas();
  spec::AreaSetting inverted = list.settings[0];
  std::swap(inverted.area.start, inverted.area.end);
  spec::AreaSetting nan = list.settings[0];
  nan.area.start.position[1] = std::nan("");
  spec::AreaSetting far_away{SurroundingsCell::ToArea({Eigen::Vector3d(20, 20, 0), Eigen::Vector3d(21, 21, 2)}),
                             spec::AreaCategory::kCollaborative};
  spec::AreaSetting behind{SurroundingsCell::ToArea({Eigen::Vector3d(-1, -1, 4.5), Eigen::Vector3d(1, 1, 5)}),
                           spec::AreaCategory::kCollaborative};
  list.settings.insert(list.settings.end(), {inverted, nan, far_away, behind});
  const spec::AreaSettingOutcome outcome = detector.SetMonitoringAreas(list);
  EXPECT_EQ(outcome.result, spec::SettingResult::kFailed);
  ASSERT_EQ(outcome.refused.size(), 4u);
  EXPECT_EQ(outcome.refused[0].first, 2u);
  EXPECT_NE(outcome.refused[0].second.find("start"), std::string::npos) << outcome.refused[0].second;
  EXPECT_EQ(outcome.refused[1].first, 3u);
  EXPECT_EQ(outcome.refused[2].first, 4u);
  EXPECT_NE(outcome.refused[2].second.find("outside the view of sensor 'ceiling'"), std::string::npos);
  EXPECT_EQ(outcome.refused[3].first, 5u);
  EXPECT_EQ(detector.SetMonitoringAreas(cell.Areas()).result, spec::SettingResult::kSucceeded);
  EXPECT_EQ(detector.SetMonitoringAreas({}).result, spec::SettingResult::kSucceeded);
}

TEST(IntrusionDetector, EveryCyclePublishesBothCategoriesFailSafeWhileLearning) {
  const SurroundingsCell cell;
  IntrusionDetector detector(cell.Sensor(), Fast());
  ASSERT_EQ(detector.SetMonitoringAreas(cell.Areas()).result, spec::SettingResult::kSucceeded);
  int published = 0;
  auto sub = detector.Subscribe([&](const spec::SurroundingRecognitionResult& r) {
    ++published;
    EXPECT_EQ(r.intrusions.size(), 2u);
  });
  for (std::uint64_t i = 0; i < 5; ++i) {
    const auto r = detector.ProcessFrame(cell.Render(i));
    EXPECT_TRUE(Intruded(r, spec::AreaCategory::kCollaborative));  // Cannot vouch yet.
  }
  EXPECT_TRUE(detector.background_ready());
  bool clear = false;
  for (std::uint64_t i = 5; i < 12; ++i) {
    const auto r = detector.ProcessFrame(cell.Render(i));
    clear = !Intruded(r, spec::AreaCategory::kCollaborative) && !Intruded(r, spec::AreaCategory::kNonCollaborative);
    EXPECT_FALSE(detector.last_report().area_intruded[0]);
  }
  EXPECT_TRUE(clear);
  EXPECT_EQ(published, 12);
}

TEST(IntrusionDetector, ReportsAnObjectInItsAreaAfterTheDebounceAndClearsWhenItGoes) {
  const SurroundingsCell cell;
  IntrusionDetector detector(cell.Sensor(), Fast());
  ASSERT_EQ(detector.SetMonitoringAreas(cell.Areas()).result, spec::SettingResult::kSucceeded);
  std::uint64_t seed = 0;
  for (int i = 0; i < 10; ++i) (void)detector.ProcessFrame(cell.Render(seed++));
  const std::vector<datasets::SceneObject> crate{Crate({0.8, 0.3, 0.2})};  // In the collaborative area.
  auto r = detector.ProcessFrame(cell.Render(seed++, crate));
  EXPECT_TRUE(detector.last_report().area_intruded[0]);
  EXPECT_FALSE(detector.last_report().area_intruded[1]);
  EXPECT_FALSE(Intruded(r, spec::AreaCategory::kCollaborative));  // One frame: not yet.
  r = detector.ProcessFrame(cell.Render(seed++, crate));
  EXPECT_TRUE(Intruded(r, spec::AreaCategory::kCollaborative));
  EXPECT_FALSE(Intruded(r, spec::AreaCategory::kNonCollaborative));
  for (int i = 0; i < 4; ++i) {
    r = detector.ProcessFrame(cell.Render(seed++));
    EXPECT_TRUE(Intruded(r, spec::AreaCategory::kCollaborative));
  }
  r = detector.ProcessFrame(cell.Render(seed++));  // The fifth clear frame.
  EXPECT_FALSE(Intruded(r, spec::AreaCategory::kCollaborative));
  // The same crate outside both areas intrudes none.
  const std::vector<datasets::SceneObject> outside{Crate({2.0, 0.3, 0.2})};
  for (int i = 0; i < 3; ++i) r = detector.ProcessFrame(cell.Render(seed++, outside));
  EXPECT_FALSE(Intruded(r, spec::AreaCategory::kCollaborative));
  EXPECT_FALSE(Intruded(r, spec::AreaCategory::kNonCollaborative));
  EXPECT_GE(detector.last_report().clusters, 1u);
}

// Frames of the empty cell with fresh noise, or failures on demand.
class CellSource final : public sensor::DepthSource {
 public:
  explicit CellSource(const SurroundingsCell& cell) : cell_(cell) {}
  sensor::StampedDepthFrame Capture(const spec::StopCondition&) override {
    if (fail) throw std::runtime_error("sensor unplugged");
    sensor::StampedDepthFrame f;
    f.depth = cell_.Render(seed_++);
    f.K = cell_.camera.K;
    f.X_WS = cell_.camera.X_WS;
    return f;
  }
  bool fail = false;

 private:
  const SurroundingsCell& cell_;
  std::uint64_t seed_ = 100;
};

TEST(IntrusionDetector, RunPublishesEveryCycleAndFailsSafeWithoutFrames) {
  const SurroundingsCell cell;
  SurroundingsOptions options = Fast();
  options.leave_frames = 2;
  IntrusionDetector detector(cell.Sensor(), options);
  ASSERT_EQ(detector.SetMonitoringAreas(cell.Areas()).result, spec::SettingResult::kSucceeded);
  std::vector<bool> beats;
  std::atomic<bool> enough{false};
  auto sub = detector.Subscribe([&](const spec::SurroundingRecognitionResult& r) {
    beats.push_back(Intruded(r, spec::AreaCategory::kCollaborative));
    if (beats.size() == 40) enough = true;
  });
  CellSource source(cell);
  const auto t0 = std::chrono::steady_clock::now();
  auto stats = detector.Run(source, spec::StopCondition::OnFlag(&enough));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("40 cycles in %.2f s: %.1f Hz\n", seconds, 40 / seconds);  // Measured, not asserted.
  EXPECT_EQ(stats.cycles, 40u);
  EXPECT_EQ(stats.failed_frames, 0u);
  ASSERT_EQ(beats.size(), 40u);
  EXPECT_TRUE(beats.front());  // Learning: fail-safe.
  EXPECT_FALSE(beats.back());  // Learned and clear.
  // The sensor fails: every cycle still publishes, intruded.
  source.fail = true;
  beats.clear();
  enough = false;
  stats = detector.Run(source, spec::StopCondition::OnFlag(&enough));
  EXPECT_EQ(stats.cycles, 40u);
  EXPECT_EQ(stats.failed_frames, 40u);
  ASSERT_EQ(beats.size(), 40u);
  for (bool intruded : beats) EXPECT_TRUE(intruded);
  EXPECT_THROW(detector.Run(source, {}, 0.0), spec::SpecError);
}

TEST(IntrusionDetector, BadInputGetsClearErrors) {
  const SurroundingsCell cell;
  sensor::FixedSensor bad = cell.Sensor();
  bad.K.width = 0;
  EXPECT_THROW(IntrusionDetector{bad}, spec::SpecError);
  SurroundingsOptions options;
  options.enter_frames = 0;
  EXPECT_THROW(IntrusionDetector(cell.Sensor(), options), spec::SpecError);
  IntrusionDetector detector(cell.Sensor(), Fast());
  try {
    (void)detector.ProcessFrame(geometry::DepthImage(320, 240));
    FAIL() << "a frame of the wrong size was accepted";
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("320x240"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(detector.background_ready());  // Nothing was learned from it.
  geometry::DepthImage d = cell.Render(1);
  for (int u = 0; u < 100; ++u) d.at(u, 5) = std::nanf("");
  d.at(3, 3) = -2.0f;
  for (int i = 0; i < 8; ++i) (void)detector.ProcessFrame(d);
  EXPECT_EQ(detector.last_report().foreground_pixels, 0u);
  EXPECT_THROW(detector.Subscribe(nullptr), spec::SpecError);
}

}  // namespace
}  // namespace binpick::subsystems
