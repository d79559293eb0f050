#include "binpick/subsystems/surroundings_recognition.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/error.h"
#include "binpick/module/spec/validation.h"
#include "binpick/subsystems/internal/subscribers.h"

namespace binpick::subsystems {

namespace {

constexpr std::size_t kCategories = 2;
std::size_t CategoryIndex(spec::AreaCategory c) { return c == spec::AreaCategory::kCollaborative ? 0 : 1; }
constexpr spec::AreaCategory kCategoryOf[kCategories] = {spec::AreaCategory::kCollaborative,
                                                        spec::AreaCategory::kNonCollaborative};

int Find(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

void Unite(std::vector<int>& parent, int a, int b) {
  a = Find(parent, a);
  b = Find(parent, b);
  if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
}

// Whether any part of the box can be seen: some corner in front of the camera projects into
// the image, or the image centre's ray passes through it (a box around the camera's view).
bool InView(const Eigen::AlignedBox3d& box_W, const sensor::FixedSensor& s) {
  const Eigen::Isometry3d X_SW = s.X_WS.inverse();
  Eigen::AlignedBox2d projected;
  bool any_in_front = false;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p = X_SW * box_W.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    if (p.z() <= 1e-6) continue;
    any_in_front = true;
    projected.extend(s.K.Project(p));
  }
  if (!any_in_front) return false;
  const Eigen::AlignedBox2d image(Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(s.K.width - 0.5, s.K.height - 0.5));
  return projected.intersects(image);
}

}  // namespace

void SurroundingsOptions::Validate() const {
  if (background_frames < 1) throw spec::SpecError("background_frames", "must be at least 1");
  if (!(std::isfinite(min_depth_difference_m) && min_depth_difference_m > 0)) {
    throw spec::SpecError("min_depth_difference_m", "must be positive");
  }
  if (!(std::isfinite(noise_spread_factor) && noise_spread_factor >= 0)) {
    throw spec::SpecError("noise_spread_factor", "must be >= 0");
  }
  if (!(std::isfinite(max_neighbour_jump_m) && max_neighbour_jump_m > 0)) {
    throw spec::SpecError("max_neighbour_jump_m", "must be positive");
  }
  if (min_cluster_pixels < 1) throw spec::SpecError("min_cluster_pixels", "must be at least 1");
  if (min_pixels_in_area < 1) throw spec::SpecError("min_pixels_in_area", "must be at least 1");
  if (enter_frames < 1) throw spec::SpecError("enter_frames", "must be at least 1");
  if (leave_frames < 1) throw spec::SpecError("leave_frames", "must be at least 1");
}

IntrusionDetector::IntrusionDetector(sensor::FixedSensor sensor, SurroundingsOptions options)
    : sensor_(std::move(sensor)),
      options_(options),
      subscribers_(std::make_unique<internal::SubscriberList<spec::SurroundingRecognitionResult>>()) {
  sensor_.Validate("sensor");
  options_.Validate();
  ResetBackground();
}

IntrusionDetector::~IntrusionDetector() = default;

spec::AreaSettingOutcome IntrusionDetector::SetMonitoringAreas(const spec::AreaSettingList& list) {
  spec::AreaSettingOutcome outcome;
  std::vector<Area> accepted;
  for (std::size_t i = 0; i < list.settings.size(); ++i) {
    const spec::AreaSetting& setting = list.settings[i];
    const auto issues = spec::Validate(setting.area);
    if (!issues.empty()) {
      std::string why;
      for (const auto& issue : issues) why += (why.empty() ? "" : "; ") + issue.path + ": " + issue.message;
      outcome.refused.emplace_back(i, why);
      continue;
    }
    const Eigen::AlignedBox3d box(spec::ToVector3(setting.area.start), spec::ToVector3(setting.area.end));
    if (!InView(box, sensor_)) {
      outcome.refused.emplace_back(i, "the area lies wholly outside the view of sensor '" + sensor_.name + "'");
      continue;
    }
    accepted.push_back({setting, box});
  }
  if (accepted.size() > 64) {
    for (std::size_t i = 64; i < accepted.size(); ++i) outcome.refused.emplace_back(i, "at most 64 areas are monitored");
    accepted.resize(64);
  }
  outcome.result = outcome.refused.empty() ? spec::SettingResult::kSucceeded : spec::SettingResult::kFailed;
  std::lock_guard<std::mutex> lock(mutex_);
  areas_ = std::move(accepted);
  consecutive_in_ = {};
  consecutive_out_ = {};
  return outcome;
}

void IntrusionDetector::ResetBackground() {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t n = static_cast<std::size_t>(sensor_.K.width) * static_cast<std::size_t>(sensor_.K.height);
  background_.assign(n, 0.0f);
  spread_.assign(n, 0.0f);
  learned_ = 0;
  intruded_ = {};
  consecutive_in_ = {};
  consecutive_out_ = {};
}

bool IntrusionDetector::background_ready() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return learned_ >= options_.background_frames;
}

