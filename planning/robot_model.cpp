#include "binpick/planning/robot_model.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <urdf_parser/urdf_parser.h>

#include "binpick/module/spec/error.h"
#include "binpick/geometry/errors.h"

namespace binpick::planning {

namespace {

Eigen::Isometry3d ToIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  X.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return X;
}

std::string Known(const std::map<std::string, Link>& links) {
  std::string known;
  for (const auto& [name, link] : links) known += (known.empty() ? "" : ", ") + name;
  return known;
}

}  // namespace

RobotModel RobotModel::FromUrdfFile(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw geometry::GeometryError(path, "cannot open the URDF file");
  std::stringstream text;
  text << f.rdbuf();
  const std::string dir = std::filesystem::absolute(std::filesystem::path(path)).parent_path().string();
  return FromUrdfString(text.str(), dir, path);
}

RobotModel RobotModel::FromUrdfString(const std::string& xml, const std::string& base_dir, const std::string& source) {
  if (xml.find("<robot") == std::string::npos) throw geometry::GeometryError(source, "not a URDF: no <robot> element");
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) {
    throw geometry::GeometryError(source, "malformed URDF (urdfdom could not parse it: a missing link, joint "
                                          "element or attribute, a loop, or more than one root)");
  }
  RobotModel model;
  model.name_ = urdf->getName();
  if (!urdf->getRoot()) throw geometry::GeometryError(source, "the URDF has no root link");
  model.root_ = urdf->getRoot()->name;
  for (const auto& [name, l] : urdf->links_) {
    Link link;
    link.name = name;
    for (const auto& c : l->collision_array) {
      if (!c || !c->geometry) continue;
      CollisionShape shape;
      shape.X_LG = ToIsometry(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::MESH: {
          const auto* mesh = static_cast<const urdf::Mesh*>(c->geometry.get());
          if (mesh->filename.rfind("package://", 0) == 0) {
            throw geometry::GeometryError(source, "link '" + name + "': mesh '" + mesh->filename +
                                                      "' uses package://, which needs ROS; give a path relative to the URDF");
          }
          std::string file = mesh->filename;
          if (file.rfind("file://", 0) == 0) file = file.substr(7);
          std::filesystem::path p(file);
          if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
          shape.kind = CollisionShape::Kind::kMesh;
          shape.mesh_path = p.lexically_normal().string();
          shape.mesh_scale = Eigen::Vector3d(mesh->scale.x, mesh->scale.y, mesh->scale.z);
          break;
        }
        case urdf::Geometry::BOX: {
          const auto* box = static_cast<const urdf::Box*>(c->geometry.get());
          shape.kind = CollisionShape::Kind::kBox;
          shape.size = Eigen::Vector3d(box->dim.x, box->dim.y, box->dim.z);
          break;
        }
        case urdf::Geometry::SPHERE:
          shape.kind = CollisionShape::Kind::kSphere;
          shape.size.x() = static_cast<const urdf::Sphere*>(c->geometry.get())->radius;
          break;
        case urdf::Geometry::CYLINDER: {
          const auto* cyl = static_cast<const urdf::Cylinder*>(c->geometry.get());
          shape.kind = CollisionShape::Kind::kCylinder;
          shape.size = Eigen::Vector3d(cyl->radius, cyl->length, 0);
          break;
        }
      }
      link.collision.push_back(shape);
    }
    model.links_.emplace(name, std::move(link));
  }
  for (const auto& [name, j] : urdf->joints_) {
    Joint joint;
    joint.name = name;
    joint.parent_link = j->parent_link_name;
    joint.child_link = j->child_link_name;
    joint.X_PJ = ToIsometry(j->parent_to_joint_origin_transform);
    joint.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
    const std::string where = "joint '" + name + "'";
    switch (j->type) {
      case urdf::Joint::REVOLUTE: joint.type = JointType::kRevolute; break;
      case urdf::Joint::CONTINUOUS: joint.type = JointType::kContinuous; break;
      case urdf::Joint::PRISMATIC: joint.type = JointType::kPrismatic; break;
      case urdf::Joint::FIXED: joint.type = JointType::kFixed; break;
      default:
        throw geometry::GeometryError(source, where + ": floating and planar joints are not supported");
    }
    if (joint.type != JointType::kFixed) {
      if (!(joint.axis.allFinite() && joint.axis.norm() > 1e-9)) {
        throw geometry::GeometryError(source, where + ": the axis is zero or not finite");
      }
      joint.axis.normalize();
    }
    if (joint.type == JointType::kContinuous) {
      joint.lower = -std::numeric_limits<double>::infinity();
      joint.upper = std::numeric_limits<double>::infinity();
    } else if (joint.type != JointType::kFixed) {
      if (!j->limits) throw geometry::GeometryError(source, where + ": a " + (joint.type == JointType::kRevolute ? "revolute" : "prismatic") + " joint needs <limit>");
      joint.lower = j->limits->lower;
      joint.upper = j->limits->upper;
      if (!(std::isfinite(joint.lower) && std::isfinite(joint.upper) && joint.lower <= joint.upper)) {
        throw geometry::GeometryError(source, where + ": limits lower " + std::to_string(joint.lower) + " and upper " +
                                                  std::to_string(joint.upper) + " are not an interval");
      }
    }
    if (j->limits) {
      joint.max_velocity = j->limits->velocity;
      joint.max_effort = j->limits->effort;
      if (!(std::isfinite(joint.max_velocity) && joint.max_velocity >= 0)) {
        throw geometry::GeometryError(source, where + ": velocity limit must be finite and >= 0");
      }
    }
    if (!joint.X_PJ.matrix().allFinite()) throw geometry::GeometryError(source, where + ": origin is not finite");
    model.parent_joint_[joint.child_link] = name;
    model.joints_.emplace(name, std::move(joint));
  }
  return model;
}

