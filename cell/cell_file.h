#pragma once
/// @file
/// The cell file: one JSON file describes a cell (its work types, its grippers, the robot and
/// the fixed boxes around it). It is read here, once and strictly, into the pieces the other
/// packages take: grasp::Gripper for each gripper, planning::PlanningCell for the robot and the
/// cell, and a WorkTypeEntry per work type for the work type database (subsystems/work_types.h).
///
///     { "work_types": [ {
///         "id": 1,                         // spec work type id, unique, >= 0
///         "name": "tless_obj_19",          // for people and logs
///         "mesh": "../parts/obj_19.stl",   // relative to the cell file
///         "unit": "mm",                    // the mesh file's length unit: mm | m
///         "gripper": "suction_10mm",       // optional: the gripper that picks it (one of "grippers")
///         "symmetries": {                  // optional: found from the mesh when absent
///           "discrete": [[r00, r01, r02, tx, r10, ..., r22, tz]],  // 3x4 row-major, t in m
///           "continuous": [{"axis": [0, 0, 1], "offset": [0, 0, 0]}]  // offset in m
///         },
///         "grasps": {                      // optional: registered grasps per gripper name
///           "robotiq_2f85_class": [{"X_OG": [...12 numbers, 3x4 row-major, t in m...],
///                                   "opening_m": 0.05, "quality": 0.9}]  // both optional
///         },                               // (`binpick grasps` writes them)
///         "detection": {"sampling_ratio": 0.05, ...}  // optional PoseEstimationParams fields
///       } ],
///       "grippers": [
///         {"name": "2f85", "type": "parallel", "stroke_m": 0.085, ..., "X_FG": [12 numbers]},
///         {"name": "cup20", "type": "suction", "cup_diameter_m": 0.02, ...} ],
///       "robot": {"urdf": "../robots/ur5e/ur5e.urdf", "base_link": "base_link", "tip_link": "tool0",
///                 "X_WB": [12 numbers], "home": [6 numbers], "gripper": "2f85"},
///       "cell": {"table": {"center": [x, y, z], "size": [x, y, z]},
///                "bin":  {"center": [x, y, z], "outer_size_m": [x, y, z], "wall_m": 0.005, "floor_m": 0.005},
///                "tray": {... as the bin ...},
///                "boxes": [{"name": "camera_post", "center": [...], "size": [...]}]} }
///
/// Every section is optional in the file; a reader that needs one asks for it (work_types(),
/// planning_cell()) and gets a clear error when it is missing. Gripper fields other than name
/// and type take grasp::ParallelGripper's and grasp::SuctionGripper's defaults. Centres of the
/// bin and tray are the middle of their bottom face; boxes are axis-aligned in the world. Paths
/// are relative to the cell file's folder.
///
/// Reading is strict and whole: an unknown key, a wrong type, a missing file, a duplicate id or
/// name, a gripper that is not among the grippers, home joints out of the URDF's limits are each
/// a spec::SpecError naming the file and the field, and nothing is returned.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "binpick/geometry/mesh.h"
#include "binpick/grasp/grasp_generation.h"
#include "binpick/grasp/gripper.h"
#include "binpick/module/spec/types.h"
#include "binpick/perception/pose_estimation.h"
#include "binpick/perception/symmetry.h"
#include "binpick/planning/cell.h"

namespace binpick::cell {

/// One entry of "work_types", as the file gives it; the mesh is not loaded here.
struct WorkTypeEntry {
  spec::WorkTypeId id = 0;
  std::string name;       ///< Given, else "work type <id>".
  std::string mesh_path;  ///< Resolved against the cell file's folder; the file exists.
  geometry::LengthUnit unit = geometry::LengthUnit::kMillimetre;
  std::string gripper;    ///< The gripper that picks it, one of the file's; empty when not named.
  perception::PoseEstimationParams detection;  ///< Defaults with the entry's fields over them.
  /// The symmetries the file gives; nullopt: none given, to be found from the mesh.
  std::optional<perception::SymmetryReport> symmetries;
  /// Registered grasps (X_OG in the work frame) by gripper name. An opening of 0 means the
  /// gripper's stroke; quality defaults to 1.
  std::map<std::string, std::vector<grasp::RegisteredGrasp>> grasps;
};

/// A whole cell file, read and checked.
class CellFile {
 public:
  /// Reads and checks every section `path` has. Throws spec::SpecError naming the file and the
  /// field (see the file comment).
  static CellFile Read(const std::string& path);

  [[nodiscard]] const std::string& path() const { return path_; }
  /// The work types; throws spec::SpecError ("<file>: work_types: missing") when the file has none.
  [[nodiscard]] const std::vector<WorkTypeEntry>& work_types() const;
  /// The grippers (empty when the file has none).
  [[nodiscard]] const std::vector<grasp::Gripper>& grippers() const { return grippers_; }
  /// The robot and the cell; throws spec::SpecError ("<file>: robot: missing") when the file
  /// has no robot.
  [[nodiscard]] const planning::PlanningCell& planning_cell() const;

 private:
  std::string path_;
  std::optional<std::vector<WorkTypeEntry>> work_types_;
  std::vector<grasp::Gripper> grippers_;
  std::optional<planning::PlanningCell> planning_cell_;
};

/// The "detection" fields (PoseEstimationParams) from JSON text over `base`, as a work type
/// entry has them; `what` names the text's source in errors. Throws spec::SpecError.
perception::PoseEstimationParams DetectionParamsFromJsonText(const std::string& text, const std::string& what,
                                                             const perception::PoseEstimationParams& base = {});

/// Writes `grasps` as the registered grasps of `gripper_name` into work type `id` of a cell
/// file, replacing that gripper's earlier ones and keeping the rest of the file (its key order,
/// one number array per line). Written to a temporary file and renamed over the old one, so a
/// failure leaves the file as it was. Throws spec::SpecError for an unreadable file, an unknown
/// id, an empty gripper name or a grasp that is not finite.
void WriteRegisteredGrasps(const std::string& file, spec::WorkTypeId id, const std::string& gripper_name,
                           const std::vector<grasp::RegisteredGrasp>& grasps);

}  // namespace binpick::cell
