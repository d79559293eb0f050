#include "planning/collision_world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include "module/spec/error.h"
#include "perception/geometry/errors.h"

namespace binpick::planning {

namespace {

using Geometry = std::shared_ptr<fcl::CollisionGeometryd>;

fcl::Transform3d ToFcl(const Eigen::Isometry3d& X) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X.linear();
  T.translation() = X.translation();
  return T;
}

Geometry MeshGeometry(const geometry::TriangleMesh& mesh) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> vertices(mesh.vertices.begin(), mesh.vertices.end());
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    triangles.emplace_back(static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2]));
  }
  bvh->beginModel();
  bvh->addSubModel(vertices, triangles);
  bvh->endModel();
  return bvh;
}

std::pair<std::string, std::string> Key(const std::string& a, const std::string& b) {
  return a < b ? std::make_pair(a, b) : std::make_pair(b, a);
}

}  // namespace

geometry::TriangleMesh Inflated(const geometry::TriangleMesh& mesh, double padding) {
  if (padding == 0) return mesh;
  geometry::TriangleMesh out = mesh;
  const std::vector<Eigen::Vector3d> normals = mesh.VertexNormals();
  for (std::size_t i = 0; i < out.vertices.size(); ++i) out.vertices[i] += padding * normals[i];
  return out;
}

struct CollisionWorld::Impl {
  KinematicChain chain;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  CollisionWorldOptions options;
  struct LinkGeometry {
    std::string name;
    std::size_t pose_index = 0;  // Into KinematicChain::LinkPoses.
    std::vector<std::pair<Geometry, Eigen::Isometry3d>> shapes;  // (geometry, X_LG)
    double radius = 0;  // Farthest geometry point from the link origin.
  };
  std::vector<LinkGeometry> links;
  struct Fixed {
    std::string name;
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  std::vector<Fixed> fixed;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> voxels;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> occupancy;
  std::optional<std::pair<Geometry, Eigen::Isometry3d>> attached;  // (geometry, X_TP)
  double attached_radius = 0;
  std::set<std::pair<std::string, std::string>> allowed;

  [[nodiscard]] bool Allowed(const std::string& a, const std::string& b) const { return allowed.count(Key(a, b)) != 0; }

