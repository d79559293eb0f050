#pragma once
/// @file
/// Synthetic pick-and-place problems for planning (issue 7's benchmark set): piles of parts
/// settled by physics in the cell's bin, a grasp sampled on one part of each problem (a part
/// no other lies on: no vertical ray from its vertices meets another part; a registered grasp
/// that holds the part at its true pose and whose open gripper touches nothing, judged by
/// GraspEvaluator), and a place on the tray's floor (the part upright as the
/// gripper, pointing straight down, holds it, at a random spot and turn that fits). Then the
/// problem as a planning request in the cell, and whether its goals have collision-free IK.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/scenes.h"
#include "binpick/grasp/grasp_generation.h"
#include "binpick/grasp/gripper.h"
#include "binpick/geometry/mesh.h"
#include "binpick/planning/cell.h"
#include "binpick/planning/pick_place.h"

namespace binpick::evaluation {

struct PickProblem {
  int pile = 0;                          ///< Index of the pile (problems share piles).
  std::vector<Eigen::Isometry3d> X_WO;   ///< The pile's parts, world.
  std::size_t target = 0;                ///< The part picked.
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();      ///< TCP at the grasp.
  double opening_m = 0;                                         ///< The gripper opened this far.
  Eigen::Isometry3d X_WGPlace = Eigen::Isometry3d::Identity();  ///< TCP with the part set down.
};

struct PickProblemOptions {
  int problems = 200;
  int problems_per_pile = 10;  ///< At most, on different parts of a pile (piles are made until there are enough).
  int parts = 30;              ///< Per pile.
  std::uint64_t seed = 0;
  double max_tilt_deg = 60;    ///< Approach directions within this of straight down.
  double pre_grasp_m = 0.05;   ///< The open gripper must be free this far back from the grasp.
  void Validate() const;
};

/// Problems in `cell`'s bin (a pile of `mesh` per few problems) for its parallel gripper, with
/// `grasps` registered on the part. Deterministic for a seed on a machine. Piles are made until
/// there are options.problems (at most ten times the piles full ones would need: the count can
/// fall short when few grasps hold).
/// Throws spec::SpecError for bad options or a suction gripper.
/// `accept`, when given, is asked about each problem found (e.g. whether its goals have
/// collision-free IK: PickProblemRunner::Eligible); refused ones are counted in `refused`.
std::vector<PickProblem> MakePickProblems(const planning::PlanningCell& cell, const geometry::TriangleMesh& mesh,
                                          const std::vector<grasp::RegisteredGrasp>& grasps,
                                          const PickProblemOptions& options,
                                          const std::function<void(int, int)>& progress = {},
                                          const std::function<bool(const PickProblem&)>& accept = {},
                                          int* refused = nullptr);

/// The name of pile part i in a world AddPileParts filled: "part_<i>".
std::string PilePartName(std::size_t i);
/// The pile's parts into the world as fixed meshes named by PilePartName.
void AddPileParts(planning::CollisionWorld& world, const geometry::TriangleMesh& mesh,
                  const std::vector<Eigen::Isometry3d>& X_WO);

/// The problem as a pick-and-place request from `q_start`: flange poses from the gripper's X_FG,
/// the part held where it was grasped, the target the pile's part, the tool open to the
/// problem's opening, the tray's floor the place's support, the approach from 3 cm above the
/// bin's rim (5 to 30 cm; as far as it is free, at least 2 cm), a lift that takes the part's
/// lowest point 3 cm above the rim, 5 cm place approach, 8 cm retreat.
planning::PickPlaceRequest PickRequest(const PickProblem& problem, const planning::PlanningCell& cell,
                                       const geometry::TriangleMesh& mesh, const Eigen::VectorXd& q_start);

/// Whether every goal of the request (pre-grasp at the least approach, grasp, lift end, pre-place,
/// place, retreat end)
/// has an IK solution that is collision-free in the world as the plan would have it there (the
/// tool and target allowed at the grasp, the part held from the lift to the place). `why` names
/// the first goal without one. The world is left as it was.
bool GoalsHaveFreeIk(planning::CollisionWorld& world, const planning::InverseKinematics& ik,
                     const planning::PickPlaceRequest& request, std::string* why = nullptr);

/// One problem planned and checked.
struct PickRun {
  bool eligible = false;    ///< Every goal has collision-free IK (GoalsHaveFreeIk).
  std::string not_eligible; ///< Which goal has none.
  bool ok = false;          ///< Planned.
  std::string failure;      ///< Stage and cause when not.
  double planning_ms = 0;
  int replanned = 0;        ///< Segments the planner's own check sent back (PickPlacePlan::replanned).
  std::vector<std::pair<std::string, double>> stage_ms;  ///< Planning time per stage.
  double execution_s = 0;
  int dense_states = 0;     ///< States the independent check (1 mm) went through.
  bool dense_ok = true;     ///< The plan passed it (true when there is no plan).
  std::string dense_failure;
};

/// Plans problems in the cell from its home joints, each in its pile's world (the cell, the
/// pile's parts; built on first use and kept, by pile index: problems of one pile index must
/// share their parts) and checks every plan with planning::CheckPlan. Not thread-safe.
class PickProblemRunner {
 public:
  PickProblemRunner(planning::PlanningCell cell, geometry::TriangleMesh mesh);
  ~PickProblemRunner();
  /// Whether every goal has collision-free IK (GoalsHaveFreeIk), and if not, which.
  bool Eligible(const PickProblem& problem, std::string* why = nullptr);
  /// Plans with these options (`check`: the planner's own check of its segments) and checks the
  /// plan at `dense_step_m`. Throws what planning throws for bad options.
  PickRun Run(const PickProblem& problem, const planning::JointPlannerOptions& planner, double dense_step_m = 0.001,
              const planning::SegmentCheckOptions& check = {});

 private:
  struct Pile;
  Pile& PileOf(const PickProblem& problem);
  planning::PlanningCell cell_;
  geometry::TriangleMesh mesh_;
  std::vector<std::unique_ptr<Pile>> piles_;
};

}  // namespace binpick::evaluation
