// Issue 6's surroundings goals on the synthetic cell (fixed seeds of this file only):
// - a person walking into the collaborative area, on into the non-collaborative area and out
//   is reported within 2 frames (30 Hz) of the first frame in which at least 1% of the body's
//   volume is inside each area, and cleared after leaving;
// - no intrusion is reported in 1000 empty noisy frames.
#include <gtest/gtest.h>

#include <cstdio>

#include "binpick/datasets/person.h"
#include "binpick/subsystems/surroundings_recognition.h"
#include "tests/subsystems/surroundings_cell.h"

namespace binpick::subsystems {
namespace {

using binpick::testing::SurroundingsCell;
constexpr double kFrameS = 1.0 / 30;

bool Intruded(const spec::SurroundingRecognitionResult& r, spec::AreaCategory c) {
  for (const auto& info : r.intrusions) {
    if (info.category == c) return info.intruded;
  }
  return false;
}

struct Walk {
  std::vector<Eigen::Vector2d> path;
  double speed;
  double height;
};

TEST(SurroundingsAccuracy, WalkingPersonIsReportedWithinTwoFrames) {
  const SurroundingsCell cell;
  // In from +x through the collaborative area into the non-collaborative one, out along +y;
  // in from -y straight into the non-collaborative one; a fast, tall walker; a short one.
  const std::vector<Walk> walks = {
      {{{2.2, 0.1}, {-0.5, 0.1}, {-0.5, 2.2}}, 1.2, 1.75},
      {{{0.0, -2.0}, {0.0, 0.0}, {2.2, -0.3}}, 1.0, 1.65},
      {{{2.2, -0.5}, {0.9, -0.5}, {-0.6, 0.6}, {-0.6, 2.2}}, 1.6, 1.90},
      {{{1.5, 2.2}, {0.6, 0.4}, {0.0, -0.3}, {0.0, -2.2}}, 0.8, 1.55},
  };
  int checked = 0;
  for (std::size_t w = 0; w < walks.size(); ++w) {
    IntrusionDetector detector(cell.Sensor());
    ASSERT_EQ(detector.SetMonitoringAreas(cell.Areas()).result, spec::SettingResult::kSucceeded);
    std::uint64_t seed = 1000 * (w + 1);
    for (int i = 0; i < 35; ++i) (void)detector.ProcessFrame(cell.Render(seed++));  // Learn, clear.
    const datasets::WalkingPerson person(walks[w].path, walks[w].speed, walks[w].height);
    const int frames = static_cast<int>(person.duration() / kFrameS) + 10;
    const std::pair<spec::AreaCategory, Eigen::AlignedBox3d> areas[] = {
        {spec::AreaCategory::kCollaborative, cell.collaborative},
        {spec::AreaCategory::kNonCollaborative, cell.non_collaborative}};
    // Frames: first and last with >= 1% of the body inside, with any of it inside (touching),
    // first and last reported.
    std::array<int, 2> first_inside{-1, -1}, last_inside{-1, -1}, first_touch{-1, -1}, last_touch{-1, -1},
        first_reported{-1, -1}, last_reported{-1, -1};
    double worst_ms = 0;
    for (int f = 0; f < frames; ++f) {
      const auto body = person.BodyAt(f * kFrameS);
      const auto r = detector.ProcessFrame(cell.Render(seed++, datasets::BodyObjects(body)));
      worst_ms = std::max(worst_ms, detector.last_report().milliseconds);
      for (int a = 0; a < 2; ++a) {
        const double fraction = datasets::VolumeFractionInside(body, areas[a].second);
        if (fraction >= 0.01 && first_inside[a] < 0) first_inside[a] = f;
        if (fraction >= 0.01) last_inside[a] = f;
        if (fraction > 0 && first_touch[a] < 0) first_touch[a] = f;
        if (fraction > 0) last_touch[a] = f;
        const bool reported = Intruded(r, areas[a].first);
        if (reported && first_reported[a] < 0) first_reported[a] = f;
        if (reported) last_reported[a] = f;
      }
    }
    for (int a = 0; a < 2; ++a) {
      std::printf("walk %zu area %d: touched %d-%d, 1%% inside %d-%d, reported %d-%d (worst %.2f ms/frame)\n", w, a,
                  first_touch[a], last_touch[a], first_inside[a], last_inside[a], first_reported[a], last_reported[a],
                  worst_ms);
      if (first_inside[a] < 0) {
        EXPECT_LT(first_reported[a], 0) << "walk " << w << " area " << a << ": reported but never entered";
        continue;
      }
      ++checked;
      // The goal: reported at most 2 frames after 1% is inside. Earlier is allowed once the body
      // touches the area (a hand or foot inside first), not before.
      EXPECT_LE(first_reported[a], first_inside[a] + 2) << "walk " << w << " area " << a;
      EXPECT_GE(first_reported[a], first_touch[a]) << "walk " << w << " area " << a << ": reported before touching";
      // Cleared once nothing of the body is inside, after the leave debounce (5 frames).
      EXPECT_LE(last_reported[a], last_touch[a] + 5) << "walk " << w << " area " << a;
      EXPECT_GE(last_reported[a], last_inside[a]) << "walk " << w << " area " << a << ": cleared while inside";
    }
  }
  EXPECT_EQ(checked, 8);  // Every walk enters both areas.
}

TEST(SurroundingsAccuracy, NoIntrusionInAThousandEmptyNoisyFrames) {
  const SurroundingsCell cell;
  IntrusionDetector detector(cell.Sensor());
  ASSERT_EQ(detector.SetMonitoringAreas(cell.Areas()).result, spec::SettingResult::kSucceeded);
  std::vector<datasets::SceneObject> objects = cell.scenery;
  const datasets::DepthSensor sensor(objects);
  datasets::SensorFrame frame;
  std::uint64_t seed = 777000;
  auto next = [&] {
    sensor.Render(cell.camera, datasets::SensorArtefacts::Typical(seed++), frame, {false, false});
    return detector.ProcessFrame(frame.depth);
  };
  // Learning (fail-safe: reported), then the leave debounce clears it.
  for (int i = 0; i < 30 + 5; ++i) (void)next();
  int raw = 0, reported = 0;
  std::size_t worst_foreground = 0;
  for (int i = 0; i < 1000; ++i) {
    const auto r = next();
    const auto report = detector.last_report();
    worst_foreground = std::max(worst_foreground, report.foreground_pixels);
    raw += std::count(report.area_intruded.begin(), report.area_intruded.end(), true) > 0;
    reported += Intruded(r, spec::AreaCategory::kCollaborative) || Intruded(r, spec::AreaCategory::kNonCollaborative);
  }
  std::printf("1000 empty frames: %d frames with a raw intrusion, %d reported, at most %zu foreground pixels\n", raw,
              reported, worst_foreground);
  EXPECT_EQ(raw, 0);
  EXPECT_EQ(reported, 0);
}

}  // namespace
}  // namespace binpick::subsystems