  // The robot's (and the held part's) collision objects at q, in the world.
  struct Posed {
    std::string name;
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  // The objects are made once (an fcl::CollisionObject recomputes its geometry's local box
  // over every vertex when constructed: that was a third of a planning run) and moved per query.
  mutable std::vector<Posed> posed;
  mutable bool posed_with_attached = false;
  const std::vector<Posed>& Pose(const Eigen::VectorXd& q) const {
    const std::vector<Eigen::Isometry3d> poses = chain.LinkPoses(q);
    if (posed.empty() || posed_with_attached != attached.has_value()) {
      posed.clear();
      for (const LinkGeometry& link : links) {
        for (const auto& shape : link.shapes) posed.push_back({link.name, std::make_unique<fcl::CollisionObjectd>(shape.first)});
      }
      if (attached) posed.push_back({"attached_part", std::make_unique<fcl::CollisionObjectd>(attached->first)});
      posed_with_attached = attached.has_value();
    }
    std::size_t k = 0;
    for (const LinkGeometry& link : links) {
      for (const auto& [geometry, X_LG] : link.shapes) {
        posed[k].object->setTransform(ToFcl(X_WB * poses[link.pose_index] * X_LG));
        posed[k++].object->computeAABB();
      }
    }
    if (attached) {
      posed[k].object->setTransform(ToFcl(X_WB * poses.back() * attached->second));
      posed[k].object->computeAABB();
    }
    return posed;
  }
};

namespace {

bool Touch(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  if (!a.getAABB().overlap(b.getAABB())) return false;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&a, &b, request, result);
  return result.isCollision();
}

bool TouchesAny(const fcl::CollisionObjectd& a, const fcl::DynamicAABBTreeCollisionManagerd& manager) {
  struct Data {
    bool hit = false;
  } data;
  manager.collide(const_cast<fcl::CollisionObjectd*>(&a), &data,
                  [](fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* raw) {
                    auto* d = static_cast<Data*>(raw);
                    if (d->hit) return true;
                    d->hit = Touch(*o1, *o2);
                    return d->hit;
                  });
  return data.hit;
}

double Distance(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b, double cap) {
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  result.min_distance = cap;
  fcl::distance(&a, &b, request, result);
  return std::max(0.0, std::min(cap, result.min_distance));
}

}  // namespace

CollisionWorld::CollisionWorld(const RobotModel& model, const KinematicChain& chain, const Eigen::Isometry3d& X_WB,
                               const CollisionWorldOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (!(std::isfinite(options.link_padding_m) && options.link_padding_m >= 0)) {
    throw spec::SpecError("link_padding_m", "must be finite and >= 0");
  }
  if (!(std::isfinite(options.part_padding_m) && options.part_padding_m >= 0)) {
    throw spec::SpecError("part_padding_m", "must be finite and >= 0");
  }
  if (!X_WB.matrix().allFinite()) throw spec::SpecError("X_WB", "pose is not finite");
  impl_->chain = chain;
  impl_->X_WB = X_WB;
  impl_->options = options;
  const double pad = options.link_padding_m;
  const auto& names = chain.link_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const Link& link = model.link(names[i]);
    if (link.collision.empty()) continue;
    Impl::LinkGeometry g;
    g.name = link.name;
    g.pose_index = i;
    for (const CollisionShape& s : link.collision) {
      Geometry geometry;
      switch (s.kind) {
        case CollisionShape::Kind::kMesh: {
          geometry::TriangleMesh mesh = geometry::LoadMesh(s.mesh_path, geometry::LengthUnit::kMetre);
          for (auto& v : mesh.vertices) v = v.cwiseProduct(s.mesh_scale);
          mesh = Inflated(mesh, pad);
          for (const auto& v : mesh.vertices) g.radius = std::max(g.radius, (s.X_LG * v).norm());
          geometry = MeshGeometry(mesh);
          break;
        }
        case CollisionShape::Kind::kBox:
          geometry = std::make_shared<fcl::Boxd>(s.size.x() + 2 * pad, s.size.y() + 2 * pad, s.size.z() + 2 * pad);
          g.radius = std::max(g.radius, s.X_LG.translation().norm() + (0.5 * s.size + Eigen::Vector3d::Constant(pad)).norm());
          break;
        case CollisionShape::Kind::kSphere:
          geometry = std::make_shared<fcl::Sphered>(s.size.x() + pad);
          g.radius = std::max(g.radius, s.X_LG.translation().norm() + s.size.x() + pad);
          break;
        case CollisionShape::Kind::kCylinder:
          geometry = std::make_shared<fcl::Cylinderd>(s.size.x() + pad, s.size.y() + 2 * pad);
          g.radius = std::max(g.radius, s.X_LG.translation().norm() + std::hypot(s.size.x() + pad, 0.5 * s.size.y() + pad));
          break;
      }
      g.shapes.emplace_back(geometry, s.X_LG);
    }
    impl_->links.push_back(std::move(g));
  }
  // Neighbours along the chain may touch; so may links that touch when the arm is at zero (they
  // are built that way: padding makes some wrist links overlap there).
  for (std::size_t i = 0; i + 1 < impl_->links.size(); ++i) Allow(impl_->links[i].name, impl_->links[i + 1].name);
  const auto& posed = impl_->Pose(Eigen::VectorXd::Zero(chain.dof()));
  for (std::size_t i = 0; i < posed.size(); ++i) {
    for (std::size_t j = i + 1; j < posed.size(); ++j) {
      if (posed[i].name != posed[j].name && Touch(*posed[i].object, *posed[j].object)) Allow(posed[i].name, posed[j].name);
    }
  }
  impl_->occupancy = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
}

CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

void CollisionWorld::AddBox(const std::string& name, const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& size) {
  if (!(size.allFinite() && size.minCoeff() > 0)) throw spec::SpecError(name, "a box needs three positive edges");
  if (!X_WO.matrix().allFinite()) throw spec::SpecError(name, "pose is not finite");
  for (const auto& f : impl_->fixed) {
    if (f.name == name) throw spec::SpecError(name, "an object of this name is already in the world");
  }
  auto object = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z()), ToFcl(X_WO));
  object->computeAABB();
  impl_->fixed.push_back({name, std::move(object)});
}

void CollisionWorld::AddMesh(const std::string& name, const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO) {
  if (mesh.triangles.empty()) throw spec::SpecError(name, "the mesh is empty");
  if (!X_WO.matrix().allFinite()) throw spec::SpecError(name, "pose is not finite");
  for (const auto& f : impl_->fixed) {
    if (f.name == name) throw spec::SpecError(name, "an object of this name is already in the world");
  }
  auto object = std::make_unique<fcl::CollisionObjectd>(MeshGeometry(mesh), ToFcl(X_WO));
  object->computeAABB();
  impl_->fixed.push_back({name, std::move(object)});
}

