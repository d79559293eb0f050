#pragma once
/// @file
/// The WS (workspace) recognition subsystem (spec 3.2.2.1 to 3.2.2.4): an occupancy map of the
/// workspace built from the depth frames of fixed sensors, with the robot's own links and the
/// held part filtered out, published as the spec's WS recognition result stream (presence per
/// configured area and decimated obstacle points) and handed to planning as snapshots.

#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/interfaces.h"
#include "binpick/sensor/fixed_sensor.h"
#include "binpick/geometry/depth_image.h"
#include "binpick/perception/occupancy_map.h"

namespace binpick::subsystems {

namespace internal {
template <class Result>
class SubscriberList;
}  // namespace internal

/// A padded shape whose points the self filter drops: a robot link at its current pose, or the
/// part being held. Planning owns the robot model; it hands these over, so this folder does not
/// depend on it.
struct FilterShape {
  enum class Kind { kSphere, kBox, kCapsule };
  Kind kind = Kind::kSphere;
  std::string name;  ///< For messages ("wrist_3_link").
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  ///< The shape's frame B in the world.
  /// Sphere: radius in x. Box: edge lengths along B's axes, centred at B. Capsule: radius in x,
  /// length of its axis segment (along B's z, centred at B) in y. m.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double padding_m = 0.01;  ///< Grown by this much on every side, m.

  /// Whether p_W lies inside the padded shape.
  [[nodiscard]] bool Contains(const Eigen::Vector3d& p_W) const { return ContainsLocal(X_WB.inverse() * p_W); }
  /// The same for a point already in the shape's frame B (for many points: invert X_WB once).
  [[nodiscard]] bool ContainsLocal(const Eigen::Vector3d& p_B) const;
  /// Throws spec::SpecError naming the bad field.
  void Validate() const;
};

struct WsRecognizerOptions {
  perception::OccupancyMapOptions map;  ///< Resolution (5 mm), range, probabilities.
  /// Areas (world frame boxes) whose presence every result reports, in this order.
  std::vector<spec::Area3D> areas;
  /// At most this many point infos per result (occupied voxel centres, evenly decimated).
  std::size_t max_point_infos = 2000;
  /// Only occupied voxels inside one of `areas` become point infos (the bin, the table and
  /// the cell's other fixed parts are then left out by choosing the areas).
  bool points_in_areas_only = false;
  /// Layout of the point infos' positions (in the sensor frame of the frame just inserted).
  spec::CrsId point_crs = spec::crs::kDefaultPosition;

  /// Throws spec::SpecError naming the bad field (e.g. "areas[1].end: ...").
  void Validate() const;
};

/// What one frame did.
struct WsFrameReport {
  perception::InsertStats insert;             ///< The map update.
  std::size_t invalid_pixels = 0; ///< NaN, infinite or negative depths (skipped).
  std::size_t occupied_voxels = 0;
  double milliseconds = 0;        ///< Whole frame: cloud, filter, map, result.
};

class WsRecognizer final : public spec::WsRecognizer {
 public:
  /// Throws spec::SpecError for no sensors, a duplicate or empty name, bad intrinsics or a
  /// non-finite pose, or bad options.
  WsRecognizer(std::vector<sensor::FixedSensor> sensors, WsRecognizerOptions options = {});
  ~WsRecognizer() override;

  /// The robot's link shapes at its current joint positions (replaces the previous set).
  /// Throws spec::SpecError naming a bad shape; nothing changes then.
  void SetRobotShapes(std::vector<FilterShape> shapes_W);
  /// The part being held (nullopt: nothing held).
  void SetHeldPart(std::optional<FilterShape> part_W);

  /// Inserts one depth frame of `sensor` (m, 0 = no measurement) and publishes a result to every
  /// subscriber. Throws spec::SpecError for an unknown sensor or a frame whose size is not the
  /// sensor's; nothing changes then.
  WsFrameReport ProcessFrame(const std::string& sensor, const geometry::DepthImage& depth);

  /// A consistent copy of the map as of the last frame, for planning; it never changes, so it
  /// may be read while the next frame goes in. Copied only when a frame came in since the last.
  [[nodiscard]] std::shared_ptr<const perception::OccupancyMap> Snapshot() const;
  /// Writes the current map as OctoMap `.bt` (octovis opens it).
  void SaveMap(const std::string& path) const;

  /// The result of the last frame (empty before the first).
  [[nodiscard]] spec::WsRecognitionResult last_result() const;

  spec::Subscription Subscribe(std::function<void(const spec::WsRecognitionResult&)> on_result) override;

  [[nodiscard]] const std::vector<sensor::FixedSensor>& sensors() const { return sensors_; }

 private:
  std::vector<sensor::FixedSensor> sensors_;
  WsRecognizerOptions options_;
  std::vector<Eigen::AlignedBox3d> areas_W_;

  mutable std::mutex map_mutex_;  // map_, shapes, snapshot_, last_result_
  perception::OccupancyMap map_;
  std::vector<FilterShape> robot_shapes_;
  std::optional<FilterShape> held_part_;
  mutable std::shared_ptr<const perception::OccupancyMap> snapshot_;
  spec::WsRecognitionResult last_result_;

  std::unique_ptr<internal::SubscriberList<spec::WsRecognitionResult>> subscribers_;
};

}  // namespace binpick::subsystems
