#pragma once
/// @file
/// Pictures of what the sensor makes: false-colour depth and label images (PNG).

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/mesh.h"
#include "binpick/geometry/oriented_box.h"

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
  std::vector<geometry::OrientedBox> grasp_boxes_C;
};

/// The depth image in grey with each item's model silhouette outlined and labelled at its
/// centre; items are in rank order, the first drawn green and on top, the last red. Throws
/// GeometryError for sizes that disagree or a PNG that cannot be written.
void WriteDetectionOverlay(const std::string& path, const geometry::DepthImage& depth,
                           const geometry::PinholeIntrinsics& K, const geometry::TriangleMesh& model,
                           const std::vector<OverlayItem>& items);

/// A score in [0, 1] over an image, on a grid coarser by `scale` (a graspability map).
struct ScoreGrid {
  int width = 0, height = 0;  ///< Of the grid: the image's size / scale, rounded up.
  int scale = 1;              ///< Image pixels per grid cell.
  std::vector<float> score;   ///< Row-major.
};
/// A marked place on the image (pixels) with a direction (rad, in the image): a grasp candidate
/// and its closing direction.
struct ImageMark {
  double u = 0, v = 0, angle_rad = 0;
};

/// A score grid as a heat map over the grey depth image: transparent where 0, through blue and
/// yellow to red at 1; each mark a white dot with its direction. Throws GeometryError for sizes
/// that disagree or a PNG that cannot be written.
void WriteScoreHeatMap(const std::string& path, const geometry::DepthImage& depth, const ScoreGrid& grid,
                       const std::vector<ImageMark>& marks);

/// Labels as a PNG: each label >= 0 a distinct colour, scenery grey, nothing black.
void WriteLabelImage(const std::string& path, const std::vector<std::int32_t>& labels, int width,
                     int height);

}  // namespace binpick::datasets
