#include "binpick/subsystems/ws_recognition.h"

#include <chrono>
#include <cmath>
#include <set>

#include "binpick/module/spec/error.h"
#include "binpick/module/spec/validation.h"
#include "binpick/geometry/errors.h"
#include "binpick/subsystems/internal/subscribers.h"

namespace binpick::subsystems {

namespace {

double Ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

// An area of the spec as a world box; throws SpecError under `path`.
Eigen::AlignedBox3d AreaBox(const spec::Area3D& area, const std::string& path) {
  try {
    spec::ValidateOrThrow(area);
  } catch (const spec::SpecError& e) {
    throw e.Under(path);
  }
  return {spec::ToVector3(area.start), spec::ToVector3(area.end)};
}

}  // namespace

bool FilterShape::ContainsLocal(const Eigen::Vector3d& p) const {
  switch (kind) {
    case Kind::kSphere:
      return p.norm() <= size.x() + padding_m;
    case Kind::kBox:
      return (p.cwiseAbs() - (0.5 * size + Eigen::Vector3d::Constant(padding_m))).maxCoeff() <= 0;
    case Kind::kCapsule: {
      const double half = 0.5 * size.y();
      const Eigen::Vector3d on_axis(0, 0, std::clamp(p.z(), -half, half));
      return (p - on_axis).norm() <= size.x() + padding_m;
    }
  }
  return false;
}

void FilterShape::Validate() const {
  if (!X_WB.matrix().allFinite()) throw spec::SpecError("X_WB", "pose is not finite");
  if (!size.allFinite() || size.minCoeff() < 0) throw spec::SpecError("size", "must be finite and non-negative");
  if (!(std::isfinite(padding_m) && padding_m >= 0)) throw spec::SpecError("padding_m", "must be finite and >= 0");
  if (kind == Kind::kSphere && size.x() <= 0) throw spec::SpecError("size", "a sphere needs its radius in x");
  if (kind == Kind::kBox && size.minCoeff() <= 0) throw spec::SpecError("size", "a box needs three positive edges");
  if (kind == Kind::kCapsule && size.x() <= 0) throw spec::SpecError("size", "a capsule needs its radius in x");
}

void WsRecognizerOptions::Validate() const {
  try {
    map.Validate();
  } catch (const spec::SpecError& e) {
    throw e.Under("map");
  }
  for (std::size_t i = 0; i < areas.size(); ++i) AreaBox(areas[i], "areas[" + std::to_string(i) + "]");
  if (points_in_areas_only && areas.empty()) {
    throw spec::SpecError("points_in_areas_only", "is set but no areas are configured");
  }
  const spec::CrsLayout* layout = spec::FindCrs(point_crs);
  if (layout == nullptr || !layout->for_positions) {
    throw spec::SpecError("point_crs", "crsId " + std::to_string(point_crs) + " is not a position layout");
  }
}

WsRecognizer::WsRecognizer(std::vector<sensor::FixedSensor> sensors, WsRecognizerOptions options)
    : sensors_(std::move(sensors)),
      options_(std::move(options)),
      map_(perception::OccupancyMapOptions{}),
      subscribers_(std::make_unique<internal::SubscriberList<spec::WsRecognitionResult>>()) {
  options_.Validate();
  if (sensors_.empty()) throw spec::SpecError("sensors", "no sensor given");
  std::set<std::string> names;
  for (std::size_t i = 0; i < sensors_.size(); ++i) {
    const std::string path = "sensors[" + std::to_string(i) + "]";
    const sensor::FixedSensor& s = sensors_[i];
    s.Validate(path);
    if (!names.insert(s.name).second) throw spec::SpecError(path + ".name", "'" + s.name + "' is used twice");
  }
  for (std::size_t i = 0; i < options_.areas.size(); ++i) {
    areas_W_.push_back(AreaBox(options_.areas[i], "areas[" + std::to_string(i) + "]"));
  }
  map_ = perception::OccupancyMap(options_.map);
}

WsRecognizer::~WsRecognizer() = default;

void WsRecognizer::SetRobotShapes(std::vector<FilterShape> shapes_W) {
  for (std::size_t i = 0; i < shapes_W.size(); ++i) {
    try {
      shapes_W[i].Validate();
    } catch (const spec::SpecError& e) {
      throw e.Under("robot_shapes[" + std::to_string(i) + "]" + (shapes_W[i].name.empty() ? "" : " (" + shapes_W[i].name + ")"));
    }
  }
  std::lock_guard<std::mutex> lock(map_mutex_);
  robot_shapes_ = std::move(shapes_W);
}

void WsRecognizer::SetHeldPart(std::optional<FilterShape> part_W) {
  if (part_W) {
    try {
      part_W->Validate();
    } catch (const spec::SpecError& e) {
      throw e.Under("held_part");
    }
  }
  std::lock_guard<std::mutex> lock(map_mutex_);
  held_part_ = std::move(part_W);
}

WsFrameReport WsRecognizer::ProcessFrame(const std::string& sensor, const geometry::DepthImage& depth) {
  const auto t0 = std::chrono::steady_clock::now();
  const sensor::FixedSensor* s = nullptr;
  for (const sensor::FixedSensor& candidate : sensors_) {
    if (candidate.name == sensor) s = &candidate;
  }
  if (s == nullptr) {
    std::string known;
    for (const sensor::FixedSensor& candidate : sensors_) known += (known.empty() ? "" : ", ") + candidate.name;
    throw spec::SpecError("sensor", "unknown sensor '" + sensor + "' (known: " + known + ")");
  }
  if (depth.width != s->K.width || depth.height != s->K.height ||
      depth.depth.size() != static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height)) {
    throw spec::SpecError("depth", "frame is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                                       " but sensor '" + sensor + "' is " + std::to_string(s->K.width) + "x" +
                                       std::to_string(s->K.height));
  }

