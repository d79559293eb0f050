#include "binpick/datasets/scenes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <random>
#include <tuple>

#include <btBulletDynamicsCommon.h>
#include <HACD/hacdHACD.h>

#include "binpick/datasets/internal/embree.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/iso_surface.h"

namespace binpick::datasets {

using geometry::GeometryError;
using geometry::TriangleMesh;

namespace {

// Bullet is tuned for objects of decimetres to metres; parts of a few centimetres simulate more
// stably one unit = 1 dm. Everything crossing into Bullet is scaled by this.
constexpr double kScale = 10.0;
constexpr double kDensity_kgpm3 = 1200.0;  // A filled plastic.

btVector3 ToBt(const Eigen::Vector3d& v) {
  return btVector3(static_cast<btScalar>(v.x() * kScale), static_cast<btScalar>(v.y() * kScale),
                   static_cast<btScalar>(v.z() * kScale));
}

Eigen::Isometry3d FromBt(const btTransform& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const btQuaternion q = t.getRotation();
  X.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(t.getOrigin().x(), t.getOrigin().y(), t.getOrigin().z()) / kScale;
  return X;
}

btTransform ToBt(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  btTransform t;
  t.setRotation(btQuaternion(static_cast<btScalar>(q.x()), static_cast<btScalar>(q.y()),
                             static_cast<btScalar>(q.z()), static_cast<btScalar>(q.w())));
  t.setOrigin(ToBt(Eigen::Vector3d(X.translation())));
  return t;
}

// Vertex clustering: vertices in the same cell of a `cell`-sized grid merge into their mean.
TriangleMesh Cluster(const TriangleMesh& mesh, double cell) {
  std::map<std::tuple<long, long, long>, int> cell_index;
  std::vector<Eigen::Vector3d> sums;
  std::vector<int> counts;
  std::vector<int> remap(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    const auto key = std::make_tuple(std::lround(std::floor(v.x() / cell)),
                                     std::lround(std::floor(v.y() / cell)),
                                     std::lround(std::floor(v.z() / cell)));
    const auto [it, inserted] = cell_index.emplace(key, static_cast<int>(sums.size()));
    if (inserted) {
      sums.push_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    sums[it->second] += v;
    ++counts[it->second];
    remap[i] = it->second;
  }
  TriangleMesh out;
  for (std::size_t i = 0; i < sums.size(); ++i) out.vertices.push_back(sums[i] / counts[i]);
  std::map<std::tuple<int, int, int>, bool> seen;
  for (const auto& t : mesh.triangles) {
    const int a = remap[t[0]], b = remap[t[1]], c = remap[t[2]];
    if (a == b || b == c || a == c) continue;
    std::array<int, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    if (!seen.emplace(std::make_tuple(key[0], key[1], key[2]), true).second) continue;
    out.triangles.emplace_back(a, b, c);
  }
  return out;
}

// A Bullet world with a set of bodies; owns everything it allocates.
class World {
 public:
  World()
      : dispatcher_(&config_),
        world_(&dispatcher_, &broadphase_, &solver_, &config_) {
    world_.setGravity(btVector3(0, 0, static_cast<btScalar>(-9.81 * kScale)));
    world_.getSolverInfo().m_numIterations = 20;
  }
  ~World() {
    for (int i = world_.getNumCollisionObjects() - 1; i >= 0; --i) {
      btCollisionObject* object = world_.getCollisionObjectArray()[i];
      btRigidBody* body = btRigidBody::upcast(object);
      if (body != nullptr && body->getMotionState() != nullptr) delete body->getMotionState();
      world_.removeCollisionObject(object);
      delete object;
    }
  }
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  btRigidBody* AddBody(btCollisionShape* shape, double mass, const Eigen::Isometry3d& X_WO) {
    btVector3 inertia(0, 0, 0);
    const btScalar m = static_cast<btScalar>(mass);
    if (mass > 0) shape->calculateLocalInertia(m, inertia);
    auto* motion = new btDefaultMotionState(ToBt(X_WO));
    btRigidBody::btRigidBodyConstructionInfo info(m, motion, shape, inertia);
    info.m_friction = 0.5f;
    info.m_restitution = 0.0f;
    // Rolling and spinning resistance: without it near-cylindrical parts roll on for seconds,
    // where real plastic parts on a bin floor stop.
    info.m_rollingFriction = 0.005f;
    info.m_spinningFriction = 0.005f;
    info.m_linearDamping = 0.1f;
    info.m_angularDamping = 0.3f;
    auto* body = new btRigidBody(info);
    world_.addRigidBody(body);
    return body;
  }

  btBoxShape* Box(const Eigen::Vector3d& size_m) {
    auto shape = std::make_unique<btBoxShape>(ToBt(Eigen::Vector3d(size_m / 2)));
    shape->setMargin(static_cast<btScalar>(0.001 * kScale));
    boxes_.push_back(std::move(shape));
    return boxes_.back().get();
  }

  btCompoundShape* Part(const PartCollisionModel& model) {
    if (!part_) {
      part_ = std::make_unique<btCompoundShape>();
      for (const auto& hull : model.hulls) {
        auto piece = std::make_unique<btConvexHullShape>();
        for (const auto& p : hull) piece->addPoint(ToBt(p), false);
        piece->recalcLocalAabb();
        piece->setMargin(static_cast<btScalar>(model.margin_m * kScale));
        btTransform offset;  // The body's frame is at the centre of mass.
        offset.setIdentity();
        offset.setOrigin(ToBt(Eigen::Vector3d(-model.centre_of_mass_m)));
        part_->addChildShape(offset, piece.get());
        pieces_.push_back(std::move(piece));
      }
    }
    return part_.get();
  }

  void Step(double dt) { world_.stepSimulation(static_cast<btScalar>(dt), 1, static_cast<btScalar>(dt)); }

 private:
  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btSequentialImpulseConstraintSolver solver_;
  btDiscreteDynamicsWorld world_;
  std::vector<std::unique_ptr<btBoxShape>> boxes_;
  std::vector<std::unique_ptr<btConvexHullShape>> pieces_;
  std::unique_ptr<btCompoundShape> part_;
};

bool AtRest(const std::vector<btRigidBody*>& bodies, double linear, double angular) {
  for (const btRigidBody* b : bodies) {
    if (!b->isActive()) continue;  // Bullet put it to sleep: at rest.
    if (b->getLinearVelocity().length() / kScale > linear) return false;
    if (b->getAngularVelocity().length() > angular) return false;
  }
  return true;
}

// Steps until every body has been at rest for 0.25 s or time runs out.
// Poses are read back for the part frame, `com` (the centre of mass in it) from the body's.
void Settle(World& world, std::vector<btRigidBody*> bodies, double dt, double max_time,
            double linear, double angular, const Eigen::Vector3d& com, PileResult& result) {
  double rest_since = -1.0;
  bool calmed = false;
  for (double t = 0.0; t < max_time; t += dt) {
    if (!calmed && t > 2.0) {
      // After the drop, raise the damping: the heap's slow creep (a few mm/s from contact
      // jitter, which static friction would stop) then dies out in a second instead of never.
      for (btRigidBody* b : bodies) b->setDamping(0.6f, 0.9f);
      calmed = true;
    }
    world.Step(dt);
    ++result.steps;
    result.sim_time_s = t + dt;
    if (t < 0.1) continue;  // Let the drop begin.
    if (AtRest(bodies, linear, angular)) {
      if (rest_since < 0) rest_since = t;
      if (t - rest_since >= 0.25) {
        result.at_rest = true;
        break;
      }
    } else {
      rest_since = -1.0;
    }
  }
  for (const btRigidBody* b : bodies) {
    btTransform t;
    b->getMotionState()->getWorldTransform(t);
    result.X_WO.push_back(FromBt(t) * Eigen::Translation3d(-com));
  }
}

Eigen::Isometry3d RandomPose(std::mt19937_64& rng, const Eigen::Vector3d& p) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  X.translation() = p;
  return X;
}

}  // namespace

Eigen::AlignedBox3d BinSpec::Inner() const {
  const Eigen::Vector3d half(outer_size_m.x() / 2 - wall_m, outer_size_m.y() / 2 - wall_m, 0);
  return Eigen::AlignedBox3d(Eigen::Vector3d(-half.x(), -half.y(), floor_thickness_m),
                             Eigen::Vector3d(half.x(), half.y(), outer_size_m.z()));
}

namespace {

struct Klt {
  const char* name;
  double x, y, z;  // outer, m
};
constexpr Klt kKlts[] = {{"KLT 3147", 0.30, 0.20, 0.147}, {"KLT 3214", 0.30, 0.20, 0.213},
                         {"KLT 4147", 0.40, 0.30, 0.147}, {"KLT 4213", 0.40, 0.30, 0.213},
                         {"KLT 4280", 0.40, 0.30, 0.280}, {"KLT 6147", 0.60, 0.40, 0.147},
                         {"KLT 6280", 0.60, 0.40, 0.280}};

}  // namespace

BinSpec BinSpec::ForParts(const TriangleMesh& part, int parts) {
  const double need = 3.0 * part.BoundingBox().volume() * std::max(parts, 1);
  BinSpec best;
  double best_volume = std::numeric_limits<double>::infinity();
  for (const auto& klt : kKlts) {
    BinSpec b;
    b.outer_size_m = {klt.x, klt.y, klt.z};
    const double volume = b.Inner().volume();
    if (volume >= need && volume < best_volume) {
      best = b;
      best_volume = volume;
    }
  }
  if (!std::isfinite(best_volume)) {
    // More than the largest KLT holds: scale the largest up in its footprint.
    const double k = std::sqrt(need / (0.59 * 0.39 * 0.27));
    best.outer_size_m = {0.6 * k, 0.4 * k, 0.28};
  }
  return best;
}

std::string BinSpec::Name() const {
  for (const auto& klt : kKlts) {
    if ((outer_size_m - Eigen::Vector3d(klt.x, klt.y, klt.z)).norm() < 1e-9) return klt.name;
  }
  return "custom";
}

void BinSpec::Validate() const {
  if (!(outer_size_m.array() > 0).all() || !(wall_m > 0) || !(floor_thickness_m > 0) ||
      !(2 * wall_m < outer_size_m.x()) || !(2 * wall_m < outer_size_m.y()) ||
      !(floor_thickness_m < outer_size_m.z())) {
    throw GeometryError("bin: sizes must be positive and walls thinner than half the bin");
  }
}

TriangleMesh BoxMesh(const Eigen::Vector3d& size_m) {
  TriangleMesh mesh;
  const Eigen::Vector3d h = size_m / 2;
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                               (i & 4) ? h.z() : -h.z());
  }
  // Two outward, counter-clockwise triangles per face.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    mesh.triangles.emplace_back(f[0], f[1], f[2]);
    mesh.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return mesh;
}

