#include "binpick/module/sim/left_parts.h"

#include <cmath>

#include "binpick/evaluation/grasp_evaluation.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"

namespace binpick::sim {

std::vector<std::string> LeftParts::Lines() const {
  std::vector<std::string> out;
  if (beyond_gripper > 0) {
    out.push_back(std::to_string(beyond_gripper) +
                  " with no grasp of the gripper at their true pose (covered, or too close to neighbours, walls or the floor for it)");
  }
  if (graspable_reported > 0) {
    out.push_back(std::to_string(graspable_reported) +
                  " graspable at their true pose and among the parts recognition reported");
  }
  if (graspable_unreported > 0) {
    out.push_back(std::to_string(graspable_unreported) + " graspable at their true pose but not among the parts recognition reported");
  }
  return out;
}

LeftParts ExplainLeftParts(const std::vector<SimPart>& parts, const std::shared_ptr<const geometry::TriangleMesh>& mesh,
                           const std::vector<datasets::SceneObject>& scenery, const grasp::Gripper& gripper,
                           const std::vector<grasp::RegisteredGrasp>& grasps,
                           const std::vector<Eigen::Isometry3d>& discrete, const std::vector<grasp::SymmetryAxis>& axes,
                           const std::vector<Eigen::Isometry3d>& reported_X_WO, const LeftPartsOptions& options) {
  if (!mesh || mesh->triangles.empty()) throw geometry::GeometryError("left parts: the part mesh is empty");
  LeftParts out;
  std::vector<datasets::SceneObject> objects;
  for (const SimPart& p : parts) {
    if (p.place == PartPlace::kBin) objects.push_back({mesh, p.X_WO, static_cast<std::int32_t>(objects.size())});
  }
  const std::size_t n = objects.size();
  out.left = static_cast<int>(n);
  if (n == 0) return out;
  for (datasets::SceneObject o : scenery) {
    o.label = -2;
    objects.push_back(std::move(o));
  }
  const evaluation::GraspEvaluator evaluator(objects);
  const std::vector<grasp::RegisteredGrasp> all = grasp::WithSymmetries(grasps, discrete);
  const Eigen::Vector3d into = options.into_bin_W.normalized();
  const double cos_cone = std::cos(options.approach_cone_deg * M_PI / 180);
  const Eigen::Vector3d centre_O = mesh->BoundingBox().center();
  const double near = 0.25 * mesh->Diameter();
  std::vector<char> graspable(n, 0), reported(n, 0);
  ParallelFor(n, [&](std::size_t k) {
    const Eigen::Isometry3d& X_WO = objects[k].X_WO;
    const Eigen::Vector3d centre_W = X_WO * centre_O;
    for (const Eigen::Isometry3d& r : reported_X_WO) reported[k] = reported[k] || (r * centre_O - centre_W).norm() < near;
    const Eigen::Vector3d toward_O = X_WO.linear().transpose() * into;
    const auto holds = [&](const grasp::RegisteredGrasp& g) {
      const Eigen::Isometry3d X_WG = X_WO * g.X_OG;
      if (X_WG.linear().col(2).dot(into) < cos_cone) return false;
      const evaluation::GraspOutcome o =
          gripper.kind == grasp::GripperKind::kParallel
              ? evaluator.Parallel(k, X_WG, g.opening_m > 0 ? g.opening_m : gripper.parallel.stroke_m, gripper.parallel, 0.5,
                                   options.pre_grasp_m)
              : evaluator.Suction(k, X_WG, gripper.suction);
      return o.success;
    };
    for (const grasp::RegisteredGrasp& g : all) {
      if (holds(g)) {
        graspable[k] = 1;
        return;
      }
      for (const grasp::SymmetryAxis& axis : axes) {
        const auto turned = grasp::TurnedAboutAxis(g, axis, toward_O);
        if (turned && holds(*turned)) {
          graspable[k] = 1;
          return;
        }
      }
    }
  });
  for (std::size_t k = 0; k < n; ++k) {
    if (!graspable[k]) ++out.beyond_gripper;
    else if (reported[k]) ++out.graspable_reported;
    else ++out.graspable_unreported;
  }
  return out;
}

}  // namespace binpick::sim
