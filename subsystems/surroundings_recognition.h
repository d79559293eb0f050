#pragma once
/// @file
/// The surroundings recognition subsystem (spec 3.2.2.5, 3.2.2.6, 3.2.3.9, 3.2.3.10): people
/// and objects entering the monitored areas, from a fixed area sensor's depth frames.
///
/// Per frame: pixels nearer than the learned empty-scene background (by a margin plus the
/// pixel's own noise spread while learning) are foreground; foreground pixels join clusters
/// with their 4-neighbours when their depths are close; a cluster of at least
/// `min_cluster_pixels` intrudes an area when at least `min_pixels_in_area` of its points lie
/// inside it. An area category is reported intruded after `enter_frames` consecutive frames
/// with an intruding cluster in one of its areas, and clear again after `leave_frames`
/// consecutive frames without. Every frame publishes a result with one intrusion info per
/// category (the spec's heartbeat). Until the background is learned every category is
/// reported intruded: the subsystem cannot yet vouch for an empty area (fail-safe).

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/module/spec/interfaces.h"
#include "binpick/sensor/fixed_sensor.h"
#include "binpick/geometry/depth_image.h"
#include "binpick/subsystems/work_detector.h"

namespace binpick::subsystems {

namespace internal {
template <class Result>
class SubscriberList;
}  // namespace internal

struct SurroundingsOptions {
  int background_frames = 30;           ///< Frames of the empty scene learned first.
  double min_depth_difference_m = 0.04; ///< Foreground: nearer than the background by this...
  double noise_spread_factor = 1.5;     ///< ...plus this times the pixel's spread while learning.
  double max_neighbour_jump_m = 0.05;   ///< Neighbours with closer depths share a cluster, m.
  int min_cluster_pixels = 150;         ///< Smaller clusters are noise.
  int min_pixels_in_area = 20;          ///< Points a cluster needs inside an area to intrude it.
  int enter_frames = 2;                 ///< Consecutive frames before an intrusion is reported.
  int leave_frames = 5;                 ///< Consecutive clear frames before it is cleared.

  /// Throws spec::SpecError naming the bad field.
  void Validate() const;
};

/// What one frame saw, for logs, tests and pictures.
struct SurroundingsFrameReport {
  bool background_ready = false;
  std::size_t foreground_pixels = 0;
  std::size_t clusters = 0;           ///< Of at least min_cluster_pixels.
  std::vector<bool> area_intruded;    ///< Per monitored area, this frame alone (no debounce).
  std::vector<int> area_pixels;       ///< Per area, points of intruding clusters inside it.
  double milliseconds = 0;
};

class IntrusionDetector final : public spec::SurroundingsRecognizer {
 public:
  /// Throws spec::SpecError for a bad sensor or bad options.
  explicit IntrusionDetector(sensor::FixedSensor sensor, SurroundingsOptions options = {});
  ~IntrusionDetector() override;

  /// Replaces the monitored areas (world frame boxes). An area that is degenerate, not finite or
  /// wholly outside the sensor's view is refused with its reason; the others are set.
  spec::AreaSettingOutcome SetMonitoringAreas(const spec::AreaSettingList& areas) override;

  /// One cycle: learns the background from the first frames, then detects; publishes the
  /// result to every subscriber and returns it. Throws spec::SpecError for a frame whose size
  /// is not the sensor's (nothing changes then). NaN or negative depths count as no
  /// measurement.
  spec::SurroundingRecognitionResult ProcessFrame(const geometry::DepthImage& depth);

  /// The subsystem's cycle: every 1/hz s (30 Hz by default) captures a frame from `source` and
  /// processes it, until `stop` says so. A capture that fails (throws) or a frame of the wrong
  /// size still publishes a cycle's result, with every category intruded (the sensor cannot
  /// vouch for the areas), so the heartbeat never stops while the loop runs. Returns the cycles
  /// run and how many of them had no usable frame.
  struct RunStats {
    std::size_t cycles = 0;
    std::size_t failed_frames = 0;
  };
  RunStats Run(sensor::DepthSource& source, const spec::StopCondition& stop, double hz = 30.0);

  /// Forgets the background; the next `background_frames` frames learn it anew.
  void ResetBackground();
  [[nodiscard]] bool background_ready() const;
  [[nodiscard]] SurroundingsFrameReport last_report() const;
  /// The foreground mask of the last frame (1 = foreground), for pictures.
  [[nodiscard]] std::vector<std::uint8_t> last_foreground() const;

  spec::Subscription Subscribe(std::function<void(const spec::SurroundingRecognitionResult&)> on_result) override;

 private:
  struct Area {
    spec::AreaSetting setting;
    Eigen::AlignedBox3d box_W;
  };

  sensor::FixedSensor sensor_;
  SurroundingsOptions options_;

  mutable std::mutex mutex_;
  std::vector<Area> areas_;
  // Background: per pixel the nearest depth seen while learning (0: never measured) and the
  // spread (farthest - nearest).
  std::vector<float> background_, spread_;
  int learned_ = 0;
  std::array<int, 2> consecutive_in_{}, consecutive_out_{};  // Per category.
  std::array<bool, 2> intruded_{};
  SurroundingsFrameReport last_report_;
  std::vector<std::uint8_t> foreground_;
  std::vector<int> parent_;  // Union-find over pixels, reused.

  std::unique_ptr<internal::SubscriberList<spec::SurroundingRecognitionResult>> subscribers_;
};

}  // namespace binpick::subsystems