std::vector<SceneObject> BinObjects(const BinSpec& bin, std::int32_t label) {
  bin.Validate();
  const Eigen::Vector3d s = bin.outer_size_m;
  const double w = bin.wall_m;
  std::vector<SceneObject> objects;
  const auto add = [&](const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
    SceneObject o;
    o.mesh = std::make_shared<TriangleMesh>(BoxMesh(size));
    o.X_WO.translation() = centre;
    o.label = label;
    objects.push_back(o);
  };
  add({s.x(), s.y(), bin.floor_thickness_m}, {0, 0, bin.floor_thickness_m / 2});
  add({w, s.y(), s.z()}, {-s.x() / 2 + w / 2, 0, s.z() / 2});
  add({w, s.y(), s.z()}, {s.x() / 2 - w / 2, 0, s.z() / 2});
  add({s.x() - 2 * w, w, s.z()}, {0, -s.y() / 2 + w / 2, s.z() / 2});
  add({s.x() - 2 * w, w, s.z()}, {0, s.y() / 2 - w / 2, s.z() / 2});
  return objects;
}

std::vector<SceneObject> PalletObjects(const Eigen::Vector2d& size_m, std::int32_t label) {
  SceneObject o;
  o.mesh = std::make_shared<TriangleMesh>(BoxMesh({size_m.x(), size_m.y(), 0.02}));
  o.X_WO.translation() = Eigen::Vector3d(0, 0, -0.01);
  o.label = label;
  return {o};
}

