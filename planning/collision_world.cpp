#include "binpick/planning/collision_world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <map>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include "binpick/module/spec/error.h"
#include "binpick/geometry/errors.h"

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

// The object's world AABB as the box around its rotated local AABB. FCL's computeAABB takes the
// box around the local AABB's bounding sphere for any rotated object, up to sqrt(3) times wider
// per axis for a long link, which lets most link and part pairs through to the narrow phase.
void ComputeTightAABB(fcl::CollisionObjectd& object) {
  const fcl::AABBd& local = object.collisionGeometry()->aabb_local;
  const fcl::Transform3d& T = object.getTransform();
  const Eigen::Vector3d center = T * local.center();
  const Eigen::Vector3d half = T.linear().cwiseAbs() * (0.5 * (local.max_ - local.min_));
  auto& box = const_cast<fcl::AABBd&>(object.getAABB());  // FCL keeps it as a mutable cache.
  box.min_ = center - half;
  box.max_ = center + half;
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
    std::vector<Geometry> self_shapes;  // The same grown by self_padding_m, for link-to-link checks.
    double radius = 0;  // Farthest geometry point from the link origin.
  };
  std::vector<LinkGeometry> links;
  struct Fixed {
    std::string name;
    std::unique_ptr<fcl::CollisionObjectd> object;
    bool enabled = true;
  };
  std::vector<Fixed> fixed;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> voxels;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> occupancy;
  std::optional<std::pair<Geometry, Eigen::Isometry3d>> attached;  // (geometry, X_TP)
  double attached_radius = 0;
  Eigen::AlignedBox3d attached_box;  // The padded part's bounds in its own frame.
  // The held part's grown geometries by mesh and padding (a pick attaches one part at two or
  // three paddings, and building a BVH over a T-LESS part takes milliseconds): the last few.
  struct PartGeometry {
    geometry::TriangleMesh mesh;
    double padding = 0;
    Geometry geometry;
    Eigen::AlignedBox3d box;
    std::vector<Eigen::Vector3d> vertices;  // Grown, part frame.
  };
  std::vector<PartGeometry> part_cache;
  struct ToolShape {
    std::string name;
    Geometry geometry;
    Eigen::Isometry3d X_TB;
  };
  std::vector<ToolShape> tool;
  std::vector<ToolBox> tool_boxes;  // As given.
  double tool_radius = 0;
  std::set<std::pair<std::string, std::string>> allowed;

  [[nodiscard]] bool Allowed(const std::string& a, const std::string& b) const { return allowed.count(Key(a, b)) != 0; }
  // Changes with every change of the allowed pairs or the fixed objects: the pair tables below
  // are rebuilt on the next query after one (looking pairs up by name cost two thirds of a query).
  std::uint64_t version = 0;
  mutable std::uint64_t tables_version = ~std::uint64_t{0};
  // Per posed object i, the enabled fixed objects it is checked against, with their world boxes
  // side by side (the box tests of a query, ~400 of them, were half its time chasing pointers).
  struct FixedRef {
    fcl::AABBd box;
    std::size_t f = 0;
  };
  mutable std::vector<std::vector<FixedRef>> fixed_to_check;
  mutable std::vector<char> check_self;   // [i * posed.size() + j]: the pair is checked.
  void UpdateTables() const {
    if (tables_version == version && fixed_to_check.size() == posed.size() && check_self.size() == posed.size() * posed.size()) {
      return;
    }
    fixed_to_check.assign(posed.size(), {});
    check_self.assign(posed.size() * posed.size(), 0);
    for (std::size_t i = 0; i < posed.size(); ++i) {
      for (std::size_t f = 0; f < fixed.size(); ++f) {
        if (fixed[f].enabled && !Allowed(posed[i].name, fixed[f].name)) fixed_to_check[i].push_back({fixed[f].object->getAABB(), f});
      }
      for (std::size_t j = 0; j < posed.size(); ++j) {
        check_self[i * posed.size() + j] = posed[i].name != posed[j].name && !Allowed(posed[i].name, posed[j].name);
      }
    }
    tables_version = version;
  }

  // The robot's (and the held part's) collision objects at q, in the world.
  struct Posed {
    std::string name;
    std::unique_ptr<fcl::CollisionObjectd> object;
    std::unique_ptr<fcl::CollisionObjectd> self;  // Links' self-check geometry (null: object).
    [[nodiscard]] const fcl::CollisionObjectd& Self() const { return self ? *self : *object; }
  };
  // The objects are made once (an fcl::CollisionObject recomputes its geometry's local box
  // over every vertex when constructed: that was a third of a planning run) and moved per query.
  // Cleared whenever the tool or the held part changes. Order: link shapes, tool, held part.
  mutable std::vector<Posed> posed;
  const std::vector<Posed>& Pose(const Eigen::VectorXd& q) const {
    const std::vector<Eigen::Isometry3d> poses = chain.LinkPoses(q);
    if (posed.empty()) {
      for (const LinkGeometry& link : links) {
        for (std::size_t s = 0; s < link.shapes.size(); ++s) {
          posed.push_back({link.name, std::make_unique<fcl::CollisionObjectd>(link.shapes[s].first),
                           link.self_shapes[s] != link.shapes[s].first
                               ? std::make_unique<fcl::CollisionObjectd>(link.self_shapes[s])
                               : nullptr});
        }
      }
      for (const ToolShape& t : tool) posed.push_back({t.name, std::make_unique<fcl::CollisionObjectd>(t.geometry), nullptr});
      if (attached) posed.push_back({"attached_part", std::make_unique<fcl::CollisionObjectd>(attached->first), nullptr});
    }
    std::size_t k = 0;
    for (const LinkGeometry& link : links) {
      for (const auto& [geometry, X_LG] : link.shapes) {
        const fcl::Transform3d T = ToFcl(X_WB * poses[link.pose_index] * X_LG);
        posed[k].object->setTransform(T);
        ComputeTightAABB(*posed[k].object);
        if (posed[k].self) {
          posed[k].self->setTransform(T);
          ComputeTightAABB(*posed[k].self);
        }
        ++k;
      }
    }
    const Eigen::Isometry3d X_WT = X_WB * poses.back();
    for (const ToolShape& t : tool) {
      posed[k].object->setTransform(ToFcl(X_WT * t.X_TB));
      ComputeTightAABB(*posed[k++].object);
    }
    if (attached) {
      posed[k].object->setTransform(ToFcl(X_WT * attached->second));
      ComputeTightAABB(*posed[k].object);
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
  if (!(std::isfinite(options.tool_padding_m) && options.tool_padding_m >= 0)) {
    throw spec::SpecError("tool_padding_m", "must be finite and >= 0");
  }
  if (!(std::isfinite(options.self_padding_m) && options.self_padding_m >= 0)) {
    throw spec::SpecError("self_padding_m", "must be finite and >= 0");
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
      // The shape grown by `pad`; its farthest point from the link's origin into g.radius.
      const auto make = [&s, &g](double grow) -> Geometry {
        switch (s.kind) {
          case CollisionShape::Kind::kMesh: {
            geometry::TriangleMesh mesh = geometry::LoadMesh(s.mesh_path, geometry::LengthUnit::kMetre);
            for (auto& v : mesh.vertices) v = v.cwiseProduct(s.mesh_scale);
            mesh = Inflated(mesh, grow);
            for (const auto& v : mesh.vertices) g.radius = std::max(g.radius, (s.X_LG * v).norm());
            return MeshGeometry(mesh);
          }
          case CollisionShape::Kind::kBox:
            g.radius = std::max(g.radius, s.X_LG.translation().norm() + (0.5 * s.size + Eigen::Vector3d::Constant(grow)).norm());
            return std::make_shared<fcl::Boxd>(s.size.x() + 2 * grow, s.size.y() + 2 * grow, s.size.z() + 2 * grow);
          case CollisionShape::Kind::kSphere:
            g.radius = std::max(g.radius, s.X_LG.translation().norm() + s.size.x() + grow);
            return std::make_shared<fcl::Sphered>(s.size.x() + grow);
          case CollisionShape::Kind::kCylinder:
            g.radius = std::max(g.radius, s.X_LG.translation().norm() + std::hypot(s.size.x() + grow, 0.5 * s.size.y() + grow));
            return std::make_shared<fcl::Cylinderd>(s.size.x() + grow, s.size.y() + 2 * grow);
        }
        return nullptr;
      };
      const Geometry geometry = make(pad);
      g.shapes.emplace_back(geometry, s.X_LG);
      g.self_shapes.push_back(options.self_padding_m == pad ? geometry : make(options.self_padding_m));
    }
    impl_->links.push_back(std::move(g));
  }
  // Neighbours along the chain may touch; so may links that touch when the arm is at zero (they
  // are built that way: padding makes some wrist links overlap there).
  for (std::size_t i = 0; i + 1 < impl_->links.size(); ++i) Allow(impl_->links[i].name, impl_->links[i + 1].name);
  const auto& posed = impl_->Pose(Eigen::VectorXd::Zero(chain.dof()));
  for (std::size_t i = 0; i < posed.size(); ++i) {
    for (std::size_t j = i + 1; j < posed.size(); ++j) {
      if (posed[i].name != posed[j].name && Touch(posed[i].Self(), posed[j].Self())) Allow(posed[i].name, posed[j].name);
    }
  }
  impl_->posed.clear();
  ++impl_->version;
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
  ComputeTightAABB(*object);
  impl_->fixed.push_back({name, std::move(object)});
  ++impl_->version;
}

