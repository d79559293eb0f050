#include "binpick/evaluation/pick_problems.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "binpick/evaluation/grasp_evaluation.h"
#include "binpick/module/spec/error.h"

namespace binpick::evaluation {

void PickProblemOptions::Validate() const {
  if (problems < 1) throw spec::SpecError("problems", "must be at least 1");
  if (problems_per_pile < 1) throw spec::SpecError("problems_per_pile", "must be at least 1");
  if (parts < 1) throw spec::SpecError("parts", "must be at least 1");
  if (!(max_tilt_deg >= 0 && max_tilt_deg <= 180)) throw spec::SpecError("max_tilt_deg", "must lie in [0, 180]");
  if (!(std::isfinite(pre_grasp_m) && pre_grasp_m >= 0)) throw spec::SpecError("pre_grasp_m", "must be finite and >= 0");
}

namespace {

// The tool pointing straight down, turned `yaw` about the world's z.
Eigen::Matrix3d ToolDown(double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();
}

// A TCP pose that sets the part (held at X_GO) down on the tray's floor, 1 mm above it, at a
// random spot and turn where its footprint stays 5 mm inside the walls; nullopt when none of
// 20 turns fits.
std::optional<Eigen::Isometry3d> PlaceOnTray(const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_GO,
                                             const planning::OpenBox& tray, std::mt19937_64& rng) {
  const Eigen::AlignedBox3d inner = tray.Inner();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int attempt = 0; attempt < 20; ++attempt) {
    const double yaw = 2 * M_PI * unit(rng);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = ToolDown(yaw);
    Eigen::AlignedBox3d box;  // The part relative to the TCP's position, world axes.
    for (const auto& v : mesh.vertices) box.extend(X.linear() * (X_GO * v));
    const double margin = 0.005;
    const double x0 = inner.min().x() - box.min().x() + margin, x1 = inner.max().x() - box.max().x() - margin;
    const double y0 = inner.min().y() - box.min().y() + margin, y1 = inner.max().y() - box.max().y() - margin;
    if (x0 > x1 || y0 > y1) continue;
    X.translation() = Eigen::Vector3d(x0 + (x1 - x0) * unit(rng), y0 + (y1 - y0) * unit(rng), inner.min().z() + 0.001 - box.min().z());
    return X;
  }
  return std::nullopt;
}

// Whether another part lies above the target: a vertical ray from one of the target's surface
// points (its vertices and samples over its faces) hits another part. A part under another
// cannot be drawn out without moving that one.
bool Covered(const geometry::TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& surface,
             const std::vector<Eigen::Isometry3d>& X_WO, std::size_t target) {
  const Eigen::AlignedBox3d box = mesh.BoundingBox();
  const double radius = 0.5 * box.sizes().norm();
  const Eigen::Vector3d centre = box.center();
  std::vector<std::size_t> near;  // Parts a vertical ray over the target can reach.
  const Eigen::Vector3d c_t = X_WO[target] * centre;
  for (std::size_t j = 0; j < X_WO.size(); ++j) {
    if (j == target) continue;
    const Eigen::Vector3d c_j = X_WO[j] * centre;
    if ((c_j - c_t).head<2>().norm() < 2 * radius && c_j.z() + radius > c_t.z() - radius) near.push_back(j);
  }
  for (const auto& v : surface) {
    const Eigen::Vector3d p = X_WO[target] * v;
    for (std::size_t j : near) {
      // The ray must pass within the part's bounding sphere to hit it.
      const Eigen::Vector3d c_j = X_WO[j] * centre;
      if ((c_j - p).head<2>().norm() > radius || c_j.z() + radius < p.z()) continue;
      const Eigen::Isometry3d X_OW = X_WO[j].inverse();
      const Eigen::Vector3d o = X_OW * p, d = X_OW.linear() * Eigen::Vector3d::UnitZ();
      // Slab test against the part's box before the triangles.
      double t0 = 0, t1 = 1.0;
      for (int a = 0; a < 3 && t0 <= t1; ++a) {
        if (std::abs(d[a]) < 1e-12) {
          if (o[a] < box.min()[a] || o[a] > box.max()[a]) t0 = 2;
          continue;
        }
        double ta = (box.min()[a] - o[a]) / d[a], tb = (box.max()[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (t0 > t1) continue;
      if (std::isfinite(grasp::RayCast(mesh, o, d, 1.0).first)) return true;
    }
  }
  return false;
}

}  // namespace

std::vector<PickProblem> MakePickProblems(const planning::PlanningCell& cell, const geometry::TriangleMesh& mesh,
                                          const std::vector<grasp::RegisteredGrasp>& grasps,
                                          const PickProblemOptions& options, const std::function<void(int, int)>& progress,
                                          const std::function<bool(const PickProblem&)>& accept, int* refused) {
  if (refused != nullptr) *refused = 0;
  options.Validate();
  if (cell.gripper.kind != grasp::GripperKind::kParallel) {
    throw spec::SpecError("gripper", "pick problems are made for a parallel gripper; \"" + cell.gripper.name + "\" is not one");
  }
  if (grasps.empty()) throw spec::SpecError("grasps", "no registered grasps to sample from");
  datasets::BinSpec bin;
  bin.outer_size_m = cell.bin.outer_size_m;
  bin.wall_m = cell.bin.wall_m;
  bin.floor_thickness_m = cell.bin.floor_m;
  bin.Validate();
  const Eigen::Translation3d X_W_bin(cell.bin.center);  // Piles settle in a bin at the origin.
  const datasets::PartCollisionModel model = datasets::MakeCollisionModel(mesh);
  std::vector<Eigen::Vector3d> surface = mesh.vertices;
  for (const auto& p : geometry::SampleSurface(mesh, 2000, 1).points) surface.push_back(p.cast<double>());
  const auto shared_mesh = std::make_shared<const geometry::TriangleMesh>(mesh);
  const double cos_tilt = std::cos(options.max_tilt_deg * M_PI / 180);
  // Piles until there are enough problems (at most ten times as many as full piles need).
  const int piles = 10 * ((options.problems + options.problems_per_pile - 1) / options.problems_per_pile);
  std::mt19937_64 rng(options.seed);
  std::vector<PickProblem> out;
  for (int p = 0; p < piles && static_cast<int>(out.size()) < options.problems; ++p) {
    datasets::PileOptions pile_options;
    pile_options.parts = options.parts;
    pile_options.seed = options.seed * 1000 + static_cast<std::uint64_t>(p);
    const datasets::PileResult pile = datasets::SettlePile(mesh, model, bin, pile_options);
    std::vector<datasets::SceneObject> objects;
    std::vector<Eigen::Isometry3d> X_WO;
    for (std::size_t i = 0; i < pile.X_WO.size(); ++i) {
      X_WO.push_back(X_W_bin * pile.X_WO[i]);
      objects.push_back({shared_mesh, X_WO.back(), static_cast<std::int32_t>(i)});
    }
    for (datasets::SceneObject o : datasets::BinObjects(bin)) {
      o.X_WO = X_W_bin * o.X_WO;
      objects.push_back(o);
    }
    const GraspEvaluator evaluator(objects);
    std::vector<std::size_t> parts(X_WO.size());
    std::iota(parts.begin(), parts.end(), 0);
    std::shuffle(parts.begin(), parts.end(), rng);
    int made = 0;
    for (std::size_t target : parts) {
      if (made >= options.problems_per_pile || static_cast<int>(out.size()) >= options.problems) break;
      if (Covered(mesh, surface, X_WO, target)) continue;
      std::vector<std::size_t> order(grasps.size());
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), rng);
      for (std::size_t g : order) {
        const Eigen::Isometry3d X_WG = X_WO[target] * grasps[g].X_OG;
        if (-X_WG.linear().col(2).z() < cos_tilt) continue;  // Approach too far from straight down.
        const GraspOutcome outcome = evaluator.Parallel(target, X_WG, grasps[g].opening_m, cell.gripper.parallel, 0.5,
                                                        options.pre_grasp_m);
        if (!outcome.success) continue;
        const auto place = PlaceOnTray(mesh, X_WG.inverse() * X_WO[target], cell.tray, rng);
        if (!place) continue;
        PickProblem problem{p, X_WO, target, X_WG, grasps[g].opening_m, *place};
        if (accept && !accept(problem)) {
          if (refused != nullptr) ++*refused;
          continue;
        }
        out.push_back(std::move(problem));
        ++made;
        break;
      }
    }
    if (progress) progress(p + 1, piles);
  }
  return out;
}

std::string PilePartName(std::size_t i) { return "part_" + std::to_string(i); }

void AddPileParts(planning::CollisionWorld& world, const geometry::TriangleMesh& mesh,
                  const std::vector<Eigen::Isometry3d>& X_WO) {
  for (std::size_t i = 0; i < X_WO.size(); ++i) world.AddMesh(PilePartName(i), mesh, X_WO[i]);
}

planning::PickPlaceRequest PickRequest(const PickProblem& problem, const planning::PlanningCell& cell,
                                       const geometry::TriangleMesh& mesh, const Eigen::VectorXd& q_start) {
  const grasp::ParallelGripper& gripper = cell.gripper.parallel;
  const Eigen::Isometry3d X_GF = gripper.X_FG.inverse();
  planning::PickPlaceRequest r;
  r.q_current = q_start;
  r.X_WG = problem.X_WG * X_GF;
  r.X_WP = problem.X_WGPlace * X_GF;
  const Eigen::Isometry3d X_GO = problem.X_WG.inverse() * problem.X_WO.at(problem.target);
  r.part = std::make_pair(mesh, gripper.X_FG * X_GO);
  r.target_object = PilePartName(problem.target);
  r.tool = planning::ParallelGripperTool(gripper, problem.opening_m);
  r.place_support = {"tray_floor"};
  // The pre-grasp 3 cm above the rim (at most 30 cm back along the approach), or as far back
  // as the line is free, at least 2 cm.
  const double rim = cell.bin.center.z() + cell.bin.outer_size_m.z();
  const double down = std::max(0.2, -problem.X_WG.linear().col(2).z());  // cos(tilt)
  r.approach_m = std::clamp((rim + 0.03 - problem.X_WG.translation().z()) / down, 0.05, 0.30);
  r.min_approach_m = 0.02;
  r.place_approach_m = 0.05;
  r.retreat_m = 0.08;
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& v : mesh.vertices) lowest = std::min(lowest, (problem.X_WO[problem.target] * v).z());
  r.lift_m = std::max(0.05, rim + 0.08 - lowest);
  return r;
}

