// Planning (issue 7).
// - BM_PickPlace/<planner>: 200 pick-and-place problems in the default cell
//   (data/cells/tless_bin.json: the UR5e with the 2F-85-class gripper, the KLT bin, the tray):
//   piles of 30 settled T-LESS parts (seed 9400; 30 problems on obj_04, 90 on obj_19, 80 on
//   obj_25, at most 10 a pile; a part short of its count leaves the rest to the next), a grasp
//   on a part no other lies on that holds it at its true pose, with collision-free IK at every
//   goal (the others are counted and left out), a place on the tray. The whole plan from the
//   home joints (pre-grasp to retreat); one iteration plans every problem once (Time: the whole
//   set). planner: 0 RRTConnect (the default), 1 RRT, 2 KPIECE1, 3 BiTRRT. Counters:
//   success_rate (plans over problems), problems, eligible, median_ms and p95_ms of the planning
//   time (the planner's own 1 mm check of each segment included), dense_failures (plans failing
//   the independent 1 mm check), replanned (segments the planner's check sent back to be planned
//   at 1 mm), execution_s (mean trajectory duration at 250 mm/s).
// - BM_PickPlace_Baseline/<planner>: the same problems and pipeline with OMPL set up as its
//   documentation does (its discrete motion validator at the default 1% resolution, its
//   simplifySolution, no direct motion first, no check of its own segments): what the bounded
//   motion validator, the direct-first search and the segment check buy.
// UR5e inverse kinematics from the repo's URDF:
// - BM_UrIk: planning::UrInverseKinematics::Solve (all solutions within the limits, polished on
//   the URDF's kinematics) for 1000 random reachable poses (fixed seed), against
//   BM_UrIk_Baseline: damped least squares on the same chain from the zero configuration (the
//   generic numeric solver, as KDL's LMA), up to 200 iterations, to the same 1e-12 tolerance.
//   Counters: solutions per pose (ours), success_rate (the share of poses solved).
// - BM_UrIkOutOfReach / _Baseline: the same two on 1000 targets 1.2 to 2 m from the base (out of
//   the 0.95 m reach): the time to refuse one.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <random>

#include "binpick/cell/cell_file.h"
#include "binpick/evaluation/pick_problems.h"
#include "binpick/grasp/grasp_generation.h"
#include "binpick/planning/cell.h"
#include "binpick/planning/robot_model.h"
#include "binpick/planning/ur_kinematics.h"

namespace {

using namespace binpick;

const planning::UrInverseKinematics& Ik() {
  static const planning::UrInverseKinematics ik(
      planning::RobotModel::FromUrdfFile(std::string(BINPICK_SOURCE_DIR) + "/data/robots/ur5e/ur5e.urdf")
          .Chain("base_link", "tool0"),
      planning::UrDhParameters::Ur5e());
  return ik;
}

std::vector<Eigen::Isometry3d> Targets(bool reachable) {
  std::mt19937_64 rng(reachable ? 7001 : 7002);
  std::vector<Eigen::Isometry3d> out;
  const auto& chain = Ik().chain();
  for (int k = 0; k < 1000; ++k) {
    if (reachable) {
      Eigen::VectorXd q(6);
      for (int i = 0; i < 6; ++i) q[i] = std::uniform_real_distribution<double>(chain.lower()[i], chain.upper()[i])(rng);
      out.push_back(chain.Forward(q));
    } else {
      std::normal_distribution<double> n(0, 1);
      const Eigen::Vector3d dir = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = dir * std::uniform_real_distribution<double>(1.2, 2.0)(rng);
      X.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
      out.push_back(X);
    }
  }
  return out;
}

bool Dls(const planning::KinematicChain& chain, const Eigen::Isometry3d& target) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  for (int it = 0; it < 200; ++it) {
    const Eigen::Matrix<double, 6, 1> e = planning::PoseError(target, chain.Forward(q));
    if (e.norm() < 1e-12) return chain.WithinLimits(q);
    const auto J = chain.Jacobian(q);
    const double lambda = 1e-2;
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
    q += J.transpose() * A.ldlt().solve(e);
  }
  return false;
}

void Run(benchmark::State& state, bool reachable, bool baseline) {
  const auto targets = Targets(reachable);
  std::size_t k = 0, solved = 0, poses = 0, solutions = 0;
  for (auto _ : state) {
    const Eigen::Isometry3d& t = targets[k++ % targets.size()];
    if (baseline) {
      solved += Dls(Ik().chain(), t);
    } else {
      const auto r = Ik().Solve(t);
      solved += !r.solutions.empty();
      solutions += r.solutions.size();
    }
    ++poses;
  }
  state.counters["success_rate"] = static_cast<double>(solved) / static_cast<double>(poses);
  if (!baseline) state.counters["solutions"] = static_cast<double>(solutions) / static_cast<double>(poses);
}

void BM_UrIk(benchmark::State& s) { Run(s, true, false); }
void BM_UrIk_Baseline(benchmark::State& s) { Run(s, true, true); }
void BM_UrIkOutOfReach(benchmark::State& s) { Run(s, false, false); }
void BM_UrIkOutOfReach_Baseline(benchmark::State& s) { Run(s, false, true); }

