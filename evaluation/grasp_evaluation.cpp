#include "binpick/evaluation/grasp_evaluation.h"

#include <cmath>
#include <map>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include "binpick/grasp/grasp_generation.h"
#include "binpick/module/spec/error.h"
#include "binpick/geometry/errors.h"

namespace binpick::evaluation {
namespace {

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

}  // namespace

struct GraspEvaluator::Impl {
  std::vector<datasets::SceneObject> objects;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> colliders;

  [[nodiscard]] bool BoxTouches(const grasp::GripperBox& box, std::size_t object) const {
    auto shape = std::make_shared<fcl::Boxd>(box.size.x(), box.size.y(), box.size.z());
    fcl::Transform3d T = fcl::Transform3d::Identity();
    T.linear() = box.X_AB.linear();
    T.translation() = box.X_AB.translation();
    const fcl::CollisionObjectd other(shape, T);
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    fcl::collide(colliders[object].get(), &other, request, result);
    return result.isCollision();
  }
  // The first object (other than `skip`, if any) a box touches, or -1.
  [[nodiscard]] long FirstTouched(const grasp::GripperBox& box, long skip) const {
    for (std::size_t i = 0; i < objects.size(); ++i) {
      if (static_cast<long>(i) != skip && BoxTouches(box, i)) return static_cast<long>(i);
    }
    return -1;
  }
  // "the target", "the scenery (object 31)", "another part (object 3)".
  [[nodiscard]] std::string Name(long object, std::size_t target) const {
    if (object == static_cast<long>(target)) return "the target";
    const bool scenery = objects[static_cast<std::size_t>(object)].label < 0;
    return std::string(scenery ? "the scenery" : "another part") + " (object " + std::to_string(object) + ")";
  }
  void CheckTarget(std::size_t target) const {
    if (target >= objects.size()) {
      throw spec::SpecError("target", "object " + std::to_string(target) + " of " + std::to_string(objects.size()));
    }
  }
};

GraspEvaluator::GraspEvaluator(const std::vector<datasets::SceneObject>& objects) : impl_(std::make_unique<Impl>()) {
  std::map<const geometry::TriangleMesh*, std::shared_ptr<Bvh>> bvhs;
  for (const datasets::SceneObject& o : objects) {
    if (!o.mesh) throw geometry::GeometryError("grasp evaluation: an object has no mesh");
    auto& bvh = bvhs[o.mesh.get()];
    if (!bvh) {
      bvh = std::make_shared<Bvh>();
      std::vector<fcl::Vector3d> vertices(o.mesh->vertices.begin(), o.mesh->vertices.end());
      std::vector<fcl::Triangle> triangles;
      for (const auto& t : o.mesh->triangles) {
        triangles.emplace_back(static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2]));
      }
      bvh->beginModel();
      bvh->addSubModel(vertices, triangles);
      bvh->endModel();
    }
    fcl::Transform3d T = fcl::Transform3d::Identity();
    T.linear() = o.X_WO.linear();
    T.translation() = o.X_WO.translation();
    impl_->colliders.push_back(std::make_unique<fcl::CollisionObjectd>(bvh, T));
  }
  impl_->objects = objects;
}

GraspEvaluator::~GraspEvaluator() = default;

GraspOutcome GraspEvaluator::Parallel(std::size_t target, const Eigen::Isometry3d& X_WG, double opening,
                                      const grasp::ParallelGripper& g, double friction, double pre_grasp_m) const {
  impl_->CheckTarget(target);
  g.Validate();
  const datasets::SceneObject& part = impl_->objects[target];
  const Eigen::Isometry3d X_OW = part.X_WO.inverse();
  const Eigen::Vector3d z = X_WG.linear().col(2);
  // The fingers close on the true part: both touch it, inside the friction cones.
  const Eigen::Isometry3d X_OG = X_OW * X_WG;
  const auto contacts = grasp::ClosingContacts(*part.mesh, g, X_OG, opening);
  if (!contacts[0].touched || !contacts[1].touched) return {false, "no contact on the target"};
  if (!grasp::ContactsHold(contacts, X_OG, friction)) return {false, "outside the friction cone"};
  // The open gripper at the grasp and at the pre-grasp touches nothing; nothing but the target
  // lies where the fingers close.
  Eigen::Isometry3d X_pre = X_WG;
  X_pre.translation() -= pre_grasp_m * z;
  for (const Eigen::Isometry3d& X : {X_WG, X_pre}) {
    const auto boxes = grasp::OpenGripperBoxes(g, X, opening, true);
    for (std::size_t b = 0; b < 3; ++b) {
      const long hit = impl_->FirstTouched(boxes[b], -1);
      if (hit >= 0) return {false, "the open gripper touches " + impl_->Name(hit, target)};
    }
    if (impl_->FirstTouched(boxes[3], static_cast<long>(target)) >= 0) {
      return {false, "another object where the fingers close"};
    }
  }
  return {true, ""};
}

