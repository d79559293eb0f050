#pragma once
/// @file
/// Surface normals of an unorganised cloud (a scanned model, a cloud from a file).

#include <Eigen/Core>

#include "binpick/geometry/point_cloud.h"

namespace binpick::perception {

/// Sets `cloud.normals`: per point, the least-variance direction of its neighbours within
/// `radius_m` (principal component analysis), turned towards `viewpoint` (the sensor's origin,
/// in the cloud's frame). Points with fewer than 5 finite neighbours, and NaN points, get a NaN
/// normal. Throws geometry::GeometryError for a non-positive radius.
void EstimateNormals(geometry::PointCloud& cloud, double radius_m,
                     const Eigen::Vector3f& viewpoint = Eigen::Vector3f::Zero());

/// Drops the points whose normal is NaN (keeps labels in step); the cloud becomes unorganised.
void DropPointsWithoutNormals(geometry::PointCloud& cloud);

}  // namespace binpick::perception