PartCollisionModel MakeCollisionModel(const TriangleMesh& part, double cluster_m) {
  if (part.triangles.empty()) throw GeometryError("collision model: the part mesh is empty");
  const double diameter = part.Diameter();
  if (cluster_m <= 0) cluster_m = diameter / 40.0;
  const TriangleMesh coarse = Cluster(part, cluster_m);
  PartCollisionModel model;
  model.margin_m = cluster_m / 2;
  model.mass_kg = std::max(1e-3, std::abs(geometry::SignedVolume(part)) * kDensity_kgpm3);
  std::vector<HACD::Vec3<HACD::Real>> points;
  std::vector<HACD::Vec3<long>> triangles;
  for (const auto& v : coarse.vertices) points.emplace_back(v.x(), v.y(), v.z());
  for (const auto& t : coarse.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetCompacityWeight(0.1);
  hacd.SetVolumeWeight(0.0);
  // Merge down to a fixed number of pieces: enough to keep the part's concavities (so parts
  // interlock), few enough for a 30-part pile to settle in seconds.
  hacd.SetNClusters(12);
  hacd.SetNVerticesPerCH(48);
  hacd.SetConcavity(1e9);
  hacd.SetAddExtraDistPoints(false);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(false);
  if (coarse.triangles.size() >= 4 && hacd.Compute()) {
    for (std::size_t c = 0; c < hacd.GetNClusters(); ++c) {
      std::vector<HACD::Vec3<HACD::Real>> hull_points(hacd.GetNPointsCH(c));
      std::vector<HACD::Vec3<long>> hull_triangles(hacd.GetNTrianglesCH(c));
      hacd.GetCH(c, hull_points.data(), hull_triangles.data());
      std::vector<Eigen::Vector3d> hull;
      for (const auto& p : hull_points) hull.emplace_back(p.X(), p.Y(), p.Z());
      if (hull.size() >= 4) model.hulls.push_back(std::move(hull));
    }
  }
  if (model.hulls.empty()) model.hulls.push_back(part.vertices);  // One convex hull.
  return model;
}

void PileOptions::Validate() const {
  if (parts < 1) throw GeometryError("pile: parts must be at least 1, got " + std::to_string(parts));
  if (!(max_sim_time_s > 0) || !(time_step_s > 0) || time_step_s > 0.02) {
    throw GeometryError("pile: need max_sim_time_s > 0 and 0 < time_step_s <= 0.02");
  }
}

PileResult SettlePile(const TriangleMesh& part, const PartCollisionModel& model,
                      const BinSpec& bin, const PileOptions& options) {
  bin.Validate();
  options.Validate();
  World world;
  // The physics bin has the rendered bin's inner faces but is 5 cm thick outward and downward,
  // so that parts dropped from half a metre cannot tunnel through a 5 mm wall in one step.
  {
    const Eigen::AlignedBox3d in = bin.Inner();
    constexpr double kThick = 0.05;
    const double height = in.max().z() + 0.3;  // Walls higher than the rim catch bounces.
    const auto add = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
      world.AddBody(world.Box(hi - lo), 0.0, Eigen::Isometry3d(Eigen::Translation3d((lo + hi) / 2)));
    };
    const Eigen::Vector3d lo = in.min(), hi = in.max();
    add({lo.x() - kThick, lo.y() - kThick, lo.z() - kThick}, {hi.x() + kThick, hi.y() + kThick, lo.z()});
    add({lo.x() - kThick, lo.y() - kThick, lo.z()}, {lo.x(), hi.y() + kThick, height});
    add({hi.x(), lo.y() - kThick, lo.z()}, {hi.x() + kThick, hi.y() + kThick, height});
    add({lo.x(), lo.y() - kThick, lo.z()}, {hi.x(), lo.y(), height});
    add({lo.x(), hi.y(), lo.z()}, {hi.x(), hi.y() + kThick, height});
  }
  std::mt19937_64 rng(options.seed);
  const double d = part.Diameter();
  const Eigen::AlignedBox3d inner = bin.Inner();
  // Drop in layers a part diameter apart, each part at a random place over the floor at least a
  // diameter from the others of its layer, so the parts start apart and rain down over the
  // whole bin as when a bin is filled from a chute moving over it.
  const double margin = 0.5 * d;
  std::uniform_real_distribution<double> ux(inner.min().x() + margin, inner.max().x() - margin);
  std::uniform_real_distribution<double> uy(inner.min().y() + margin, inner.max().y() - margin);
  std::vector<btRigidBody*> bodies;
  btCompoundShape* shape = world.Part(model);
  std::vector<Eigen::Vector2d> layer_xy;
  int layer = 0;
  for (int i = 0; i < options.parts; ++i) {
    Eigen::Vector2d xy;
    bool placed = false;
    for (int attempt = 0; attempt < 100 && !placed; ++attempt) {
      xy = inner.sizes().x() > 2 * margin && inner.sizes().y() > 2 * margin
               ? Eigen::Vector2d(ux(rng), uy(rng))
               : Eigen::Vector2d(inner.center().x(), inner.center().y());
      placed = std::all_of(layer_xy.begin(), layer_xy.end(),
                           [&](const Eigen::Vector2d& q) { return (q - xy).norm() >= d; });
    }
    if (!placed) {  // This layer is full: start the next one.
      ++layer;
      layer_xy.clear();
    }
    layer_xy.push_back(xy);
    const double z = inner.max().z() + d * (0.6 + 1.05 * layer);
    btRigidBody* body = world.AddBody(shape, model.mass_kg, RandomPose(rng, {xy.x(), xy.y(), z}) * Eigen::Translation3d(model.centre_of_mass_m));
    body->setCcdMotionThreshold(static_cast<btScalar>(0.1 * d * kScale));
    body->setCcdSweptSphereRadius(static_cast<btScalar>(0.2 * d * kScale));
    bodies.push_back(body);
  }
  PileResult result;
  Settle(world, bodies, options.time_step_s, options.max_sim_time_s, options.rest_linear_mps,
         options.rest_angular_rps, model.centre_of_mass_m, result);
  return result;
}