bool GoalsHaveFreeIk(planning::CollisionWorld& world, const planning::InverseKinematics& ik,
                     const planning::PickPlaceRequest& request, std::string* why) {
  const std::vector<planning::ToolBox> tool = world.tool();
  std::vector<std::pair<std::string, std::string>> allowed;
  const auto allow = [&](const std::string& a, const std::string& b) {
    if (world.Allowed(a, b)) return;
    world.Allow(a, b);
    allowed.emplace_back(a, b);
  };
  const auto forbid_all = [&] {
    for (const auto& [a, b] : allowed) world.Forbid(a, b);
    allowed.clear();
  };
  const Eigen::Isometry3d X_BW = world.X_WB().inverse();
  const auto free_ik = [&](const Eigen::Isometry3d& X_WT, const char* name, Eigen::VectorXd* q) {
    const planning::IkResult r = ik.Solve(X_BW * X_WT, &request.q_current);
    for (const auto& s : r.solutions) {
      if (!world.InCollision(s)) {
        if (q != nullptr) *q = s;
        return true;
      }
    }
    if (why != nullptr) {
      planning::Contact c;
      if (!r.solutions.empty()) (void)world.InCollision(r.solutions.front(), &c);
      *why = std::string(name) + (r.solutions.empty() ? ": no IK: " + r.reason
                                                      : ": every IK solution collides (nearest: " + c.a + " touches " + c.b + ")");
    }
    return false;
  };
  bool ok = true;
  if (request.tool) world.SetTool(*request.tool);
  world.SetAttachedPart(std::nullopt);
  Eigen::VectorXd q_grasp;
  ok = ok && free_ik(planning::AlongToolZ(request.X_WG, -request.min_approach_m), "pre-grasp", nullptr);
  if (!request.target_object.empty()) {
    for (const auto& t : world.tool()) allow(t.name, request.target_object);
  }
  ok = ok && free_ik(request.X_WG, "grasp", &q_grasp);
  forbid_all();
  if (ok) {
    if (!request.target_object.empty()) world.SetEnabled(request.target_object, false);
    world.SetAttachedPart(request.part, request.lift_touch_margin_m);
    for (const auto& name : world.TouchingObjects(q_grasp, "attached_part")) allow("attached_part", name);
    world.SetAttachedPart(request.part, request.lift_part_padding_m);
    Eigen::Isometry3d X_WLift = request.X_WG;
    X_WLift.translation().z() += request.lift_m;
    // Straight up (the planner's first choice; it tries others where the way up is blocked).
    ok = free_ik(X_WLift, "lift", nullptr);
    forbid_all();
    world.SetAttachedPart(request.part);  // The world's padding from the transfer on.
    ok = ok && free_ik(planning::AlongToolZ(request.X_WP, -request.place_approach_m), "pre-place", nullptr);
    for (const auto& name : request.place_support) allow("attached_part", name);
    ok = ok && free_ik(request.X_WP, "place", nullptr);
    forbid_all();
    world.SetAttachedPart(std::nullopt);
    ok = ok && free_ik(planning::AlongToolZ(request.X_WP, -request.retreat_m), "retreat", nullptr);
    if (!request.target_object.empty()) world.SetEnabled(request.target_object, true);
  }
  if (request.tool) world.SetTool(tool);
  return ok;
}