const Link& RobotModel::link(const std::string& name) const {
  const auto it = links_.find(name);
  if (it == links_.end()) throw spec::SpecError("link", "unknown link '" + name + "' (known: " + Known(links_) + ")");
  return it->second;
}

KinematicChain RobotModel::Chain(const std::string& base, const std::string& tip) const {
  (void)link(base);
  (void)link(tip);
  // Walk up from the tip to the base.
  std::vector<const Joint*> path;
  std::string at = tip;
  while (at != base) {
    const auto it = parent_joint_.find(at);
    if (it == parent_joint_.end()) {
      throw spec::SpecError("tip", "link '" + tip + "' does not hang below link '" + base + "'");
    }
    const Joint& j = joints_.at(it->second);
    path.push_back(&j);
    at = j.parent_link;
  }
  KinematicChain chain;
  chain.base_ = base;
  chain.tip_ = tip;
  chain.link_names_.push_back(base);
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    const Joint& j = **it;
    KinematicChain::Step step;
    step.X_PJ = j.X_PJ;
    if (j.type != JointType::kFixed) {
      step.movable = static_cast<int>(chain.movable_.size());
      chain.movable_.push_back(j);
    }
    chain.steps_.push_back(step);
    chain.link_names_.push_back(j.child_link);
  }
  return chain;
}

Eigen::VectorXd KinematicChain::lower() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = movable_[static_cast<std::size_t>(i)].lower;
  return v;
}
Eigen::VectorXd KinematicChain::upper() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = movable_[static_cast<std::size_t>(i)].upper;
  return v;
}
Eigen::VectorXd KinematicChain::max_velocity() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = movable_[static_cast<std::size_t>(i)].max_velocity;
  return v;
}

void KinematicChain::CheckInput(const Eigen::VectorXd& q) const {
  if (q.size() != dof()) {
    throw spec::SpecError("q", "has " + std::to_string(q.size()) + " values for a chain of " + std::to_string(dof()) +
                                   " joints (" + base_ + " to " + tip_ + ")");
  }
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(q[i])) {
      throw spec::SpecError("q[" + std::to_string(i) + "]", "joint '" + movable_[static_cast<std::size_t>(i)].name + "' is not finite");
    }
  }
}

std::vector<Eigen::Isometry3d> KinematicChain::LinkPoses(const Eigen::VectorXd& q) const {
  CheckInput(q);
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(steps_.size() + 1);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  poses.push_back(X);
  for (const Step& s : steps_) {
    X = X * s.X_PJ;
    if (s.movable >= 0) {
      const Joint& j = movable_[static_cast<std::size_t>(s.movable)];
      if (j.type == JointType::kPrismatic) {
        X.translate(j.axis * q[s.movable]);
      } else {
        X.rotate(Eigen::AngleAxisd(q[s.movable], j.axis));
      }
    }
    poses.push_back(X);
  }
  return poses;
}

Eigen::Isometry3d KinematicChain::Forward(const Eigen::VectorXd& q) const { return LinkPoses(q).back(); }

Eigen::Matrix<double, 6, Eigen::Dynamic> KinematicChain::Jacobian(const Eigen::VectorXd& q) const {
  CheckInput(q);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, dof());
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> axes(static_cast<std::size_t>(dof()));  // (point, axis)
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (const Step& s : steps_) {
    X = X * s.X_PJ;
    if (s.movable >= 0) {
      const Joint& j = movable_[static_cast<std::size_t>(s.movable)];
      axes[static_cast<std::size_t>(s.movable)] = {X.translation(), X.linear() * j.axis};
      if (j.type == JointType::kPrismatic) {
        X.translate(j.axis * q[s.movable]);
      } else {
        X.rotate(Eigen::AngleAxisd(q[s.movable], j.axis));
      }
    }
  }
  const Eigen::Vector3d tip = X.translation();
  for (int i = 0; i < dof(); ++i) {
    const auto& [p, a] = axes[static_cast<std::size_t>(i)];
    if (movable_[static_cast<std::size_t>(i)].type == JointType::kPrismatic) {
      J.col(i) << a, Eigen::Vector3d::Zero();
    } else {
      J.col(i) << a.cross(tip - p), a;
    }
  }
  return J;
}

void KinematicChain::CheckLimits(const Eigen::VectorXd& q) const {
  CheckInput(q);
  for (int i = 0; i < dof(); ++i) {
    const Joint& j = movable_[static_cast<std::size_t>(i)];
    if (q[i] < j.lower || q[i] > j.upper) {
      throw spec::SpecError("q[" + std::to_string(i) + "]", "joint '" + j.name + "' at " + std::to_string(q[i]) +
                                                                  " is outside its limits [" + std::to_string(j.lower) +
                                                                  ", " + std::to_string(j.upper) + "]");
    }
  }
}

bool KinematicChain::WithinLimits(const Eigen::VectorXd& q, double tolerance) const {
  if (q.size() != dof()) return false;
  for (int i = 0; i < dof(); ++i) {
    const Joint& j = movable_[static_cast<std::size_t>(i)];
    if (!std::isfinite(q[i]) || q[i] < j.lower - tolerance || q[i] > j.upper + tolerance) return false;
  }
  return true;
}

}  // namespace binpick::planning