  WsFrameReport report;
  std::vector<Eigen::Vector3f> points_W;
  points_W.reserve(depth.depth.size() / 2);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (z == 0) continue;
      if (!(std::isfinite(z) && z > 0)) {
        ++report.invalid_pixels;
        continue;
      }
      points_W.push_back((s->X_WS * s->K.Unproject(u, v, z)).cast<float>());
    }
  }

  spec::WsRecognitionResult result;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    std::vector<bool> drop;
    const bool filtering = !robot_shapes_.empty() || held_part_.has_value();
    if (filtering) {
      // Each shape's inverse pose once per frame, not once per point.
      std::vector<std::pair<const FilterShape*, Eigen::Isometry3d>> shapes;
      if (held_part_) shapes.emplace_back(&*held_part_, held_part_->X_WB.inverse());
      for (const FilterShape& shape : robot_shapes_) shapes.emplace_back(&shape, shape.X_WB.inverse());
      drop.assign(points_W.size(), false);
      for (std::size_t i = 0; i < points_W.size(); ++i) {
        const Eigen::Vector3d p = points_W[i].cast<double>();
        bool inside = false;
        for (std::size_t k = 0; k < shapes.size() && !inside; ++k) inside = shapes[k].first->ContainsLocal(shapes[k].second * p);
        drop[i] = inside;
      }
    }
    report.insert = perception::InsertPoints(map_, points_W, s->X_WS.translation(), filtering ? &drop : nullptr);
    snapshot_.reset();

    // Presence per configured area, then the decimated points.
    for (std::size_t i = 0; i < areas_W_.size(); ++i) {
      spec::HumanObstaclePresence presence;
      presence.area = options_.areas[i];
      presence.present = !map_.OccupiedVoxelsIn(areas_W_[i]).empty();
      result.obstacles.emplace_back(presence);
    }
    std::vector<perception::OccupiedVoxel> voxels;
    if (options_.points_in_areas_only) {
      for (const auto& box : areas_W_) {
        auto in = map_.OccupiedVoxelsIn(box);
        voxels.insert(voxels.end(), in.begin(), in.end());
      }
    } else {
      voxels = map_.OccupiedVoxels();
    }
    report.occupied_voxels = voxels.size();
    const std::size_t stride =
        options_.max_point_infos == 0 ? 0 : (voxels.size() + options_.max_point_infos - 1) / options_.max_point_infos;
    const Eigen::Isometry3d X_SW = s->X_WS.inverse();
    for (std::size_t i = 0; stride > 0 && i < voxels.size(); i += stride) {
      spec::PointInfo info;
      static_cast<spec::Position&>(info.position) = spec::FromVector3(X_SW * voxels[i].center_W, options_.point_crs);
      result.obstacles.emplace_back(info);
    }
    last_result_ = result;
  }
  subscribers_->Publish(result);
  report.milliseconds = Ms(t0);
  return report;
}

std::shared_ptr<const perception::OccupancyMap> WsRecognizer::Snapshot() const {
  std::lock_guard<std::mutex> lock(map_mutex_);
  if (!snapshot_) snapshot_ = std::make_shared<const perception::OccupancyMap>(map_);
  return snapshot_;
}

void WsRecognizer::SaveMap(const std::string& path) const { Snapshot()->WriteBt(path); }

spec::WsRecognitionResult WsRecognizer::last_result() const {
  std::lock_guard<std::mutex> lock(map_mutex_);
  return last_result_;
}

spec::Subscription WsRecognizer::Subscribe(std::function<void(const spec::WsRecognitionResult&)> on_result) {
  return subscribers_->Subscribe(std::move(on_result));
}

}  // namespace binpick::subsystems