PileResult SettleParts(const TriangleMesh& part, const PartCollisionModel& model, const std::vector<StaticBox>& boxes,
                       const std::vector<Eigen::Isometry3d>& X_WO_start, const PileOptions& options) {
  if (!(options.max_sim_time_s > 0) || !(options.time_step_s > 0) || options.time_step_s > 0.02) {
    throw GeometryError("settle: need max_sim_time_s > 0 and 0 < time_step_s <= 0.02");
  }
  PileResult result;
  if (X_WO_start.empty()) {
    result.at_rest = true;
    return result;
  }
  World world;
  for (const StaticBox& b : boxes) {
    if (!(b.size.array() > 0).all() || !b.size.allFinite()) throw GeometryError("settle: a fixed box needs a finite, positive size");
    world.AddBody(world.Box(b.size), 0.0, b.X_WB);
  }
  btCompoundShape* shape = world.Part(model);
  const double d = part.Diameter();
  std::vector<btRigidBody*> bodies;
  for (const auto& X : X_WO_start) {
    if (!X.matrix().allFinite()) throw GeometryError("settle: a part's start pose is not finite");
    btRigidBody* body = world.AddBody(shape, model.mass_kg, X * Eigen::Translation3d(model.centre_of_mass_m));
    body->setCcdMotionThreshold(static_cast<btScalar>(0.1 * d * kScale));
    body->setCcdSweptSphereRadius(static_cast<btScalar>(0.2 * d * kScale));
    bodies.push_back(body);
  }
  Settle(world, bodies, options.time_step_s, options.max_sim_time_s, options.rest_linear_mps, options.rest_angular_rps,
         model.centre_of_mass_m, result);
  return result;
}

