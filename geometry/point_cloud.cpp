#include "binpick/geometry/point_cloud.h"

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/validation.h"
#include "binpick/geometry/errors.h"

namespace binpick::geometry {

void PointCloud::CheckConsistent() const {
  if (!normals.empty() && normals.size() != points.size()) {
    throw GeometryError("cloud has " + std::to_string(points.size()) + " points but " +
                        std::to_string(normals.size()) + " normals");
  }
  if (!labels.empty() && labels.size() != points.size()) {
    throw GeometryError("cloud has " + std::to_string(points.size()) + " points but " +
                        std::to_string(labels.size()) + " labels");
  }
  if (height < 1 || width < 0 ||
      static_cast<std::size_t>(width) * static_cast<std::size_t>(height) != points.size()) {
    throw GeometryError("cloud is " + std::to_string(width) + "x" + std::to_string(height) +
                        " but has " + std::to_string(points.size()) + " points");
  }
}

void PointCloud::Add(const Eigen::Vector3f& p, const Eigen::Vector3f* normal,
                     const std::int32_t* label) {
  points.push_back(p);
  if (normal != nullptr) normals.push_back(*normal);
  if (label != nullptr) labels.push_back(*label);
  width = static_cast<int>(points.size());
  height = 1;
}

PointCloud InMetres(PointCloud cloud, LengthUnit unit) {
  const double scale = MetresPer(unit);
  if (scale == 1.0) return cloud;
  for (Eigen::Vector3f& p : cloud.points) p *= static_cast<float>(scale);
  cloud.X_CS.translation() *= scale;
  return cloud;
}

PointCloud InSensorFrame(PointCloud cloud) {
  if (cloud.X_CS.matrix() == Eigen::Matrix4d::Identity()) return cloud;
  const Eigen::Isometry3f X_SC = cloud.X_CS.inverse().cast<float>();
  for (Eigen::Vector3f& p : cloud.points) p = X_SC * p;  // NaN (missing) points stay NaN.
  for (Eigen::Vector3f& n : cloud.normals) n = X_SC.linear() * n;
  cloud.X_CS = Eigen::Isometry3d::Identity();
  return cloud;
}

PointCloud CropToArea(const PointCloud& cloud_C, const spec::Area3D& area_F,
                      const Eigen::Isometry3d& X_FC) {
  spec::ValidateOrThrow(area_F);
  cloud_C.CheckConsistent();
  const Eigen::Vector3d lo = spec::ToVector3(area_F.start);
  const Eigen::Vector3d hi = spec::ToVector3(area_F.end);
  PointCloud out;
  for (std::size_t i = 0; i < cloud_C.size(); ++i) {
    const Eigen::Vector3f& p_C = cloud_C.points[i];
    if (!p_C.allFinite()) continue;
    const Eigen::Vector3d p_F = X_FC * p_C.cast<double>();
    if ((p_F.array() < lo.array()).any() || (p_F.array() > hi.array()).any()) continue;
    out.points.push_back(p_C);
    if (cloud_C.has_normals()) out.normals.push_back(cloud_C.normals[i]);
    if (cloud_C.has_labels()) out.labels.push_back(cloud_C.labels[i]);
  }
  out.width = static_cast<int>(out.points.size());
  out.height = 1;
  return out;
}

}  // namespace binpick::geometry
