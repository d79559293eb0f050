#pragma once
/// @file
/// Scenes of spec 2.1's two scenarios, made by physics: a bin of piled parts (bin picking) and
/// a pallet of parts on a grid with clearance errors. Bullet stays inside the .cpp.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/geometry/mesh.h"

namespace binpick::datasets {

/// An open box standing on the world's z = 0 plane, centred on the origin (inner floor at
/// z = floor_thickness_m).
struct BinSpec {
  Eigen::Vector3d outer_size_m{0.30, 0.20, 0.147};  ///< A VDA KLT 3147 small load carrier.
  double wall_m = 0.005;                            ///< Wall thickness.
  double floor_thickness_m = 0.005;
  /// Inner box (the free volume) in world coordinates.
  [[nodiscard]] Eigen::AlignedBox3d Inner() const;
  void Validate() const;

  /// The smallest standard small load carrier (VDA KLT 3147, 3214, 4147, 4213, 4280, 6147,
  /// 6280) whose inner volume is at least 3 times the parts' bounding boxes: full enough that
  /// a pile of `parts` stacks, roomy enough that it stays below the rim.
  static BinSpec ForParts(const geometry::TriangleMesh& part, int parts);
  /// "KLT 3214" etc. for the standard sizes, else "custom".
  [[nodiscard]] std::string Name() const;
};

/// The bin's floor and walls as five box meshes, labelled `label` (negative: scenery).
std::vector<SceneObject> BinObjects(const BinSpec& bin, std::int32_t label = -2);
/// A flat pallet/table top: a box of `size` whose top face is z = 0.
std::vector<SceneObject> PalletObjects(const Eigen::Vector2d& size_m, std::int32_t label = -3);

/// A box mesh, centred on its frame's origin.
geometry::TriangleMesh BoxMesh(const Eigen::Vector3d& size_m);

/// The collision model of a part: a convex decomposition (HACD from Bullet's extras) of the
/// mesh after vertex-clustering it to ~`cluster_m` detail. Built once per part type.
struct PartCollisionModel {
  std::vector<std::vector<Eigen::Vector3d>> hulls;  ///< Convex pieces (their points), m.
  /// Collision margin around each piece, m: half the clustering cell, so that the pieces plus
  /// margin cover the true surface the clustering pulled inward.
  double margin_m = 0.0;
  double mass_kg = 0.0;
  /// Where the part's mass is centred, in its own frame: the body turns about it. Zero (the
  /// mesh frame's origin) unless set; geometry::CentreOfMass gives the solid's.
  Eigen::Vector3d centre_of_mass_m = Eigen::Vector3d::Zero();
};
PartCollisionModel MakeCollisionModel(const geometry::TriangleMesh& part, double cluster_m = 0.0);

struct PileOptions {
  int parts = 30;
  std::uint64_t seed = 0;
  double max_sim_time_s = 12.0;  ///< Simulated seconds before giving up on "at rest".
  double time_step_s = 1.0 / 240.0;
  /// At rest: every part asleep or slower than this (m/s) and this (rad/s) for 0.25 s.
  double rest_linear_mps = 0.003;
  double rest_angular_rps = 0.06;
  void Validate() const;
};

struct PileResult {
  std::vector<Eigen::Isometry3d> X_WO;  ///< Final part poses.
  bool at_rest = false;
  double sim_time_s = 0.0;
  int steps = 0;
};

/// Drops `options.parts` copies of `part` in random poses from above the bin's centre and
/// simulates until all are at rest (or the time limit). Deterministic for a seed on a machine.
PileResult SettlePile(const geometry::TriangleMesh& part, const PartCollisionModel& model,
                      const BinSpec& bin, const PileOptions& options);

/// A fixed box of a physics world: its centre pose and full edge lengths, m.
struct StaticBox {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

/// Parts that start at `X_WO_start` (at rest) settled among fixed boxes: the rest of a pile
/// after one part was taken out, or a released part falling onto a tray with the parts already
/// there. Unlike SettlePile's drop, the parts start slow, so thin walls hold them without
/// thickening. Deterministic on a machine.
PileResult SettleParts(const geometry::TriangleMesh& part, const PartCollisionModel& model,
                       const std::vector<StaticBox>& boxes, const std::vector<Eigen::Isometry3d>& X_WO_start,
                       const PileOptions& options);

struct PalletOptions {
  int rows = 4;
  int cols = 5;
  double clearance_m = 0.01;       ///< Gap between neighbouring parts' footprints.
  double position_noise_m = 0.003; ///< Per part, uniform in +-.
  double yaw_noise_deg = 3.0;      ///< Per part, uniform in +-.
  std::uint64_t seed = 0;
};

/// Parts on a grid on a pallet top at z = 0, each in the part's most stable resting pose (the
/// pose one part settles to on a plane) with position and yaw noise.
PileResult MakePallet(const geometry::TriangleMesh& part, const PartCollisionModel& model,
                      const PalletOptions& options);

/// How many layers deep the parts lie, on average over the floor area they cover: the top view
/// is cut into `cell_m` cells and each covered cell counts the parts above it. 1 is a single
/// layer; more means parts lie on parts.
double MeanLayerCount(const geometry::TriangleMesh& part, const std::vector<Eigen::Isometry3d>& X_WO,
                      double cell_m = 0.002);

/// The deepest interpenetration between any two parts, m, measured on the true meshes
/// (independently of the physics): surface samples of one part that lie inside another, each
/// scored by its distance to that part's surface along the nearest of the six axis directions
/// (an upper bound of the true depth). 0 when no sample is inside another part.
double MaxInterpenetration(const geometry::TriangleMesh& part,
                           const std::vector<Eigen::Isometry3d>& X_WO, std::size_t samples = 3000);

}  // namespace binpick::datasets
