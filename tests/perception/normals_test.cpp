#include "binpick/perception/normals.h"

#include <gtest/gtest.h>

#include <cmath>

#include "binpick/geometry/errors.h"

namespace binpick::perception {
namespace {

TEST(Normals, PlaneAndSphereNormalsFaceTheViewpoint) {
  geometry::PointCloud cloud;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) cloud.Add(Eigen::Vector3f(0.005f * i, 0.005f * j, 1.0f + 0.002f * i));
  }
  cloud.Add(Eigen::Vector3f(5, 5, 5));  // Alone: no normal.
  cloud.Add(Eigen::Vector3f::Constant(NAN));
  EstimateNormals(cloud, 0.012);
  const Eigen::Vector3f expected = Eigen::Vector3f(0.4f, 0, -1).normalized();  // Towards the origin.
  for (std::size_t k = 0; k < 1600; ++k) EXPECT_GT(cloud.normals[k].dot(expected), 0.999f) << k;
  EXPECT_TRUE(cloud.normals[1600].hasNaN());
  EXPECT_TRUE(cloud.normals[1601].hasNaN());
  DropPointsWithoutNormals(cloud);
  EXPECT_EQ(cloud.size(), 1600u);
  EXPECT_THROW(EstimateNormals(cloud, 0.0), geometry::GeometryError);
  EXPECT_THROW(EstimateNormals(cloud, NAN), geometry::GeometryError);
}

}  // namespace
}  // namespace binpick::perception