PileResult MakePallet(const TriangleMesh& part, const PartCollisionModel& model,
                      const PalletOptions& options) {
  if (options.rows < 1 || options.cols < 1) throw GeometryError("pallet: rows and cols must be >= 1");
  // The most stable resting pose: of six drops onto a plane, the one that ends lowest.
  std::mt19937_64 rng(options.seed);
  Eigen::Isometry3d rest = Eigen::Isometry3d::Identity();
  double lowest = std::numeric_limits<double>::infinity();
  for (int drop = 0; drop < 6; ++drop) {
    World world;
    world.AddBody(world.Box({1.0, 1.0, 0.02}), 0.0, Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.01)));
    btRigidBody* body = world.AddBody(world.Part(model), model.mass_kg,
                                      RandomPose(rng, {0, 0, part.Diameter()}) * Eigen::Translation3d(model.centre_of_mass_m));
    PileResult one;
    Settle(world, {body}, 1.0 / 240.0, 4.0, 0.002, 0.05, model.centre_of_mass_m, one);
    if (one.X_WO[0].translation().z() < lowest) {
      lowest = one.X_WO[0].translation().z();
      rest = one.X_WO[0];
    }
  }
  rest.translation().x() = 0;
  rest.translation().y() = 0;
  // Footprint of the resting part, for the grid pitch.
  const Eigen::Vector3d extent = part.Transformed(rest).BoundingBox().sizes();
  const double pitch_x = extent.x() + options.clearance_m;
  const double pitch_y = extent.y() + options.clearance_m;
  std::uniform_real_distribution<double> dp(-options.position_noise_m, options.position_noise_m);
  std::uniform_real_distribution<double> dyaw(-options.yaw_noise_deg, options.yaw_noise_deg);
  PileResult result;
  for (int r = 0; r < options.rows; ++r) {
    for (int c = 0; c < options.cols; ++c) {
      Eigen::Isometry3d X = rest;
      X.linear() = Eigen::AngleAxisd(dyaw(rng) * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * rest.linear();
      X.translation().x() = (c - (options.cols - 1) / 2.0) * pitch_x + dp(rng);
      X.translation().y() = (r - (options.rows - 1) / 2.0) * pitch_y + dp(rng);
      // Stand exactly on z = 0.
      X.translation().z() -= part.Transformed(X).BoundingBox().min().z();
      result.X_WO.push_back(X);
    }
  }
  result.at_rest = true;
  return result;
}