void CollisionWorld::SetOccupancy(const std::vector<std::pair<Eigen::Vector3d, double>>& voxels) {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  objects.reserve(voxels.size());
  std::map<double, std::shared_ptr<fcl::Boxd>> boxes;  // One geometry per voxel size.
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const auto& [centre, edge] = voxels[i];
    if (!(centre.allFinite() && std::isfinite(edge) && edge > 0)) {
      throw spec::SpecError("voxels[" + std::to_string(i) + "]", "needs a finite centre and a positive edge");
    }
    auto& box = boxes[edge];
    if (!box) box = std::make_shared<fcl::Boxd>(edge, edge, edge);
    fcl::Transform3d T = fcl::Transform3d::Identity();
    T.translation() = centre;
    objects.push_back(std::make_unique<fcl::CollisionObjectd>(box, T));
    objects.back()->computeAABB();
  }
  auto manager = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
  std::vector<fcl::CollisionObjectd*> raw;
  raw.reserve(objects.size());
  for (auto& o : objects) raw.push_back(o.get());
  manager->registerObjects(raw);
  manager->setup();
  impl_->voxels = std::move(objects);
  impl_->occupancy = std::move(manager);
}

void CollisionWorld::SetAttachedPart(const std::optional<std::pair<geometry::TriangleMesh, Eigen::Isometry3d>>& part) {
  if (!part) {
    impl_->attached.reset();
    impl_->posed.clear();
    return;
  }
  if (part->first.triangles.empty()) throw spec::SpecError("attached_part", "the mesh is empty");
  if (!part->second.matrix().allFinite()) throw spec::SpecError("attached_part", "X_TP is not finite");
  const geometry::TriangleMesh inflated = Inflated(part->first, impl_->options.part_padding_m);
  impl_->attached_radius = 0;
  for (const auto& v : inflated.vertices) impl_->attached_radius = std::max(impl_->attached_radius, (part->second * v).norm());
  impl_->attached.emplace(MeshGeometry(inflated), part->second);
  impl_->posed.clear();  // Rebuilt with the new part's geometry.
  // The part sits in the hand: it may touch the last link.
  if (!impl_->links.empty()) Allow("attached_part", impl_->links.back().name);
}

void CollisionWorld::Allow(const std::string& a, const std::string& b) { impl_->allowed.insert(Key(a, b)); }
void CollisionWorld::Forbid(const std::string& a, const std::string& b) { impl_->allowed.erase(Key(a, b)); }

bool CollisionWorld::InCollision(const Eigen::VectorXd& q, Contact* contact) const {
  const auto& posed = impl_->Pose(q);
  auto report = [contact](const std::string& a, const std::string& b) {
    if (contact != nullptr) *contact = {a, b};
    return true;
  };
  for (std::size_t i = 0; i < posed.size(); ++i) {
    const auto& [name, object] = posed[i];
    for (const auto& f : impl_->fixed) {
      if (!impl_->Allowed(name, f.name) && Touch(*object, *f.object)) return report(name, f.name);
    }
    if (!impl_->voxels.empty() && !impl_->Allowed(name, "occupancy") && TouchesAny(*object, *impl_->occupancy)) {
      return report(name, "occupancy");
    }
    for (std::size_t j = i + 1; j < posed.size(); ++j) {
      const auto& [other, other_object] = posed[j];
      if (other == name || impl_->Allowed(name, other)) continue;
      if (Touch(*object, *other_object)) return report(name, other);
    }
  }
  return false;
}

double CollisionWorld::Clearance(const Eigen::VectorXd& q, double cap) const {
  const auto& posed = impl_->Pose(q);
  double best = cap;
  for (const auto& [name, object] : posed) {
    for (const auto& f : impl_->fixed) {
      if (!impl_->Allowed(name, f.name)) best = std::min(best, Distance(*object, *f.object, best));
    }
    if (!impl_->voxels.empty() && !impl_->Allowed(name, "occupancy")) {
      struct Data {
        double best;
      } data{best};
      impl_->occupancy->distance(const_cast<fcl::CollisionObjectd*>(object.get()), &data,
                                 [](fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* raw, double& dist) {
                                   auto* d = static_cast<Data*>(raw);
                                   d->best = std::min(d->best, Distance(*o1, *o2, d->best));
                                   dist = d->best;
                                   return d->best <= 0;
                                 });
      best = std::min(best, data.best);
    }
  }
  return best;
}

std::vector<std::pair<std::size_t, double>> CollisionWorld::GeometryRadii() const {
  std::vector<std::pair<std::size_t, double>> out;
  for (const auto& l : impl_->links) out.emplace_back(l.pose_index, l.radius);
  if (impl_->attached) out.emplace_back(impl_->chain.link_names().size() - 1, impl_->attached_radius);
  return out;
}

std::vector<std::string> CollisionWorld::link_names() const {
  std::vector<std::string> out;
  for (const auto& l : impl_->links) out.push_back(l.name);
  return out;
}

const KinematicChain& CollisionWorld::chain() const { return impl_->chain; }
const Eigen::Isometry3d& CollisionWorld::X_WB() const { return impl_->X_WB; }
bool CollisionWorld::holding() const { return impl_->attached.has_value(); }

}  // namespace binpick::planning
