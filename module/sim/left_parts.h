#pragma once
/// @file
/// Why the parts left in the bin are there, judged on the truth (the simulation's own
/// knowledge, never the module's): for each part still in the bin, whether the cell's gripper
/// could take it as it really lies, and whether the last recognition reported it.
///
/// A part is graspable at its true pose when one of the work type's registered grasps (with the
/// part's discrete symmetries applied, and turned about each continuous symmetry axis toward the
/// bin's opening, turns the module's grasp check does not try) comes from within the approach
/// cone of straight into the bin and holds it by
/// evaluation::GraspEvaluator: the fingers (cup) on the true mesh, the open gripper at the grasp
/// and at the pre-grasp clear of every true mesh and of the bin. A part that is not is beyond the
/// gripper where it lies (covered, against a wall, or among neighbours too close for the
/// fingers) until picking others changes that. A graspable one is a miss of perception or of the
/// grasp check: reported by the last recognition (a reported pose's centre within a quarter of
/// the part's diameter of its true centre) or not.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/grasp/grasp_check.h"
#include "binpick/grasp/gripper.h"
#include "binpick/module/sim/sim_cell.h"

namespace binpick::sim {

struct LeftPartsOptions {
  double approach_cone_deg = 45;  ///< About straight into the bin (the grasp check's default).
  double pre_grasp_m = 0.05;      ///< The open gripper must be clear this far back.
  Eigen::Vector3d into_bin_W = -Eigen::Vector3d::UnitZ();
};

struct LeftParts {
  int left = 0;                  ///< Parts in the bin.
  int beyond_gripper = 0;        ///< No registered grasp holds it at its true pose.
  int graspable_reported = 0;    ///< Graspable at the truth, reported, but no grasp taken.
  int graspable_unreported = 0;  ///< Graspable at the truth, not among the parts reported.
  /// The summary's lines, e.g. "12 with no grasp of the gripper at their true pose (covered, or
  /// too close to neighbours or walls)"; none for a count of zero.
  [[nodiscard]] std::vector<std::string> Lines() const;
};

/// `parts`: the truth (those in PartPlace::kBin are judged); `scenery`: the bin's walls and floor,
/// world; `grasps`: the work type's registered grasps for `gripper`; `discrete` and `axes`: the
/// part's symmetries; `reported_X_WO`: the poses the last recognition reported, world.
/// Throws geometry::GeometryError for an empty mesh.
LeftParts ExplainLeftParts(const std::vector<SimPart>& parts, const std::shared_ptr<const geometry::TriangleMesh>& mesh,
                           const std::vector<datasets::SceneObject>& scenery, const grasp::Gripper& gripper,
                           const std::vector<grasp::RegisteredGrasp>& grasps,
                           const std::vector<Eigen::Isometry3d>& discrete, const std::vector<grasp::SymmetryAxis>& axes,
                           const std::vector<Eigen::Isometry3d>& reported_X_WO, const LeftPartsOptions& options = {});

}  // namespace binpick::sim