struct PickProblemRunner::Pile {
  planning::CellWorld world;
  std::unique_ptr<planning::InverseKinematics> ik;
};

PickProblemRunner::PickProblemRunner(planning::PlanningCell cell, geometry::TriangleMesh mesh)
    : cell_(std::move(cell)), mesh_(std::move(mesh)) {}

PickProblemRunner::~PickProblemRunner() = default;

PickProblemRunner::Pile& PickProblemRunner::PileOf(const PickProblem& problem) {
  const auto p = static_cast<std::size_t>(problem.pile);
  if (piles_.size() <= p) piles_.resize(p + 1);
  if (!piles_[p]) {
    auto pile = std::make_unique<Pile>(Pile{planning::MakeCellWorld(cell_), nullptr});
    pile->ik = planning::MakeInverseKinematics(pile->world.chain);
    AddPileParts(pile->world.world, mesh_, problem.X_WO);
    piles_[p] = std::move(pile);
  }
  return *piles_[p];
}

bool PickProblemRunner::Eligible(const PickProblem& problem, std::string* why) {
  Pile& pile = PileOf(problem);
  return GoalsHaveFreeIk(pile.world.world, *pile.ik, PickRequest(problem, cell_, mesh_, cell_.home), why);
}

PickRun PickProblemRunner::Run(const PickProblem& problem, const planning::JointPlannerOptions& planner, double dense_step_m,
                               const planning::SegmentCheckOptions& check) {
  Pile& pile = PileOf(problem);
  PickRun run;
  const planning::PickPlaceRequest request = PickRequest(problem, cell_, mesh_, cell_.home);
  run.eligible = GoalsHaveFreeIk(pile.world.world, *pile.ik, request, &run.not_eligible);
  planning::PickPlacePlanner pick_planner(pile.world.world, *pile.ik, planner, {}, check);
  const planning::PickPlacePlan plan = pick_planner.Plan(request);
  run.ok = plan.ok;
  run.planning_ms = plan.planning_ms;
  run.replanned = plan.replanned;
  for (const auto& seg : plan.segments) run.stage_ms.emplace_back(planning::StageName(seg.stage), seg.planning_ms);
  if (!plan.ok) {
    run.failure = planning::StageName(plan.failed_stage) + ": " + plan.cause;
    return run;
  }
  run.execution_s = plan.duration();
  run.dense_states = planning::CheckPlan(pile.world.world, request, plan, dense_step_m, &run.dense_failure);
  run.dense_ok = run.dense_states >= 0;
  return run;
}

}  // namespace binpick::evaluation
