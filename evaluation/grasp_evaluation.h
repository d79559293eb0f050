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

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/grasp/gripper.h"

namespace binpick::evaluation {

struct GraspOutcome {
  bool success = false;
  /// Why not, for reports: "no contact on the target", "outside the friction cone", "the open
  /// gripper touches another part (object 3)", "another object where the fingers close", "the cup is not on a
  /// flat patch", ... Empty on success.
  std::string reason;
};

/// A scene's true meshes as FCL collision objects (built once; one BVH per distinct mesh).
/// Thread-compatible.
class GraspEvaluator {
 public:
  /// `objects` in the world frame, as a generated scene holds them (parts then scenery).
  /// Throws geometry::GeometryError for an object without a mesh.
  explicit GraspEvaluator(const std::vector<datasets::SceneObject>& objects);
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

/// A grasp a detector offers for one detected part, in the world frame.
struct OfferedGrasp {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< The part as detected.
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();  ///< The gripper (TCP).
  double opening_m = 0;                                    ///< Parallel: to close from.
};

/// Issue 5's grasp success figures over many images.
struct GraspSummary {
  int images = 0;
  int offered = 0;      ///< Images with at least one grasp offered.
  int top1_ok = 0;      ///< Images whose first grasp held (of `offered`).
  int top5_ok = 0;      ///< Grasps among each image's first five that held...
  int top5_slots = 0;   ///< ...of this many offered.
  std::map<std::string, int> failures;  ///< Reason -> count, over the top-5 grasps.
  [[nodiscard]] double top1() const { return offered > 0 ? static_cast<double>(top1_ok) / offered : 0.0; }
  [[nodiscard]] double top5() const { return top5_slots > 0 ? static_cast<double>(top5_ok) / top5_slots : 0.0; }
  void Add(const GraspSummary& other);
};

/// Judges each image's offered grasps (best first) at the TRUE poses: the target of a grasp is
/// the true part nearest the detection (centres of the model's bounding box; none within half
/// the part's diameter: "no true part there"), judged by GraspEvaluator.
class GraspScorer {
 public:
  explicit GraspScorer(std::shared_ptr<const geometry::TriangleMesh> part);
  /// `scene`: the image's true objects in the world frame (parts with label >= 0, then
  /// scenery); parts with this scorer's mesh are the candidates for the target. Throws
  /// spec::SpecError for a bad gripper.
  void AddImage(const std::vector<datasets::SceneObject>& scene, const std::vector<OfferedGrasp>& offered,
                const grasp::Gripper& gripper);
  [[nodiscard]] const GraspSummary& summary() const { return summary_; }

 private:
  std::shared_ptr<const geometry::TriangleMesh> part_;
  Eigen::Vector3d centre_O_;
  double diameter_ = 0;
  GraspSummary summary_;
};

}  // namespace binpick::evaluation
