#pragma once
/// @file
/// The simulated cell's independent collision checker: every executed robot state against the
/// true world, by exact triangle-triangle tests on the meshes (a separating-axis test per
/// triangle pair under a bounding-box tree per mesh) and segment-triangle distances for a
/// person's capsules. It shares no collision code with planning (which uses FCL over padded
/// meshes and measured voxels), and the module never sees it.

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/person.h"
#include "binpick/grasp/gripper.h"
#include "binpick/geometry/mesh.h"
#include "binpick/planning/robot_model.h"

namespace binpick::sim {

/// A mesh with its bounding-box tree, in its own frame.
class MeshTree {
 public:
  explicit MeshTree(const geometry::TriangleMesh& mesh);
  /// Whether the two meshes' surfaces cross (A at X_WA, B at X_WB).
  [[nodiscard]] static bool Intersect(const MeshTree& a, const Eigen::Isometry3d& X_WA, const MeshTree& b,
                                      const Eigen::Isometry3d& X_WB);
  /// Whether the mesh at X_WM comes within the capsule.
  [[nodiscard]] bool TouchesCapsule(const Eigen::Isometry3d& X_WM, const datasets::Capsule& capsule) const;
  /// The mesh's bounding box in the world at X_WM.
  [[nodiscard]] Eigen::AlignedBox3d WorldBox(const Eigen::Isometry3d& X_WM) const;

  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // Children (inner node).
    int first = 0, count = 0;   // Triangles (leaf).
  };

 private:
  int Build(int first, int count);
  std::vector<Eigen::Vector3d> v_;
  std::vector<Eigen::Vector3i> t_;
  std::vector<Node> nodes_;
};

/// Something of the true world, at its pose.
struct AuditObject {
  std::string name;  ///< "part_3", "bin", "table", "tray_part_1", "obstacle_0".
  std::shared_ptr<const MeshTree> tree;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
};

class CollisionAudit {
 public:
  /// The robot's links along `chain` with collision meshes or boxes (from the URDF), the chain's
  /// base at X_WB, and the gripper on the tip. Throws what the mesh reader throws.
  CollisionAudit(const planning::RobotModel& model, const planning::KinematicChain& chain, const Eigen::Isometry3d& X_WB,
                 const grasp::Gripper& gripper);

  /// The world as it is now (replacing the previous objects).
  void SetWorld(std::vector<AuditObject> objects);
  /// The person's capsules now (empty: nobody).
  void SetPerson(std::vector<datasets::Capsule> body);
  /// The part held (its tree and pose in the flange frame), and the objects it touched when it
  /// was grasped (its contacts with them are counted apart, as grazes); nullptr: nothing held.
  void SetHeld(std::shared_ptr<const MeshTree> part, const Eigen::Isometry3d& X_TO, std::set<std::string> grazed_ok);
  /// The fingers' opening, m (parallel gripper), and how far their middle lies off the TCP
  /// along the closing direction (fingers closed on a part stop where they touch it), m.
  void SetOpening(double opening_m, double shift_m = 0) {
    opening_m_ = opening_m;
    shift_m_ = shift_m;
  }

  struct Finding {
    std::string a, b;  ///< What touched what.
    bool graze = false;  ///< The held part and a part it lay against when grasped.
  };
  /// The first contact of the robot (links, gripper, held part) with the world at q, if any.
  [[nodiscard]] std::optional<Finding> Check(const Eigen::VectorXd& q) const;
  /// The objects the held part at q crosses (for the grasp's exemptions).
  [[nodiscard]] std::set<std::string> Crossing(const MeshTree& part, const Eigen::Isometry3d& X_WO) const;
  /// The TCP (gripper frame) at q, world.
  [[nodiscard]] Eigen::Isometry3d Tcp(const Eigen::VectorXd& q) const;
  /// The flange at q, world.
  [[nodiscard]] Eigen::Isometry3d Flange(const Eigen::VectorXd& q) const;

 private:
  struct Body {
    std::string name;
    std::shared_ptr<const MeshTree> tree;
    std::size_t link = 0;  // Index into the chain's link poses.
    Eigen::Isometry3d X_LG = Eigen::Isometry3d::Identity();
  };
  const planning::KinematicChain& chain_;
  Eigen::Isometry3d X_WB_;
  grasp::Gripper gripper_;
  std::vector<Body> links_;
  std::vector<std::shared_ptr<const MeshTree>> gripper_trees_;  // Per gripper box (sizes fixed).
  std::vector<AuditObject> objects_;
  std::vector<Eigen::AlignedBox3d> object_boxes_;
  std::vector<datasets::Capsule> person_;
  std::shared_ptr<const MeshTree> held_;
  Eigen::Isometry3d X_TO_ = Eigen::Isometry3d::Identity();
  std::set<std::string> grazed_ok_;
  double opening_m_ = 0;
  double shift_m_ = 0;
};

}  // namespace binpick::sim
