#pragma once
/// @file
/// Model-based grasps for detected parts: the registered grasps X_OG of a work type (and their
/// symmetric copies) placed at a detection's pose, kept when the open gripper clears the
/// measured scene and the cell's known obstacles (the bin) at the grasp and at the pre-grasp
/// above it, when nothing but the target lies where the closing fingers sweep, and when the
/// approach comes from the bin's opening. Each kept grasp carries its clearance and a graspability in [0, 1].
///
/// A parallel grasp is also tried turned about its closing line so that it comes straight
/// through the opening (the registered approaches are a few per closing line, and a tilted one
/// dips a finger's corner toward what the part lies on); turned, the open gripper must clear the
/// part's mesh and the pads' first contacts must hold.
///
/// The scene is the measured cloud in the sensor frame. The target's own points (within
/// `own_surface_m` of its model surface at the detected pose) are not obstacles: the pads touch
/// them by design. Every other point inside a finger or palm box (grown by `margin_m`) is a
/// collision; the clearance is the smallest distance from any other point to the fingers and
/// the region they sweep at the grasp (the palm and the pre-grasp are only tested). The
/// test is exact for points, so no octree is built per part (FCL's collision geometry for
/// clouds, an OcTree, would need one per target to leave its own points out).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/grasp/grasp_generation.h"
#include "binpick/grasp/graspability.h"
#include "binpick/grasp/gripper.h"
#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/mesh.h"
#include "binpick/geometry/point_cloud.h"

namespace binpick::grasp {

struct GraspCheckParams {
  double pre_grasp_m = 0.05;        ///< The pre-grasp: this far back along the approach.
  double approach_cone_deg = 45.0;  ///< Largest angle between the approach and `opening_S`.
  double own_surface_m = 0.004;     ///< Points this near the target's surface are the target.
  double margin_m = 0.002;          ///< Boxes grown by this for the collision test.
  double clearance_full_m = 0.010;  ///< Clearance at which the clearance term reaches 1.
  double friction = 0.5;            ///< Coulomb mu, for contacts re-checked after a stop short.
  /// Check returns at most this many grasps, the best (0: all that pass); the last and dearest
  /// test, that the fingers come down through seen space, then stops early. Work detection,
  /// which reports a part's best grasp, uses 1.
  int max_grasps = 0;
  /// The fingers (grown by margin_m) must lie in seen space: no sample of them more than this
  /// behind the measured surface at its pixel (a few times the sensor's noise).
  double seen_tolerance_m = 0.002;
  /// The scene is thinned to one point per cube of this size (0: every point); the collision
  /// test then errs by at most this, well inside `margin_m` plus the gripper's clearance. An
  /// organised cloud (a depth image's) is thinned to every k-th pixel of every k-th row, k from
  /// the median spacing of neighbouring pixels.
  double scene_voxel_m = 0.002;
  /// Throws spec::SpecError naming the bad field.
  void Validate() const;
};

struct CheckedGrasp {
  Eigen::Isometry3d X_SG = Eigen::Isometry3d::Identity();  ///< Gripper in the sensor frame.
  /// The registered grasp used, moved back along its approach when the gripper stops short.
  Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();
  double opening_m = 0;
  double clearance_m = 0;  ///< Nearest obstacle point to the open fingers and their sweep at the grasp.
  /// The depth map's graspability at the grasp (MapScoreAt), 1 when the checker has no map.
  double map_score = 1;
  /// confidence x min(1, clearance / clearance_full) x (the registered grasp's quality + 1) / 2
  /// x (map_score + 1) / 2: the detection's confidence, room around the fingers, how well the
  /// contacts sit in the friction cones, and how much room the depth map sees for the gripper
  /// there (Domae's map, smoothed: high deep inside a graspable region, so tolerant of pose
  /// error). The last two only halve it at worst: the collision test is exact, the terms rank.
  double graspability = 0;
};

/// The grasps with each discrete symmetry S of the part applied (S * X_OG): a symmetric part
/// seen in one pose is also in the pose S, so its grasps are too.
std::vector<RegisteredGrasp> WithSymmetries(const std::vector<RegisteredGrasp>& grasps,
                                            const std::vector<Eigen::Isometry3d>& symmetries);

/// A part's continuous symmetry: it looks the same turned about this line by any angle.
struct SymmetryAxis {
  Eigen::Vector3d direction_O = Eigen::Vector3d::UnitZ();  ///< Unit, part frame.
  Eigen::Vector3d point_O = Eigen::Vector3d::Zero();       ///< A point on the axis, part frame.
};

/// `grasp` turned about `axis` by the angle that brings its approach (G's z) nearest to
/// `toward_O` (a direction in the part frame, e.g. the bin's opening seen from the part). A part
/// lying on a rotationally symmetric side shows the camera any turn of itself, and its detected
/// turn about the axis is arbitrary: the registered grasps, fixed to the mesh, then meet it at
/// arbitrary approaches, most of them sideways. Empty when the approach runs along the axis
/// (no turn changes it) or the turn is under `min_turn_rad`.
std::optional<RegisteredGrasp> TurnedAboutAxis(const RegisteredGrasp& grasp, const SymmetryAxis& axis,
                                               const Eigen::Vector3d& toward_O, double min_turn_rad = 0);

struct PartCollision;  // The part's mesh as collision geometry (grasp_check.cpp).

/// A part's surface samples (its frame), dense enough to tell its own measured points from
/// others' at `own_surface_m` (GraspCheckParams). Drawn once per part and handed to every check
/// of it; without them, each check draws its own.
struct PartSurface {
  PartSurface(const geometry::TriangleMesh& part, double own_surface_m);
  double own_surface_m = 0;
  std::vector<Eigen::Vector3f> points_O;
  /// Poses the part may be mistaken for: a detection X_SO may really be X_SO * T (a
  /// near-symmetric twin, perception's PoseEstimator::twins()). A parallel grasp must then hold
  /// for each: the pads' first contacts on the part at X_SO * T inside the friction cones too,
  /// so that the wrong one of a pair of twins is still held.
  std::vector<Eigen::Isometry3d> twins;
  /// The part's mesh, for parallel grasps turned about their closing line (shared by copies).
  std::shared_ptr<const PartCollision> collision;
};

/// Checks one detected part's grasps against a scene. Built once per frame (the scene's
/// spatial index), then asked per detection. Thread-compatible.
class GraspChecker {
 public:
  /// `scene_S`: measured points in the sensor frame (non-finite points are skipped);
  /// `opening_S`: unit direction into the bin through its opening (for a camera above the bin,
  /// the optical axis (0, 0, 1)). Throws spec::SpecError for bad parameters or a zero direction.
  GraspChecker(const geometry::PointCloud& scene_S, const Eigen::Vector3d& opening_S,
               const GraspCheckParams& params = {});
  /// The same from a depth image: only the pixels kept by the thinning are unprojected (every
  /// k-th of every k-th row, k from the median depth, so that points are about scene_voxel_m
  /// apart). Throws spec::SpecError also for a depth image whose size disagrees with K.
  GraspChecker(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
               const Eigen::Vector3d& opening_S, const GraspCheckParams& params = {});
  ~GraspChecker();
  GraspChecker(const GraspChecker&) = delete;
  GraspChecker& operator=(const GraspChecker&) = delete;

