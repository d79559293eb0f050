#pragma once
/// @file
/// The collision world of planning (FCL stays inside the .cpp): the robot's links at a joint
/// configuration (their URDF collision meshes grown by a padding), the static cell (boxes and
/// meshes), the obstacles WS recognition measured (occupied voxels as boxes), the part while it
/// is held (its mesh moving with the tool), and the pairs allowed to touch.
///
/// Measured obstacles come in as the occupied voxels of a WS recognition snapshot
/// (`perception::OccupancyMap::OccupiedVoxels`), each an axis-aligned box in one broad-phase
/// tree, not as an `fcl::OcTree`: FCL 0.7's distances against an OcTree are known to be wrong
/// (flexible-collision-library/fcl issues #640, #639, #504), and boxes give exact collision and
/// distance with the same code as the rest of the cell.

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/mesh.h"
#include "binpick/planning/robot_model.h"

namespace binpick::planning {

struct CollisionWorldOptions {
  double link_padding_m = 0.01;  ///< Robot link meshes grown by this along their normals, m.
  /// The links grown by this when checked against each other, m: the arm's own links need no
  /// safety margin from each other, and 10 mm around UR's wrist meshes makes wrist 1 and wrist 3
  /// touch in a large share of the joint space.
  double self_padding_m = 0.0;
  double part_padding_m = 0.005; ///< The held part's mesh grown by this, m.
  /// The tool's boxes (SetTool) grown by this, m: small, as the fingers reach in between parts
  /// that the grasp check already kept 2 mm clear of them.
  double tool_padding_m = 0.002;
};

/// A box of the tool on the chain's tip (a gripper's palm or finger), fixed in the tip frame.
struct ToolBox {
  std::string name;                                        ///< e.g. "finger_left".
  Eigen::Isometry3d X_TB = Eigen::Isometry3d::Identity();  ///< Centre and axes in the tip frame.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          ///< Full edge lengths, m.
};

/// What touches what (the first pair found).
struct Contact {
  std::string a, b;  ///< Link names, static object names, "occupancy", "attached_part".
};

/// Not thread-safe: queries move one set of collision objects (make one world per thread).
class CollisionWorld {
 public:
  /// The links along `chain` (those with collision geometry: meshes loaded through
  /// geometry::LoadMesh in metres, boxes, spheres, cylinders), the chain's base at X_WB in the
  /// world. Adjacent links along the chain may touch. Throws geometry::GeometryError for a mesh
  /// that cannot be read, spec::SpecError for bad options.
  CollisionWorld(const RobotModel& model, const KinematicChain& chain, const Eigen::Isometry3d& X_WB,
                 const CollisionWorldOptions& options = {});
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;

  /// A fixed box (edge lengths `size`, centred at X_WO) or mesh of the cell. Names must be new.
  void AddBox(const std::string& name, const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& size);
  void AddMesh(const std::string& name, const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO);
  /// Replaces the measured obstacles: occupied voxels (centre, edge) in the world frame.
  void SetOccupancy(const std::vector<std::pair<Eigen::Vector3d, double>>& voxels);
  /// The held part: its mesh at X_TP in the chain's tip frame (nullopt: nothing held), grown by
  /// `padding_m` (negative: the options' part_padding_m).
  void SetAttachedPart(const std::optional<std::pair<geometry::TriangleMesh, Eigen::Isometry3d>>& part,
                       double padding_m = -1);
  /// The tool on the tip (replacing any before, and every allowed pair that named the old tool's
  /// boxes; empty: none). Its boxes may touch the tip's link, each other and the held part.
  /// Throws spec::SpecError for a bad box or a name in use; nothing changes then.
  void SetTool(const std::vector<ToolBox>& boxes);
  /// Takes a fixed object out of the checks (false) or puts it back, e.g. the part being picked
  /// once it is held. Throws spec::SpecError for an unknown name.
  void SetEnabled(const std::string& object, bool enabled);
  /// The enabled fixed objects that `what` (a link, a tool box or "attached_part") touches at q,
  /// allowed pairs included: e.g. the parts the picked part rests on, for its lift.
  [[nodiscard]] std::vector<std::string> TouchingObjects(const Eigen::VectorXd& q, const std::string& what) const;
  /// Lets two named things touch (links, objects, "occupancy", "attached_part"), e.g. the
  /// fingers and the target while grasping; Forbid undoes it.
  void Allow(const std::string& a, const std::string& b);
  void Forbid(const std::string& a, const std::string& b);
  [[nodiscard]] bool Allowed(const std::string& a, const std::string& b) const;

  /// Whether the robot at q (and the held part) touches the cell, the measured obstacles or
  /// itself (non-adjacent links), outside the allowed pairs. Throws spec::SpecError for a bad q.
  [[nodiscard]] bool InCollision(const Eigen::VectorXd& q, Contact* contact = nullptr) const;
  /// The smallest distance between the robot (and the held part) and the cell and measured
  /// obstacles, outside the allowed pairs (0 when touching), m, capped at `cap`.
  [[nodiscard]] double Clearance(const Eigen::VectorXd& q, double cap = 1.0) const;

  /// For planning's motion bound: per link along the chain (index into KinematicChain::
  /// LinkPoses), the farthest point of its geometry from the link's origin, m; the tool and the
  /// held part count for the tip.
  [[nodiscard]] std::vector<std::pair<std::size_t, double>> GeometryRadii() const;

  /// Points fixed to the tip that bound how far the tip's load moves: the tip's origin, the
  /// corners of the tool's boxes and of the held part's bounding box (tip frame, padded).
  [[nodiscard]] std::vector<Eigen::Vector3d> TipPoints() const;
  /// The tool's boxes as given to SetTool (unpadded).
  [[nodiscard]] const std::vector<ToolBox>& tool() const;
  /// Whether the world has a fixed object of this name.
  [[nodiscard]] bool HasObject(const std::string& name) const;
  /// A fixed box's axis-aligned bounding box in the world (nullopt: no such object, or a mesh).
  [[nodiscard]] std::optional<Eigen::AlignedBox3d> ObjectBox(const std::string& name) const;
  /// Names of the links with geometry, in chain order.
  [[nodiscard]] std::vector<std::string> link_names() const;
  [[nodiscard]] const KinematicChain& chain() const;
  /// The chain's base in the world.
  [[nodiscard]] const Eigen::Isometry3d& X_WB() const;
  /// Whether a part is held.
  [[nodiscard]] bool holding() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A mesh grown by `padding` along its area-weighted vertex normals (0: unchanged).
geometry::TriangleMesh Inflated(const geometry::TriangleMesh& mesh, double padding);

}  // namespace binpick::planning