SurroundingsFrameReport IntrusionDetector::last_report() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_report_;
}

std::vector<std::uint8_t> IntrusionDetector::last_foreground() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return foreground_;
}

spec::SurroundingRecognitionResult IntrusionDetector::ProcessFrame(const geometry::DepthImage& depth) {
  const auto t0 = std::chrono::steady_clock::now();
  const int w = sensor_.K.width, h = sensor_.K.height;
  if (depth.width != w || depth.height != h ||
      depth.depth.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(h)) {
    throw spec::SpecError("depth", "frame is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                                       " but sensor '" + sensor_.name + "' is " + std::to_string(w) + "x" +
                                       std::to_string(h));
  }
  const std::size_t n = depth.depth.size();
  auto valid = [](float z) { return std::isfinite(z) && z > 0; };

  spec::SurroundingRecognitionResult result;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    SurroundingsFrameReport report;
    report.area_intruded.assign(areas_.size(), false);
    report.area_pixels.assign(areas_.size(), 0);
    foreground_.assign(n, 0);

    if (learned_ < options_.background_frames) {
      // Learning: the nearest depth each pixel showed, and how far its measurements spread.
      for (std::size_t i = 0; i < n; ++i) {
        const float z = depth.depth[i];
        if (!valid(z)) continue;
        if (background_[i] == 0) {
          background_[i] = z;
        } else {
          const float far = background_[i] + spread_[i];
          background_[i] = std::min(background_[i], z);
          spread_[i] = std::max(far, z) - background_[i];
        }
      }
      ++learned_;
      for (std::size_t c = 0; c < kCategories; ++c) intruded_[c] = true;  // Fail-safe.
    } else {
      report.background_ready = true;
      // Foreground: measured, and nearer than the background by the margin (or measured where
      // the empty scene never was: something came into the view).
      for (std::size_t i = 0; i < n; ++i) {
        const float z = depth.depth[i];
        if (!valid(z)) continue;
        const float b = background_[i];
        const double margin = options_.min_depth_difference_m + options_.noise_spread_factor * spread_[i];
        if (b == 0 || z < b - margin) foreground_[i] = 1;
      }
      // Clusters of neighbouring foreground pixels with close depths.
      parent_.resize(n);
      const float jump = static_cast<float>(options_.max_neighbour_jump_m);
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          const int i = v * w + u;
          if (!foreground_[static_cast<std::size_t>(i)]) continue;
          ++report.foreground_pixels;
          parent_[static_cast<std::size_t>(i)] = i;
          const float z = depth.depth[static_cast<std::size_t>(i)];
          if (u > 0 && foreground_[static_cast<std::size_t>(i - 1)] &&
              std::abs(depth.depth[static_cast<std::size_t>(i - 1)] - z) < jump) {
            Unite(parent_, i, i - 1);
          }
          if (v > 0 && foreground_[static_cast<std::size_t>(i - w)] &&
              std::abs(depth.depth[static_cast<std::size_t>(i - w)] - z) < jump) {
            Unite(parent_, i, i - w);
          }
        }
      }
      // Per cluster root: its size and its points in each area.
      std::map<int, std::pair<int, std::vector<int>>> clusters;
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          const int i = v * w + u;
          if (!foreground_[static_cast<std::size_t>(i)]) continue;
          auto& [size, in_area] = clusters[Find(parent_, i)];
          ++size;
          if (areas_.empty()) continue;
          const Eigen::Vector3d p_W =
              sensor_.X_WS * sensor_.K.Unproject(u, v, depth.depth[static_cast<std::size_t>(i)]);
          for (std::size_t a = 0; a < areas_.size(); ++a) {
            if (!areas_[a].box_W.contains(p_W)) continue;
            if (in_area.empty()) in_area.assign(areas_.size(), 0);
            ++in_area[a];
          }
        }
      }
      std::array<bool, kCategories> now{};
      for (const auto& [root, cluster] : clusters) {
        const auto& [size, in_area] = cluster;
        if (size < options_.min_cluster_pixels) continue;
        ++report.clusters;
        for (std::size_t a = 0; a < in_area.size(); ++a) {
          if (in_area[a] < options_.min_pixels_in_area) continue;
          report.area_intruded[a] = true;
          report.area_pixels[a] += in_area[a];
          now[CategoryIndex(areas_[a].setting.category)] = true;
        }
      }
      // Debounce per category.
      for (std::size_t c = 0; c < kCategories; ++c) {
        consecutive_in_[c] = now[c] ? consecutive_in_[c] + 1 : 0;
        consecutive_out_[c] = now[c] ? 0 : consecutive_out_[c] + 1;
        if (!intruded_[c] && consecutive_in_[c] >= options_.enter_frames) intruded_[c] = true;
        if (intruded_[c] && consecutive_out_[c] >= options_.leave_frames) intruded_[c] = false;
      }
    }
    for (std::size_t c = 0; c < kCategories; ++c) result.intrusions.push_back({kCategoryOf[c], intruded_[c]});
    report.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    last_report_ = std::move(report);
  }
  subscribers_->Publish(result);
  return result;
}

