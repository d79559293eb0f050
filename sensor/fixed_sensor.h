#pragma once
/// @file
/// A depth sensor fixed in the cell, as the continuous subsystems (WS recognition, surroundings
/// recognition) know it: a name, its intrinsics and its pose.

#include <string>

#include <Eigen/Geometry>

#include "binpick/geometry/depth_image.h"

namespace binpick::sensor {

struct FixedSensor {
  std::string name;
  geometry::PinholeIntrinsics K;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();  ///< Optical frame in the world.

  /// Throws spec::SpecError under `path` (e.g. "sensors[1].K: ...") for an empty name, bad
  /// intrinsics or a non-finite pose.
  void Validate(const std::string& path) const;
};

}  // namespace binpick::sensor
