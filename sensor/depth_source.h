#pragma once
/// @file
/// Where depth frames come from: the interface every subsystem that looks at the cell takes
/// (work detection, discharge detection, WS and surroundings recognition), and a fixed frame
/// for files, datasets and tests. A real sensor's driver implements DepthSource.

#include <chrono>
#include <optional>
#include <utility>

#include <Eigen/Geometry>

#include "binpick/geometry/depth_image.h"
#include "binpick/module/spec/stop_condition.h"

namespace binpick::sensor {

/// One depth frame as a sensor delivers it.
struct StampedDepthFrame {
  geometry::DepthImage depth;  ///< m, 0 = no measurement.
  geometry::PinholeIntrinsics K;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();  ///< Sensor in the world (cell), m.
  std::chrono::system_clock::time_point stamp;            ///< When it was measured.
  /// The sensor's projector in the sensor frame, m, when known (DepthFrame::projector_S).
  std::optional<Eigen::Vector3d> projector_S;
};

/// Where frames come from: a real sensor's driver, the simulated cell, a file.
class DepthSource {
 public:
  virtual ~DepthSource() = default;
  /// The next frame. Throws (any std::exception) when the sensor cannot deliver one; returns
  /// what it has when `stop` says so.
  [[nodiscard]] virtual StampedDepthFrame Capture(const spec::StopCondition& stop) = 0;
};

/// The frame it was given, until it is given another (a file, each image of a dataset, a test).
class FixedDepthSource final : public DepthSource {
 public:
  FixedDepthSource() = default;
  explicit FixedDepthSource(StampedDepthFrame frame) : frame_(std::move(frame)) {}
  StampedDepthFrame Capture(const spec::StopCondition&) override { return frame_; }
  void set_frame(StampedDepthFrame frame) { frame_ = std::move(frame); }
  [[nodiscard]] const StampedDepthFrame& frame() const { return frame_; }

 private:
  StampedDepthFrame frame_;
};

}  // namespace binpick::sensor
