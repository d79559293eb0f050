#pragma once
/// @file
/// Pictures of what the sensor makes: false-colour depth and label images (PNG).

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "grasp/graspability.h"
#include "grasp/gripper.h"
#include "perception/geometry/depth_image.h"
#include "perception/geometry/mesh.h"

namespace binpick::datasets {

/// Depth as a false-colour PNG (turbo colour map: near red, far blue) over [near_m, far_m]
/// (both 0: the 1st to 99th percentile of the valid depths); pixels without a measurement are
/// black. Throws GeometryError when it cannot be written.
void WriteFalseColourDepth(const std::string& path, const geometry::DepthImage& depth,
                           double near_m, double far_m);

/// One detection to draw: the model at X_CO (camera frame, m) and its label.
struct OverlayItem {
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  std::string label;  ///< e.g. "1: 0.87" (rank and confidence).
  /// The chosen grasp, if any: the gripper's boxes at the grasp in the camera frame (fingers,
  /// or the cup), outlined in white with the closing line between the first two.
  std::vector<grasp::GripperBox> grasp_boxes_C;
};

/// The depth image in grey with each item's model silhouette outlined and labelled at its
/// centre; items are in rank order, the first drawn green and on top, the last red. Throws
/// GeometryError for sizes that disagree or a PNG that cannot be written.
void WriteDetectionOverlay(const std::string& path, const geometry::DepthImage& depth,
                           const geometry::PinholeIntrinsics& K, const geometry::TriangleMesh& model,
                           const std::vector<OverlayItem>& items);

/// The graspability map (graspability.h) as a heat map over the grey depth image: transparent
/// where 0, through blue and yellow to red at 1; each candidate a white dot with its closing
/// direction. Throws GeometryError for sizes that disagree or a PNG that cannot be written.
void WriteGraspabilityHeatMap(const std::string& path, const geometry::DepthImage& depth,
                              const grasp::GraspabilityMap& map);

/// Labels as a PNG: each label >= 0 a distinct colour, scenery grey, nothing black.
void WriteLabelImage(const std::string& path, const std::vector<std::int32_t>& labels, int width,
                     int height);

}  // namespace binpick::datasets
