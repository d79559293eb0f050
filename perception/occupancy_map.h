#pragma once
/// @file
/// The workspace's occupancy map (an OctoMap octree behind a pimpl) and the insertion of depth
/// frames into it with free-space clearing.
///
/// Insertion follows OctoMap's `insertPointCloud(..., discretize = true)` exactly: the
/// points are reduced to their voxels, a ray is cast from the sensor origin to each endpoint
/// voxel's centre with OctoMap's own ray keys (Amanatides & Woo), the voxels it passes get a
/// miss and the endpoint voxels a hit (a voxel that is both only a hit); an endpoint farther
/// than the maximum range gives a miss ray of that length and no hit. What differs is how the
/// updates reach the tree: the voxels are marked in a dense grid over the frame's extent, and
/// the tree is updated in one depth-first pass in which a cube whose voxels all get the same
/// update, and which the tree holds as one node (pruned, or not yet known), is updated as that
/// one node. The resulting tree is the one OctoMap's call builds (same leaves, values and
/// pruning); the stock call descends from the root once per voxel.

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace binpick::perception {

struct OccupancyMapOptions {
  double resolution_m = 0.005;  ///< Leaf voxel edge, m.
  /// Points farther than this from the sensor give free space up to it and no hit, m
  /// (negative: no limit).
  double max_range_m = 2.0;
  double prob_hit = 0.7;        ///< Occupancy probability of a hit (OctoMap's default).
  double prob_miss = 0.4;       ///< Of a miss.
  double clamp_min = 0.1192;    ///< Probabilities are clamped to [clamp_min, clamp_max].
  double clamp_max = 0.971;
  double occupied_threshold = 0.5;  ///< A voxel above it is occupied.

  /// Throws spec::SpecError naming the bad field.
  void Validate() const;
};

enum class Occupancy { kUnknown, kFree, kOccupied };

/// One occupied leaf of the map (a pruned leaf covers a larger cube).
struct OccupiedVoxel {
  Eigen::Vector3d center_W;
  double size_m = 0;
};

/// An occupancy map of the workspace in the world frame W. A snapshot handed out by
/// OccupancyMapper::Snapshot() never changes; readers need no lock.
class OccupancyMap {
 public:
  explicit OccupancyMap(const OccupancyMapOptions& options = {});
  ~OccupancyMap();
  OccupancyMap(const OccupancyMap& other);
  OccupancyMap& operator=(const OccupancyMap& other);
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  [[nodiscard]] double resolution() const;
  /// The state of the voxel holding p_W.
  [[nodiscard]] Occupancy At(const Eigen::Vector3d& p_W) const;
  /// Every occupied leaf.
  [[nodiscard]] std::vector<OccupiedVoxel> OccupiedVoxels() const;
  /// Occupied leaves whose centre lies inside `box_W` (pruned leaves overlapping it count).
  [[nodiscard]] std::vector<OccupiedVoxel> OccupiedVoxelsIn(const Eigen::AlignedBox3d& box_W) const;
  /// Number of tree nodes.
  [[nodiscard]] std::size_t size() const;
  /// Memory the tree uses, bytes.
  [[nodiscard]] std::size_t memory_bytes() const;

  /// OctoMap's binary format (`.bt`: maximum-likelihood occupancy, what octovis opens).
  /// Throws geometry::GeometryError naming the file when it cannot be written.
  void WriteBt(const std::string& path) const;
  /// Reads a `.bt` file; throws geometry::GeometryError naming the file and the problem.
  static OccupancyMap ReadBt(const std::string& path);
  /// The `.bt` bytes, for a planner in another process or a log.
  [[nodiscard]] std::string ToBt() const;

  struct Impl;
  [[nodiscard]] const Impl& impl() const { return *impl_; }
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// What one insertion did.
struct InsertStats {
  std::size_t points = 0;         ///< Valid points given.
  std::size_t filtered = 0;       ///< Of them, dropped as hits by the self filter (rays kept).
  std::size_t endpoints = 0;      ///< Distinct endpoint voxels (rays cast).
  std::size_t occupied_updates = 0;
  std::size_t free_updates = 0;
  double milliseconds = 0;
};

/// Inserts frames into an occupancy map.
///
/// `points_W` are measured points in the world frame (non-finite ones are skipped);
/// `drop_hit[i]`, when given, marks points that clear space along their ray but are not hits
/// (the robot's own links, the held part: the self filter). Throws spec::SpecError for a
/// non-finite origin or a drop mask of the wrong size. Not thread-safe on one map.
InsertStats InsertPoints(OccupancyMap& map, const std::vector<Eigen::Vector3f>& points_W,
                         const Eigen::Vector3d& origin_W, const std::vector<bool>* drop_hit = nullptr);

}  // namespace binpick::perception
