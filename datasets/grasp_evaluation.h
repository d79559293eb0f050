#pragma once
/// @file
/// Ground truth for grasps: whether a grasp placed in a scene would hold the part at its TRUE
/// pose, judged against the true meshes (issue 5's success criterion).
///
/// Parallel gripper: the fingers close from the opening along the closing direction until
/// they touch the target (rays from a 3 x 3 grid over each pad); both must touch it within
/// their travel, and at each first contact the finger's push must lie inside the friction cone
/// (mu) about the surface's inward normal. The open gripper at the grasp and at the pre-grasp
/// must touch nothing (FCL against every true mesh, the target included: a finger landing on the
/// part is no grasp), and nothing but the target may lie where the fingers close.
/// Suction cup: the lip's disc must lie on the target, every sample of its rim and inside
/// within the flatness of the lip's plane with the surface facing the cup (normals within 15
/// degrees), and the body above the bellows must touch nothing.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "datasets/depth_sensor.h"
#include "grasp/gripper.h"

namespace binpick::datasets {

struct GraspOutcome {
  bool success = false;
  /// Why not, for reports: "no contact on the target", "outside the friction cone", "the open
  /// gripper touches object 3", "another object where the fingers close", "the cup is not on a
  /// flat patch", ... Empty on success.
  std::string reason;
};

/// A scene's true meshes as FCL collision objects (built once; one BVH per distinct mesh).
/// Thread-compatible.
class GraspEvaluator {
 public:
  /// `objects` in the world frame, as a generated scene holds them (parts then scenery).
  /// Throws geometry::GeometryError for an object without a mesh.
  explicit GraspEvaluator(const std::vector<SceneObject>& objects);
  ~GraspEvaluator();
  GraspEvaluator(const GraspEvaluator&) = delete;
  GraspEvaluator& operator=(const GraspEvaluator&) = delete;

  /// A parallel grasp of objects[target] with the TCP at X_WG, opened `opening_m`. Throws
  /// spec::SpecError for a target index out of range or a bad gripper.
  [[nodiscard]] GraspOutcome Parallel(std::size_t target, const Eigen::Isometry3d& X_WG, double opening_m,
                                      const grasp::ParallelGripper& gripper, double friction = 0.5,
                                      double pre_grasp_m = 0.05) const;
  /// A suction grasp of objects[target] with the lip's centre at X_WG.
  [[nodiscard]] GraspOutcome Suction(std::size_t target, const Eigen::Isometry3d& X_WG,
                                     const grasp::SuctionGripper& gripper) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::datasets