void CollisionWorld::AddMesh(const std::string& name, const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO) {
  if (mesh.triangles.empty()) throw spec::SpecError(name, "the mesh is empty");
  if (!X_WO.matrix().allFinite()) throw spec::SpecError(name, "pose is not finite");
  for (const auto& f : impl_->fixed) {
    if (f.name == name) throw spec::SpecError(name, "an object of this name is already in the world");
  }
  auto object = std::make_unique<fcl::CollisionObjectd>(MeshGeometry(mesh), ToFcl(X_WO));
  ComputeTightAABB(*object);
  impl_->fixed.push_back({name, std::move(object)});
  ++impl_->version;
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
    ComputeTightAABB(*objects.back());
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

void CollisionWorld::SetAttachedPart(const std::optional<std::pair<geometry::TriangleMesh, Eigen::Isometry3d>>& part,
                                     double padding_m) {
  if (!part) {
    impl_->attached.reset();
    impl_->posed.clear();
    ++impl_->version;
    return;
  }
  if (part->first.triangles.empty()) throw spec::SpecError("attached_part", "the mesh is empty");
  const auto finite = [](const Eigen::Vector3d& v) { return v.allFinite(); };
  if (!std::all_of(part->first.vertices.begin(), part->first.vertices.end(), finite)) {
    throw spec::SpecError("attached_part", "the mesh has non-finite vertices");
  }
  if (!part->second.matrix().allFinite()) throw spec::SpecError("attached_part", "X_TP is not finite");
  if (std::isnan(padding_m) || std::isinf(padding_m)) throw spec::SpecError("attached_part", "padding must be finite");
  const double padding = padding_m < 0 ? impl_->options.part_padding_m : padding_m;
  auto& cache = impl_->part_cache;
  auto it = std::find_if(cache.begin(), cache.end(), [&](const Impl::PartGeometry& g) {
    return g.padding == padding && g.mesh.vertices == part->first.vertices && g.mesh.triangles == part->first.triangles;
  });
  if (it == cache.end()) {
    Impl::PartGeometry g;
    g.mesh = part->first;
    g.padding = padding;
    const geometry::TriangleMesh inflated = Inflated(part->first, padding);
    g.geometry = MeshGeometry(inflated);
    g.box.setEmpty();
    for (const auto& v : inflated.vertices) g.box.extend(v);
    g.vertices = inflated.vertices;
    if (cache.size() >= 4) cache.erase(cache.begin());
    cache.push_back(std::move(g));
    it = std::prev(cache.end());
  }
  impl_->attached_radius = 0;
  for (const auto& v : it->vertices) impl_->attached_radius = std::max(impl_->attached_radius, (part->second * v).norm());
  impl_->attached_box = it->box;
  impl_->attached.emplace(it->geometry, part->second);
  impl_->posed.clear();  // Rebuilt with the new part's geometry.
  ++impl_->version;
  // The part sits in the hand: it may touch the last link and the tool.
  if (!impl_->links.empty()) Allow("attached_part", impl_->links.back().name);
  for (const auto& t : impl_->tool) Allow("attached_part", t.name);
}

void CollisionWorld::SetTool(const std::vector<ToolBox>& boxes) {
  const double pad = impl_->options.tool_padding_m;
  std::vector<Impl::ToolShape> tool;
  double radius = 0;
  std::set<std::string> names;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const ToolBox& b = boxes[i];
    const std::string where = "tool[" + std::to_string(i) + "]";
    if (b.name.empty() || b.name == "attached_part" || b.name == "occupancy") {
      throw spec::SpecError(where + ".name", "needs a name of its own (not empty, \"attached_part\" or \"occupancy\")");
    }
    if (!names.insert(b.name).second) throw spec::SpecError(where + ".name", "\"" + b.name + "\" is used twice");
    for (const auto& l : impl_->links) {
      if (l.name == b.name) throw spec::SpecError(where + ".name", "\"" + b.name + "\" is a link's name");
    }
    for (const auto& f : impl_->fixed) {
      if (f.name == b.name) throw spec::SpecError(where + ".name", "\"" + b.name + "\" is an object's name");
    }
    if (!(b.size.allFinite() && b.size.minCoeff() > 0)) throw spec::SpecError(where + ".size", "a box needs three positive edges");
    if (!b.X_TB.matrix().allFinite()) throw spec::SpecError(where + ".X_TB", "pose is not finite");
    const Eigen::Vector3d size = b.size + Eigen::Vector3d::Constant(2 * pad);
    tool.push_back({b.name, std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z()), b.X_TB});
    radius = std::max(radius, b.X_TB.translation().norm() + 0.5 * size.norm());
  }
  for (const auto& t : impl_->tool) {  // The old tool's allowances go with it.
    ++impl_->version;
    for (auto it = impl_->allowed.begin(); it != impl_->allowed.end();) {
      it = (it->first == t.name || it->second == t.name) ? impl_->allowed.erase(it) : std::next(it);
    }
  }
  impl_->tool = std::move(tool);
  impl_->tool_boxes = boxes;
  impl_->tool_radius = radius;
  impl_->posed.clear();
  ++impl_->version;
  for (std::size_t i = 0; i < impl_->tool.size(); ++i) {
    if (!impl_->links.empty()) Allow(impl_->tool[i].name, impl_->links.back().name);
    if (impl_->attached) Allow(impl_->tool[i].name, "attached_part");
    for (std::size_t j = 0; j < i; ++j) Allow(impl_->tool[i].name, impl_->tool[j].name);
  }
}

