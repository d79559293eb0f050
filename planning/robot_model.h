#pragma once
/// @file
/// A robot model read from URDF (urdfdom stays inside the .cpp): links with their collision
/// geometry, joints with origins, axes and limits, and serial kinematic chains between two links
/// with forward kinematics and the geometric Jacobian.

#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace binpick::planning {

enum class JointType { kRevolute, kContinuous, kPrismatic, kFixed };

struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  std::string parent_link, child_link;
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();  ///< Joint frame in the parent link.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();          ///< Unit, in the joint frame.
  double lower = 0, upper = 0;                              ///< rad or m (continuous: +-inf).
  double max_velocity = 0;                                  ///< rad/s or m/s (0: not given).
  double max_effort = 0;                                    ///< N m or N (0: not given).
};

/// One collision shape of a link, in the link's frame.
struct CollisionShape {
  enum class Kind { kMesh, kBox, kSphere, kCylinder };
  Kind kind = Kind::kMesh;
  Eigen::Isometry3d X_LG = Eigen::Isometry3d::Identity();
  std::string mesh_path;  ///< Resolved against the URDF's folder (kMesh).
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
  /// Box: edge lengths. Sphere: radius in x. Cylinder: radius in x, length in y (along z). m.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

struct Link {
  std::string name;
  std::vector<CollisionShape> collision;
};

class KinematicChain;

class RobotModel {
 public:
  /// Reads a URDF file. Throws geometry::GeometryError naming the file for a missing file,
  /// malformed XML or URDF, a joint type binpick does not model (floating, planar), a bad limit
  /// (lower above upper, non-finite), or a mesh given by `package://` (not resolvable here).
  static RobotModel FromUrdfFile(const std::string& path);
  /// The same from text; meshes resolve against `base_dir`; errors name `source`.
  static RobotModel FromUrdfString(const std::string& xml, const std::string& base_dir,
                                   const std::string& source = "<urdf>");

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::string& root_link() const { return root_; }
  [[nodiscard]] const std::map<std::string, Link>& links() const { return links_; }
  [[nodiscard]] const std::map<std::string, Joint>& joints() const { return joints_; }
  /// Throws spec::SpecError naming the unknown link and the known ones.
  [[nodiscard]] const Link& link(const std::string& name) const;

  /// The serial chain from `base` down to `tip` (tip a descendant of base). Throws
  /// spec::SpecError for an unknown link or a tip that does not hang below the base.
  [[nodiscard]] KinematicChain Chain(const std::string& base, const std::string& tip) const;

 private:
  std::string name_, root_;
  std::map<std::string, Link> links_;
  std::map<std::string, Joint> joints_;
  std::map<std::string, std::string> parent_joint_;  // child link -> joint
};

/// A serial chain of joints from a base link to a tip link; fixed joints are folded into the
/// transforms between the movable ones. Cheap to copy; thread-compatible.
class KinematicChain {
 public:
  KinematicChain() = default;

  [[nodiscard]] int dof() const { return static_cast<int>(movable_.size()); }
  [[nodiscard]] const std::string& base() const { return base_; }
  [[nodiscard]] const std::string& tip() const { return tip_; }
  [[nodiscard]] const std::vector<Joint>& joints() const { return movable_; }
  [[nodiscard]] Eigen::VectorXd lower() const;
  [[nodiscard]] Eigen::VectorXd upper() const;
  [[nodiscard]] Eigen::VectorXd max_velocity() const;

  /// X_BT: the tip in the base frame. Throws spec::SpecError for a wrong size or a non-finite
  /// value (limits are not checked: see CheckLimits).
  [[nodiscard]] Eigen::Isometry3d Forward(const Eigen::VectorXd& q) const;
  /// The pose in the base frame of every link along the chain, base first, tip last, with
  /// their names (the same order as link_names()).
  [[nodiscard]] std::vector<Eigen::Isometry3d> LinkPoses(const Eigen::VectorXd& q) const;
  [[nodiscard]] const std::vector<std::string>& link_names() const { return link_names_; }
  /// The geometric Jacobian at the tip, in the base frame: rows (v, w).
  [[nodiscard]] Eigen::Matrix<double, 6, Eigen::Dynamic> Jacobian(const Eigen::VectorXd& q) const;

  /// Throws spec::SpecError naming the first joint outside its limits, with value and limits.
  void CheckLimits(const Eigen::VectorXd& q) const;
  [[nodiscard]] bool WithinLimits(const Eigen::VectorXd& q, double tolerance = 1e-12) const;

 private:
  friend class RobotModel;
  void CheckInput(const Eigen::VectorXd& q) const;

  std::string base_, tip_;
  std::vector<Joint> movable_;
  // Along the chain: for each link after the base, the fixed transform from the previous link
  // to its joint frame, and the index of its joint in movable_ (-1: a fixed joint).
  struct Step {
    Eigen::Isometry3d X_PJ;
    int movable = -1;
  };
  std::vector<Step> steps_;
  std::vector<std::string> link_names_;
};

}  // namespace binpick::planning
