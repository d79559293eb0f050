#pragma once
/// @file
/// Pinhole intrinsics and depth images, and the conversions between depth and organised clouds.
/// Pixel (u, v) is the centre of column u, row v (OpenCV and BOP): a point p in the camera's
/// optical frame projects to u = fx p.x / p.z + cx, v = fy p.y / p.z + cy.

#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/point_cloud.h"

namespace binpick::geometry {

struct PinholeIntrinsics {
  int width = 0;   ///< px
  int height = 0;  ///< px
  double fx = 0;   ///< px
  double fy = 0;   ///< px
  double cx = 0;   ///< px
  double cy = 0;   ///< px

  /// Throws GeometryError naming the bad field (non-positive size or focal length, non-finite).
  void Validate() const;
  [[nodiscard]] Eigen::Matrix3d K() const;
  /// (u, v) of a point in the optical frame (z > 0).
  [[nodiscard]] Eigen::Vector2d Project(const Eigen::Vector3d& p) const {
    return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
  }
  /// The point at depth z (m) seen at pixel (u, v).
  [[nodiscard]] Eigen::Vector3d Unproject(double u, double v, double z) const {
    return {(u - cx) * z / fx, (v - cy) * z / fy, z};
  }
};

/// Depth along the optical axis in metres, row-major; 0 where there is no measurement.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;

  DepthImage() = default;
  DepthImage(int w, int h) : width(w), height(h), depth(static_cast<std::size_t>(w) * h, 0.0f) {}
  [[nodiscard]] float at(int u, int v) const { return depth[static_cast<std::size_t>(v) * width + u]; }
  float& at(int u, int v) { return depth[static_cast<std::size_t>(v) * width + u]; }
  [[nodiscard]] std::size_t CountValid() const;
};

/// The organised cloud of a depth image (width x height points, NaN where depth is 0). Throws
/// GeometryError when the image and intrinsics disagree in size.
PointCloud DepthToCloud(const DepthImage& depth, const PinholeIntrinsics& K);

/// Projects a cloud (optical frame) into a depth image, nearest point per pixel; points behind
/// the camera, NaN or outside the image are skipped.
DepthImage CloudToDepth(const PointCloud& cloud, const PinholeIntrinsics& K);

/// A depth image and the intrinsics it was taken with, recovered from a cloud in its sensor's
/// optical frame (z forward).
struct DepthView {
  DepthImage depth;
  PinholeIntrinsics K;
  double rms_px = 0;  ///< Reprojection error of the fit (organised clouds), px.
};

/// For an organised cloud (a depth camera's, e.g. a Kinect PCD): the z of each point and the
/// pinhole intrinsics fitted by least squares to u = fx x/z + cx, v = fy y/z + cy over its
/// valid points. For an unorganised cloud: a virtual pinhole camera at the origin looking along
/// +z whose image (at most `max_width` px wide) spans the cloud with about one point per pixel.
/// Throws GeometryError when fewer than 10 points lie in front of the sensor, or when an
/// organised cloud does not fit a pinhole camera (rms above 2 px: not a depth camera's cloud
/// or not in its optical frame).
DepthView DepthViewOfCloud(const PointCloud& cloud, int max_width = 1280);

}  // namespace binpick::geometry
