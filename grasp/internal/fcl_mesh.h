#pragma once
// FCL helpers of grasp/ (FCL stays out of the public headers).

#include <memory>
#include <vector>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include "binpick/geometry/mesh.h"

namespace binpick::grasp::internal {

// A mesh as a collision object at X (its frame in the caller's).
inline std::unique_ptr<fcl::CollisionObjectd> MeshObject(const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> vertices(mesh.vertices.begin(), mesh.vertices.end());
  std::vector<fcl::Triangle> triangles;
  for (const auto& t : mesh.triangles) {
    triangles.emplace_back(static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2]));
  }
  bvh->beginModel();
  bvh->addSubModel(vertices, triangles);
  bvh->endModel();
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X.linear();
  T.translation() = X.translation();
  return std::make_unique<fcl::CollisionObjectd>(bvh, T);
}

// Whether a box of `size` (full) centred at X_AB touches `object` (both in frame A).
inline bool BoxTouches(const fcl::CollisionObjectd& object, const Eigen::Vector3d& size, const Eigen::Isometry3d& X_AB) {
  auto box = std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X_AB.linear();
  T.translation() = X_AB.translation();
  const fcl::CollisionObjectd other(box, T);
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&object, &other, request, result);
  return result.isCollision();
}

}  // namespace binpick::grasp::internal