void CollisionWorld::SetEnabled(const std::string& object, bool enabled) {
  for (auto& f : impl_->fixed) {
    if (f.name == object) {
      if (f.enabled != enabled) ++impl_->version;
      f.enabled = enabled;
      return;
    }
  }
  throw spec::SpecError(object, "no fixed object of this name in the world");
}

std::vector<std::string> CollisionWorld::TouchingObjects(const Eigen::VectorXd& q, const std::string& what) const {
  std::vector<std::string> out;
  for (const auto& [name, object, self] : impl_->Pose(q)) {
    (void)self;
    if (name != what) continue;
    for (const auto& f : impl_->fixed) {
      if (f.enabled && Touch(*object, *f.object) && std::find(out.begin(), out.end(), f.name) == out.end()) out.push_back(f.name);
    }
  }
  return out;
}

void CollisionWorld::Allow(const std::string& a, const std::string& b) {
  impl_->allowed.insert(Key(a, b));
  ++impl_->version;
}
void CollisionWorld::Forbid(const std::string& a, const std::string& b) {
  impl_->allowed.erase(Key(a, b));
  ++impl_->version;
}
bool CollisionWorld::Allowed(const std::string& a, const std::string& b) const { return impl_->Allowed(a, b); }

bool CollisionWorld::InCollision(const Eigen::VectorXd& q, Contact* contact) const {
  const auto& posed = impl_->Pose(q);
  impl_->UpdateTables();
  auto report = [contact](const std::string& a, const std::string& b) {
    if (contact != nullptr) *contact = {a, b};
    return true;
  };
  for (std::size_t i = 0; i < posed.size(); ++i) {
    const std::string& name = posed[i].name;
    const auto& object = posed[i].object;
    const fcl::AABBd& box = object->getAABB();
    for (const auto& ref : impl_->fixed_to_check[i]) {
      if (box.overlap(ref.box) && Touch(*object, *impl_->fixed[ref.f].object)) return report(name, impl_->fixed[ref.f].name);
    }
    if (!impl_->voxels.empty() && !impl_->Allowed(name, "occupancy") && TouchesAny(*object, *impl_->occupancy)) {
      return report(name, "occupancy");
    }
    for (std::size_t j = i + 1; j < posed.size(); ++j) {
      if (impl_->check_self[i * posed.size() + j] && Touch(posed[i].Self(), posed[j].Self())) return report(name, posed[j].name);
    }
  }
  return false;
}