IntrusionDetector::RunStats IntrusionDetector::Run(sensor::DepthSource& source, const spec::StopCondition& stop, double hz) {
  if (!(std::isfinite(hz) && hz > 0 && hz <= 1000)) throw spec::SpecError("hz", "must be in (0, 1000]");
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / hz));
  RunStats stats;
  auto next = std::chrono::steady_clock::now();
  while (!stop.ShouldStop()) {
    bool ok = false;
    try {
      const sensor::StampedDepthFrame frame = source.Capture(stop);
      (void)ProcessFrame(frame.depth);
      ok = true;
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) {
      // No usable frame: fail safe, and keep the heartbeat.
      spec::SurroundingRecognitionResult result;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (std::size_t c = 0; c < kCategories; ++c) {
          intruded_[c] = true;
          consecutive_in_[c] = 0;
          consecutive_out_[c] = 0;
          result.intrusions.push_back({kCategoryOf[c], true});
        }
      }
      subscribers_->Publish(result);
      ++stats.failed_frames;
    }
    ++stats.cycles;
    next += period;
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // Late: do not try to catch up with a burst.
    while (std::chrono::steady_clock::now() < next && !stop.ShouldStop()) {
      std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(next - std::chrono::steady_clock::now(),
                                                                              std::chrono::milliseconds(5)));
    }
  }
  return stats;
}

spec::Subscription IntrusionDetector::Subscribe(
    std::function<void(const spec::SurroundingRecognitionResult&)> on_result) {
  return subscribers_->Subscribe(std::move(on_result));
}

}  // namespace binpick::subsystems
