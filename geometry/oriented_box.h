#pragma once
/// @file
/// An oriented box: its pose (centre and axes) in some frame A and its full size. Grippers'
/// collision geometry, the cell's boxes and the boxes drawn over images are all of this kind.

#include <Eigen/Geometry>

namespace binpick::geometry {

struct OrientedBox {
  Eigen::Isometry3d X_AB = Eigen::Isometry3d::Identity();  ///< The box's centre and axes in frame A.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();           ///< Full extent along its axes, m.
};

}  // namespace binpick::geometry