double CollisionWorld::Clearance(const Eigen::VectorXd& q, double cap) const {
  const auto& posed = impl_->Pose(q);
  double best = cap;
  for (const auto& [name, object, self] : posed) {
    (void)self;
    for (const auto& f : impl_->fixed) {
      if (f.enabled && !impl_->Allowed(name, f.name)) best = std::min(best, Distance(*object, *f.object, best));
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
  if (!impl_->tool.empty()) out.emplace_back(impl_->chain.link_names().size() - 1, impl_->tool_radius);
  if (impl_->attached) out.emplace_back(impl_->chain.link_names().size() - 1, impl_->attached_radius);
  return out;
}

const std::vector<ToolBox>& CollisionWorld::tool() const { return impl_->tool_boxes; }

std::vector<Eigen::Vector3d> CollisionWorld::TipPoints() const {
  std::vector<Eigen::Vector3d> out = {Eigen::Vector3d::Zero()};
  const double pad = impl_->options.tool_padding_m;
  for (const ToolBox& b : impl_->tool_boxes) {
    const Eigen::Vector3d half = 0.5 * b.size + Eigen::Vector3d::Constant(pad);
    for (int c = 0; c < 8; ++c) {
      out.push_back(b.X_TB * Eigen::Vector3d(c & 1 ? half.x() : -half.x(), c & 2 ? half.y() : -half.y(), c & 4 ? half.z() : -half.z()));
    }
  }
  if (impl_->attached) {
    for (int c = 0; c < 8; ++c) out.push_back(impl_->attached->second * impl_->attached_box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  }
  return out;
}

bool CollisionWorld::HasObject(const std::string& name) const {
  return std::any_of(impl_->fixed.begin(), impl_->fixed.end(), [&](const Impl::Fixed& f) { return f.name == name; });
}

std::optional<Eigen::AlignedBox3d> CollisionWorld::ObjectBox(const std::string& name) const {
  for (const auto& f : impl_->fixed) {
    if (f.name != name) continue;
    if (f.object->collisionGeometry()->getNodeType() != fcl::GEOM_BOX) return std::nullopt;
    return Eigen::AlignedBox3d(f.object->getAABB().min_, f.object->getAABB().max_);
  }
  return std::nullopt;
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
