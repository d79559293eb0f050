#include "binpick/geometry/depth_image.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "binpick/geometry/errors.h"

namespace binpick::geometry {

void PinholeIntrinsics::Validate() const {
  const auto bad = [](const char* field, double v) {
    throw GeometryError("intrinsics: " + std::string(field) + " must be positive and finite, got " +
                        std::to_string(v));
  };
  if (width <= 0) bad("width", width);
  if (height <= 0) bad("height", height);
  if (!(fx > 0) || !std::isfinite(fx)) bad("fx", fx);
  if (!(fy > 0) || !std::isfinite(fy)) bad("fy", fy);
  if (!std::isfinite(cx)) throw GeometryError("intrinsics: cx must be finite");
  if (!std::isfinite(cy)) throw GeometryError("intrinsics: cy must be finite");
}

Eigen::Matrix3d PinholeIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

std::size_t DepthImage::CountValid() const {
  std::size_t n = 0;
  for (float d : depth) n += d > 0.0f;
  return n;
}

PointCloud DepthToCloud(const DepthImage& depth, const PinholeIntrinsics& K) {
  K.Validate();
  if (depth.width != K.width || depth.height != K.height ||
      depth.depth.size() != static_cast<std::size_t>(depth.width) * depth.height) {
    throw GeometryError("depth image is " + std::to_string(depth.width) + "x" +
                        std::to_string(depth.height) + " but the intrinsics are " +
                        std::to_string(K.width) + "x" + std::to_string(K.height));
  }
  PointCloud cloud;
  cloud.width = depth.width;
  cloud.height = depth.height;
  cloud.points.resize(depth.depth.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      auto& p = cloud.points[static_cast<std::size_t>(v) * depth.width + u];
      p = z > 0.0f && std::isfinite(z) ? K.Unproject(u, v, z).cast<float>()
                                       : Eigen::Vector3f(nan, nan, nan);
    }
  }
  return cloud;
}

DepthImage CloudToDepth(const PointCloud& cloud, const PinholeIntrinsics& K) {
  K.Validate();
  DepthImage depth(K.width, K.height);
  for (const auto& p : cloud.points) {
    if (!p.allFinite() || p.z() <= 0.0f) continue;
    const Eigen::Vector2d uv = K.Project(p.cast<double>());
    const long u = std::lround(uv.x());
    const long v = std::lround(uv.y());
    if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
    float& d = depth.at(static_cast<int>(u), static_cast<int>(v));
    if (d == 0.0f || p.z() < d) d = p.z();
  }
  return depth;
}

DepthView DepthViewOfCloud(const PointCloud& cloud, int max_width) {
  std::size_t in_front = 0;
  for (const auto& p : cloud.points) in_front += p.allFinite() && p.z() > 0;
  if (in_front < 10) throw GeometryError("the cloud has fewer than 10 points in front of the sensor (z > 0)");
  DepthView view;
  if (cloud.organised()) {
    // Two independent 2-parameter least-squares fits: u against x/z, v against y/z.
    Eigen::Matrix2d Au = Eigen::Matrix2d::Zero(), Av = Eigen::Matrix2d::Zero();
    Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
    for (int v = 0; v < cloud.height; ++v) {
      for (int u = 0; u < cloud.width; ++u) {
        const Eigen::Vector3f& p = cloud.points[static_cast<std::size_t>(v) * cloud.width + u];
        if (!p.allFinite() || p.z() <= 0) continue;
        const Eigen::Vector2d a(p.x() / p.z(), 1.0), b(p.y() / p.z(), 1.0);
        Au += a * a.transpose();
        bu += a * u;
        Av += b * b.transpose();
        bv += b * v;
      }
    }
    const Eigen::Vector2d su = Au.ldlt().solve(bu), sv = Av.ldlt().solve(bv);
    view.K.width = cloud.width;
    view.K.height = cloud.height;
    view.K.fx = su(0);
    view.K.cx = su(1);
    view.K.fy = sv(0);
    view.K.cy = sv(1);
    if (!(view.K.fx > 0) || !(view.K.fy > 0) || !std::isfinite(view.K.cx) || !std::isfinite(view.K.cy)) {
      throw GeometryError("the organised cloud does not fit a pinhole camera (not in its optical frame?)");
    }
    view.depth = DepthImage(cloud.width, cloud.height);
    double sum = 0;
    for (int v = 0; v < cloud.height; ++v) {
      for (int u = 0; u < cloud.width; ++u) {
        const Eigen::Vector3f& p = cloud.points[static_cast<std::size_t>(v) * cloud.width + u];
        if (!p.allFinite() || p.z() <= 0) continue;
        view.depth.at(u, v) = p.z();
        sum += (view.K.Project(p.cast<double>()) - Eigen::Vector2d(u, v)).squaredNorm();
      }
    }
    view.rms_px = std::sqrt(sum / static_cast<double>(in_front));
    if (view.rms_px > 2.0) {
      throw GeometryError("the organised cloud does not fit a pinhole camera (rms " + std::to_string(view.rms_px) +
                          " px): not a depth camera's cloud, or not in its optical frame");
    }
    return view;
  }
  // Unorganised: the tangent-plane extents of the points, one pixel per point spacing.
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& p : cloud.points) {
    if (!p.allFinite() || p.z() <= 0) continue;
    x0 = std::min(x0, static_cast<double>(p.x() / p.z()));
    x1 = std::max(x1, static_cast<double>(p.x() / p.z()));
    y0 = std::min(y0, static_cast<double>(p.y() / p.z()));
    y1 = std::max(y1, static_cast<double>(p.y() / p.z()));
  }
  const double span = std::max({x1 - x0, y1 - y0, 1e-6});
  // About one point per pixel over the cloud's area.
  const double per_side = std::sqrt(static_cast<double>(in_front));
  const double f = std::min(static_cast<double>(max_width) / span, per_side / span);
  view.K.fx = view.K.fy = f;
  view.K.width = std::max(8, static_cast<int>(std::ceil((x1 - x0) * f)) + 2);
  view.K.height = std::max(8, static_cast<int>(std::ceil((y1 - y0) * f)) + 2);
  view.K.cx = -x0 * f + 1;
  view.K.cy = -y0 * f + 1;
  view.depth = CloudToDepth(cloud, view.K);
  return view;
}

}  // namespace binpick::geometry
