// Issue 7's correctness goals on a smaller set than bench_planning's 200 problems: pick-and-place
// problems in the default cell (piles of 30 settled obj_19, seed 9100: not the benchmark's),
// every goal with collision-free IK; at least 99% planned, and every plan through the independent
// 1 mm dense check. Planning times are printed, not asserted.
#include <gtest/gtest.h>

#include "binpick/cell/cell_file.h"

#include <algorithm>
#include <cstdio>

#include "binpick/evaluation/pick_problems.h"
#include "binpick/grasp/grasp_generation.h"
#include "binpick/module/spec/error.h"
#include "binpick/planning/cell.h"

namespace binpick::evaluation {
namespace {

TEST(PickPlaceAccuracy, PlansNinetyNinePercentAndEveryPlanPassesTheDenseCheck) {
  const std::string root = BINPICK_SOURCE_DIR;
  const planning::PlanningCell cell = cell::CellFile::Read(root + "/data/cells/tless_bin.json").planning_cell();
  const auto mesh = geometry::LoadMesh(root + "/data/parts/tless/obj_19.stl", geometry::LengthUnit::kMillimetre);
  const auto grasps = grasp::GenerateGrasps(mesh, cell.gripper.parallel);
  PickProblemOptions options;
  options.problems = 20;
  options.problems_per_pile = 5;
  options.seed = 9100;
  PickProblemRunner runner(cell, mesh);
  int refused = 0;
  const auto problems = MakePickProblems(
      cell, mesh, grasps, options, {}, [&](const PickProblem& p) { return runner.Eligible(p); }, &refused);
  ASSERT_EQ(problems.size(), 20u);
  int planned = 0, dense_ok = 0, replanned = 0;
  std::vector<double> ms, states;
  for (const PickProblem& p : problems) {
    const PickRun run = runner.Run(p, planning::JointPlannerOptions{});
    EXPECT_TRUE(run.eligible) << run.not_eligible;
    ms.push_back(run.planning_ms);
    replanned += run.replanned;
    if (!run.ok) {
      ADD_FAILURE() << "not planned: " << run.failure;
      continue;
    }
    ++planned;
    EXPECT_TRUE(run.dense_ok) << run.dense_failure;
    EXPECT_GT(run.dense_states, 0);
    dense_ok += run.dense_ok;
    states.push_back(run.dense_states);
  }
  std::sort(ms.begin(), ms.end());
  std::sort(states.begin(), states.end());
  std::printf("%zu problems (%d more grasps refused: a goal without collision-free IK): %d planned, %d through the dense "
              "check (median %.0f states); planning median %.1f ms, worst %.1f ms; %d segments planned again finely\n",
              problems.size(), refused, planned, dense_ok, states.empty() ? 0.0 : states[states.size() / 2], ms[ms.size() / 2],
              ms.back(), replanned);
  EXPECT_GE(planned, static_cast<int>(problems.size()) * 99 / 100);
  EXPECT_EQ(dense_ok, planned);
}

TEST(PickProblems, BadOptionsAreRefused) {
  const std::string root = BINPICK_SOURCE_DIR;
  const planning::PlanningCell cell = cell::CellFile::Read(root + "/data/cells/tless_bin.json").planning_cell();
  const auto mesh = geometry::LoadMesh(root + "/data/parts/tless/obj_19.stl", geometry::LengthUnit::kMillimetre);
  PickProblemOptions bad;
  bad.problems = 0;
  EXPECT_THROW((void)MakePickProblems(cell, mesh, {grasp::RegisteredGrasp{}}, bad), spec::SpecError);
  EXPECT_THROW((void)MakePickProblems(cell, mesh, {}, PickProblemOptions{}), spec::SpecError);  // No grasps.
  planning::PlanningCell suction = cell;
  suction.gripper.kind = grasp::GripperKind::kSuction;
  EXPECT_THROW((void)MakePickProblems(suction, mesh, {grasp::RegisteredGrasp{}}, PickProblemOptions{}), spec::SpecError);
}

}  // namespace
}  // namespace binpick::evaluation
