#pragma once
/// @file
/// The work type database: what the work detection subsystem knows about each part type (spec
/// 3.2.1.12 ワーク種類 ID): its mesh, symmetries, detection parameters and registered grasps,
/// made from the cell file's work type entries (cell/cell_file.h), with each type's pose model
/// built once and cached on disk.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/cell/cell_file.h"
#include "binpick/grasp/grasp_generation.h"
#include "binpick/module/spec/types.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/mesh.h"
#include "binpick/perception/pose_estimation.h"
#include "binpick/perception/symmetry.h"

namespace binpick::subsystems {

/// One part type.
struct WorkType {
  spec::WorkTypeId id = 0;
  std::string name;
  std::string mesh_path;  ///< As resolved (absolute or relative to the working directory).
  geometry::LengthUnit unit = geometry::LengthUnit::kMillimetre;
  geometry::TriangleMesh mesh;  ///< In metres, the work frame.
  /// Instead of a mesh, a scanned model: points with normals in the work frame (m). Used when
  /// `mesh` has no triangles.
  geometry::PointCloud model_cloud;
  /// The symmetries; `symmetries_detected` says they were found from the mesh, not given.
  perception::SymmetryReport symmetries;
  bool symmetries_detected = false;
  /// Registered grasps (X_OG in the work frame) by gripper name. An opening of 0 means the
  /// gripper's stroke; quality defaults to 1.
  std::map<std::string, std::vector<grasp::RegisteredGrasp>> grasps;
  perception::PoseEstimationParams detection;
  /// The gripper to pick this type with, by name, one of the cell file's; empty: the robot's
  /// (cell file key "gripper"). `binpick simulate` fits it unless --gripper says otherwise.
  std::string gripper;
};

/// Loads the mesh and detects the symmetries (about a second; `find_symmetries` false skips it
/// for callers that do not use them: detection itself does not). Throws geometry::GeometryError
/// for a bad mesh file.
WorkType MakeWorkType(spec::WorkTypeId id, const std::string& name, const std::string& mesh_path,
                      geometry::LengthUnit unit, const perception::PoseEstimationParams& detection = {},
                      bool find_symmetries = true);

/// A work type from a scanned model cloud (PCD or PLY, in `unit`): normals are estimated
/// (radius 3% of the cloud's extent, towards the sensor: a PCD file's VIEWPOINT, else the origin)
/// when the file has none.
/// Symmetries are not detected (none). Throws geometry::GeometryError for a bad file.
WorkType MakeWorkTypeFromCloud(spec::WorkTypeId id, const std::string& name, const std::string& cloud_path,
                               geometry::LengthUnit unit, const perception::PoseEstimationParams& detection = {});

/// Where pose models are cached: $BINPICK_CACHE_DIR, else $XDG_CACHE_HOME/binpick, else
/// $HOME/.cache/binpick; empty when none of them is set.
std::string DefaultCacheDir();

/// A work type from its cell file entry: the mesh loaded, the symmetries the entry gives or,
/// when it gives none, found from the mesh (about a second). Throws geometry::GeometryError for a
/// mesh that cannot be read.
WorkType MakeWorkType(const cell::WorkTypeEntry& entry);

class WorkTypeDatabase {
 public:
  /// `cache_dir` holds the pose models (created when missing); empty: no disk cache.
  explicit WorkTypeDatabase(std::string cache_dir = DefaultCacheDir());

  /// The work types of a cell file. Throws spec::SpecError when the file has none,
  /// geometry::GeometryError for a mesh that cannot be read.
  static WorkTypeDatabase FromCell(const cell::CellFile& file, std::string cache_dir = DefaultCacheDir());

  /// Adds a type; a duplicate id throws spec::SpecError.
  void Add(WorkType type);
  /// The type of `id`; an unknown id throws spec::SpecError naming it and the known ids.
  [[nodiscard]] const WorkType& Get(spec::WorkTypeId id) const;
  [[nodiscard]] bool Contains(spec::WorkTypeId id) const { return types_.count(id) != 0; }
  [[nodiscard]] std::vector<spec::WorkTypeId> ids() const;

  /// The pose model of `id`: read from the cache when a file with the same mesh and parameters
  /// is there, else built (and written to the cache). Built once per database; thread-safe.
  [[nodiscard]] const perception::PoseEstimator& Estimator(spec::WorkTypeId id) const;

  /// How the last Estimator() call for a type got its model (for reports and tests).
  struct ModelSource {
    bool from_cache = false;
    double seconds = 0;  ///< Time to build or read it.
    std::string path;    ///< Cache file, empty without a cache.
  };
  [[nodiscard]] ModelSource model_source(spec::WorkTypeId id) const;

 private:
  std::string cache_dir_;
  std::map<spec::WorkTypeId, WorkType> types_;
  std::unique_ptr<std::mutex> mutex_ = std::make_unique<std::mutex>();  // Movable database.
  mutable std::map<spec::WorkTypeId, std::shared_ptr<const perception::PoseEstimator>> estimators_;
  mutable std::map<spec::WorkTypeId, ModelSource> sources_;
};

}  // namespace binpick::subsystems