double MeanLayerCount(const TriangleMesh& part, const std::vector<Eigen::Isometry3d>& X_WO,
                      double cell_m) {
  const geometry::PointCloud surface = geometry::SampleSurface(part, 4000, 99);
  std::map<std::pair<long, long>, int> cover;
  for (const auto& X : X_WO) {
    std::set<std::pair<long, long>> cells;
    for (const auto& p : surface.points) {
      const Eigen::Vector3d q = X * p.cast<double>();
      cells.emplace(std::lround(std::floor(q.x() / cell_m)), std::lround(std::floor(q.y() / cell_m)));
    }
    for (const auto& c : cells) ++cover[c];
  }
  if (cover.empty()) return 0.0;
  double sum = 0;
  for (const auto& [cell, count] : cover) sum += count;
  return sum / static_cast<double>(cover.size());
}

double MaxInterpenetration(const TriangleMesh& part, const std::vector<Eigen::Isometry3d>& X_WO,
                           std::size_t samples) {
  if (X_WO.size() < 2) return 0.0;
  SceneObject alone;
  alone.mesh = std::make_shared<TriangleMesh>(part);
  RTCScene scene = internal::BuildEmbreeScene({alone}, {0});
  const geometry::PointCloud surface = geometry::SampleSurface(part, samples, 12345);
  const Eigen::AlignedBox3d box = part.BoundingBox();
  std::vector<Eigen::AlignedBox3d> world_boxes;
  for (const auto& X : X_WO) {
    Eigen::AlignedBox3d b;
    for (int c = 0; c < 8; ++c) b.extend(X * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
    world_boxes.push_back(b);
  }
  const Eigen::Vector3d directions[6] = {Eigen::Vector3d::UnitX(),  -Eigen::Vector3d::UnitX(),
                                         Eigen::Vector3d::UnitY(),  -Eigen::Vector3d::UnitY(),
                                         Eigen::Vector3d::UnitZ(),  -Eigen::Vector3d::UnitZ()};
  double worst = 0.0;
  for (std::size_t a = 0; a < X_WO.size(); ++a) {
    for (std::size_t b = 0; b < X_WO.size(); ++b) {
      if (a == b || !world_boxes[a].intersects(world_boxes[b])) continue;
      const Eigen::Isometry3d X_BA = X_WO[b].inverse() * X_WO[a];
      for (const auto& p_A : surface.points) {
        const Eigen::Vector3d p = X_BA * p_A.cast<double>();
        if (!box.contains(p)) continue;
        int inside_votes = 0;
        double nearest = std::numeric_limits<double>::infinity();
        for (const auto& dir : directions) {
          int crossings = 0;
          float tnear = 0.0f;
          for (int guard = 0; guard < 64; ++guard) {
            RTCRayHit rh;
            rh.ray.org_x = static_cast<float>(p.x());
            rh.ray.org_y = static_cast<float>(p.y());
            rh.ray.org_z = static_cast<float>(p.z());
            rh.ray.dir_x = static_cast<float>(dir.x());
            rh.ray.dir_y = static_cast<float>(dir.y());
            rh.ray.dir_z = static_cast<float>(dir.z());
            rh.ray.tnear = tnear;
            rh.ray.tfar = std::numeric_limits<float>::infinity();
            rh.ray.mask = 0xFFFFFFFFu;
            rh.ray.flags = 0;
            rh.ray.time = 0.0f;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            rtcIntersect1(scene, &context, &rh);
            if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
            if (crossings == 0) nearest = std::min<double>(nearest, rh.ray.tfar);
            ++crossings;
            tnear = rh.ray.tfar + 1e-6f;
          }
          inside_votes += crossings % 2;
        }
        if (inside_votes >= 4) worst = std::max(worst, nearest);
      }
    }
  }
  rtcReleaseScene(scene);
  return worst;
}

}  // namespace binpick::datasets
