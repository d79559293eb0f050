#include "binpick/perception/normals.h"

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/spatial_hash.h"

namespace binpick::perception {

void EstimateNormals(geometry::PointCloud& cloud, double radius_m, const Eigen::Vector3f& viewpoint) {
  if (!(radius_m > 0) || !std::isfinite(radius_m)) {
    throw geometry::GeometryError("normal estimation: the radius must be positive, got " + std::to_string(radius_m));
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud.normals.assign(cloud.size(), Eigen::Vector3f::Constant(nan));
  std::vector<Eigen::Vector3f> finite;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.points[i].allFinite()) {
      finite.push_back(cloud.points[i]);
      index.push_back(i);
    }
  }
  const float r = static_cast<float>(radius_m);
  const internal::SpatialHash hash(finite, r);
  for (std::size_t k = 0; k < finite.size(); ++k) {
    const Eigen::Vector3f& p = finite[k];
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
    int n = 0;
    hash.ForEachWithin(p, r, [&](int j) {
      const Eigen::Vector3d q = (finite[static_cast<std::size_t>(j)] - p).cast<double>();
      mean += q;
      second += q * q.transpose();
      ++n;
    });
    if (n < 5) continue;
    mean /= n;
    const Eigen::Matrix3d cov = second / n - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
    Eigen::Vector3f normal = solver.eigenvectors().col(0).cast<float>();  // Smallest eigenvalue.
    if (normal.dot(viewpoint - p) < 0) normal = -normal;
    cloud.normals[index[k]] = normal.normalized();
  }
}

void DropPointsWithoutNormals(geometry::PointCloud& cloud) {
  geometry::PointCloud out;
  const bool labels = cloud.has_labels();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.points[i].allFinite() || i >= cloud.normals.size() || !cloud.normals[i].allFinite()) continue;
    out.Add(cloud.points[i], &cloud.normals[i], labels ? &cloud.labels[i] : nullptr);
  }
  cloud = std::move(out);
}

}  // namespace binpick::perception