GraspOutcome GraspEvaluator::Suction(std::size_t target, const Eigen::Isometry3d& X_WG,
                                     const grasp::SuctionGripper& g) const {
  impl_->CheckTarget(target);
  g.Validate();
  const datasets::SceneObject& part = impl_->objects[target];
  const Eigen::Isometry3d X_OW = part.X_WO.inverse();
  const Eigen::Vector3d x = X_WG.linear().col(0), y = X_WG.linear().col(1), z = X_WG.linear().col(2);
  const double back = 0.005;  // Rays start this far behind the lip's plane.
  const double cos_normal = std::cos(15 * M_PI / 180);
  const double r = 0.5 * g.cup_diameter_m;
  std::vector<Eigen::Vector3d> samples{Eigen::Vector3d::Zero()};
  for (int k = 0; k < 16; ++k) {
    const double a = 2 * M_PI * k / 16;
    samples.push_back(r * (std::cos(a) * x + std::sin(a) * y));
    samples.push_back(0.5 * r * (std::cos(a) * x + std::sin(a) * y));
  }
  for (const Eigen::Vector3d& offset : samples) {
    const Eigen::Vector3d start = X_WG.translation() + offset - back * z;
    const auto [t, n] = grasp::RayCast(*part.mesh, X_OW * start, X_OW.linear() * z, back + 2 * g.flatness_m);
    if (!std::isfinite(t) || std::abs(t - back) > g.flatness_m) return {false, "the cup is not on a flat patch"};
    if ((part.X_WO.linear() * n).dot(-z) < cos_normal) return {false, "the cup is not on a flat patch"};
  }
  const long hit = impl_->FirstTouched(grasp::SuctionBodyBox(g, X_WG), -1);
  if (hit >= 0) return {false, "the cup's body touches " + impl_->Name(hit, target)};
  return {true, ""};
}

void GraspSummary::Add(const GraspSummary& o) {
  images += o.images;
  offered += o.offered;
  top1_ok += o.top1_ok;
  top5_ok += o.top5_ok;
  top5_slots += o.top5_slots;
  for (const auto& [reason, n] : o.failures) failures[reason] += n;
}

GraspScorer::GraspScorer(std::shared_ptr<const geometry::TriangleMesh> part) : part_(std::move(part)) {
  if (!part_ || part_->triangles.empty()) throw geometry::GeometryError("grasp scorer: the part mesh is empty");
  centre_O_ = part_->BoundingBox().center();
  diameter_ = part_->Diameter();
}

void GraspScorer::AddImage(const std::vector<datasets::SceneObject>& scene, const std::vector<OfferedGrasp>& offered,
                           const grasp::Gripper& gripper) {
  const GraspEvaluator evaluator(scene);
  GraspSummary add;
  add.images = 1;
  add.offered = offered.empty() ? 0 : 1;
  for (std::size_t k = 0; k < offered.size() && k < 5; ++k) {
    const OfferedGrasp& o = offered[k];
    const Eigen::Vector3d centre = o.X_WO * centre_O_;
    double nearest = 0.5 * diameter_;
    long target = -1;
    for (std::size_t i = 0; i < scene.size(); ++i) {
      if (scene[i].label < 0 || scene[i].mesh.get() != part_.get()) continue;
      const double d = (scene[i].X_WO * centre_O_ - centre).norm();
      if (d < nearest) {
        nearest = d;
        target = static_cast<long>(i);
      }
    }
    GraspOutcome outcome{false, "no true part there"};
    if (target >= 0) {
      const auto t = static_cast<std::size_t>(target);
      outcome = gripper.kind == grasp::GripperKind::kParallel
                    ? evaluator.Parallel(t, o.X_WG, o.opening_m, gripper.parallel)
                    : evaluator.Suction(t, o.X_WG, gripper.suction);
    }
    ++add.top5_slots;
    if (outcome.success) {
      ++add.top5_ok;
      if (k == 0) ++add.top1_ok;
    } else {
      // Counted by kind: "... touches another part (object 3)" -> "... touches another part".
      const std::string& reason = outcome.reason;
      ++add.failures[reason.substr(0, reason.find(" (object"))];
    }
  }
  summary_.Add(add);
}

}  // namespace binpick::evaluation