// The problem sets, with one runner per part (made once: settling the piles takes a while).
struct PartProblems {
  std::unique_ptr<evaluation::PickProblemRunner> runner;
  std::vector<evaluation::PickProblem> problems;
};
std::vector<PartProblems>& Problems() {
  static std::vector<PartProblems> sets = [] {
    const std::string root = BINPICK_SOURCE_DIR;
    const planning::PlanningCell cell = cell::CellFile::Read(root + "/data/cells/tless_bin.json").planning_cell();
    std::vector<PartProblems> out;
    // 200 in all: a part whose piles give fewer (obj_04: grasps on its round body are often
    // too close to a neighbour for the padded gripper) leaves the rest to the next.
    const std::pair<const char*, int> parts[] = {{"obj_04", 30}, {"obj_19", 90}, {"obj_25", 80}};
    int short_by = 0;
    for (const auto& [name, wanted] : parts) {
      const int count = wanted + short_by;
      const auto mesh = geometry::LoadMesh(root + "/data/parts/tless/" + name + ".stl", geometry::LengthUnit::kMillimetre);
      const auto grasps = grasp::GenerateGrasps(mesh, cell.gripper.parallel);
      evaluation::PickProblemOptions options;
      options.problems = count;
      options.seed = 9400;  // Not a seed the planner was developed on.
      PartProblems set{std::make_unique<evaluation::PickProblemRunner>(cell, mesh), {}};
      int refused = 0;
      set.problems = evaluation::MakePickProblems(
          cell, mesh, grasps, options, {}, [&](const evaluation::PickProblem& p) { return set.runner->Eligible(p); }, &refused);
      std::fprintf(stderr, "%s: %zu problems (%d more grasps that hold had a goal without collision-free IK)\n", name,
                   set.problems.size(), refused);
      short_by = count - static_cast<int>(set.problems.size());
      out.push_back(std::move(set));
    }
    return out;
  }();
  return sets;
}

void PickPlace(benchmark::State& state, bool ompl_defaults) {
  auto& sets = Problems();
  std::vector<std::pair<std::size_t, std::size_t>> problems;  // (set, problem)
  for (std::size_t r = 0; r < sets.size(); ++r) {
    for (std::size_t k = 0; k < sets[r].problems.size(); ++k) problems.emplace_back(r, k);
  }
  planning::JointPlannerOptions options;
  options.planner = static_cast<planning::PlannerKind>(state.range(0));
  options.ompl_defaults = ompl_defaults;
  options.seed = 7701;
  planning::SegmentCheckOptions check;
  check.enabled = !ompl_defaults;
  std::vector<double> ms;
  int eligible = 0, planned = 0, dense_failures = 0, replanned = 0;
  double execution = 0;
  std::map<std::string, int> failures;
  for (auto _ : state) {  // One iteration: every problem once.
    for (const auto& [r, k] : problems) {
      const evaluation::PickRun run = sets[r].runner->Run(sets[r].problems[k], options, 0.001, check);
      state.PauseTiming();  // The dense check and the bookkeeping are not planning.
      if (!run.eligible) ++failures["not eligible: " + run.not_eligible];
      replanned += run.replanned;
      if (run.eligible) {
        ms.push_back(run.planning_ms);
        ++eligible;
        if (run.ok) {
          ++planned;
        } else {
          ++failures[run.failure.substr(0, run.failure.find(':', run.failure.find(':') + 1))];
        }
      }
      if (run.ok) {
        execution += run.execution_s;
        if (!run.dense_ok) {
          ++dense_failures;
          std::fprintf(stderr, "dense check failed: %s\n", run.dense_failure.c_str());
        }
      }
      state.ResumeTiming();
    }
  }
  std::sort(ms.begin(), ms.end());
  const auto at = [&ms](double f) { return ms.empty() ? 0.0 : ms[std::min(ms.size() - 1, static_cast<std::size_t>(f * ms.size()))]; };
  state.counters["success_rate"] = eligible > 0 ? static_cast<double>(planned) / eligible : 0.0;
  state.counters["problems"] = static_cast<double>(problems.size());
  state.counters["eligible"] = eligible;
  state.counters["median_ms"] = at(0.5);
  state.counters["p95_ms"] = at(0.95);
  state.counters["dense_failures"] = dense_failures;
  state.counters["replanned"] = replanned;
  state.counters["execution_s"] = planned > 0 ? execution / planned : 0.0;
  for (const auto& [why, n] : failures) std::fprintf(stderr, "  %s x%d\n", why.c_str(), n);
}

void BM_PickPlace(benchmark::State& s) { PickPlace(s, false); }
void BM_PickPlace_Baseline(benchmark::State& s) { PickPlace(s, true); }
BENCHMARK(BM_PickPlace)->DenseRange(0, 3)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_PickPlace_Baseline)->DenseRange(0, 3)->Iterations(1)->Unit(benchmark::kSecond);

BENCHMARK(BM_UrIk)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_UrIk_Baseline)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_UrIkOutOfReach)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_UrIkOutOfReach_Baseline)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
