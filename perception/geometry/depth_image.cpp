#include "perception/geometry/depth_image.h"

#include <cmath>
#include <limits>

#include "perception/geometry/errors.h"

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

}  // namespace binpick::geometry