  /// A known obstacle of the cell, the bin's walls and floor above all (their faces are seen
  /// at grazing angles, where sensors measure nothing): `mesh` at X_SM in the sensor frame,
  /// tested against every gripper box with FCL. Throws geometry::GeometryError for an empty
  /// mesh.
  void AddObstacle(const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_SM);

  /// The frame's graspability map (graspability.h, for the same gripper kind as the checks) and
  /// the camera's intrinsics: each grasp's map_score is read from it. Both must outlive the
  /// checker's use of them.
  void SetMap(const GraspabilityMap& map, const geometry::PinholeIntrinsics& K);

  /// The grasps of `part` at X_SO that pass, best graspability first. `confidence` is the
  /// detection's, in [0, 1]; `surface`, the part's (optional). Throws spec::SpecError for a bad
  /// gripper or confidence, or a surface drawn for another own_surface_m.
  [[nodiscard]] std::vector<CheckedGrasp> Check(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                                double confidence, const std::vector<RegisteredGrasp>& grasps,
                                                const ParallelGripper& gripper,
                                                const PartSurface* surface = nullptr) const;

  /// A suction cup's grasps (the lip's centre at X_SO * X_OG): the cup and bellows (a square of
  /// the cup's diameter from the lip to the body) and the body, at the grasp and the pre-grasp,
  /// hold no scene point but the target's and touch no known obstacle; the clearance is measured
  /// around the cup.
  [[nodiscard]] std::vector<CheckedGrasp> Check(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                                double confidence, const std::vector<RegisteredGrasp>& grasps,
                                                const SuctionGripper& gripper,
                                                const PartSurface* surface = nullptr) const;

  /// The benchmark's baseline and the tests' reference: the same check with every scene point
  /// tested against every box of every grasp (no spatial index).
  [[nodiscard]] std::vector<CheckedGrasp> CheckBaseline(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                                        double confidence, const std::vector<RegisteredGrasp>& grasps,
                                                        const ParallelGripper& gripper,
                                                        const PartSurface* surface = nullptr) const;
  [[nodiscard]] std::vector<CheckedGrasp> CheckBaseline(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                                        double confidence, const std::vector<RegisteredGrasp>& grasps,
                                                        const SuctionGripper& gripper,
                                                        const PartSurface* surface = nullptr) const;

  struct Shape;  // A gripper kind's boxes and rules (grasp_check.cpp).

 private:
  [[nodiscard]] std::vector<CheckedGrasp> Run(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                              double confidence, const std::vector<RegisteredGrasp>& grasps,
                                              const Shape& shape, const PartSurface* surface, bool indexed) const;
  void Init(const Eigen::Vector3d& opening_S, const GraspCheckParams& params);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::grasp
