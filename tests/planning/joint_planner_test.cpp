#include "binpick/planning/joint_planner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <random>

#include "binpick/module/spec/error.h"
#include "binpick/planning/ur_kinematics.h"
#include "tests/planning/ur5e.h"

namespace binpick::planning {
namespace {

struct Cell : testing::Ur5eOnTable {
  Cell() {
    // A wall in front of the robot, between the two places the tool goes to.
    world.AddBox("wall", Eigen::Isometry3d(Eigen::Translation3d(0.45, 0, 0.225)), {0.2, 0.06, 0.45});
  }
  // The arm with the tool pointing down at p, elbow up (the solution nearest the upright home).
  [[nodiscard]] Eigen::VectorXd ToolDownAt(const Eigen::Vector3d& p) const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = p;
    X.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::VectorXd home = testing::Ur5eHome();
    const IkResult r = ik.Solve(X, &home);
    EXPECT_FALSE(r.solutions.empty()) << r.reason;
    return r.solutions.empty() ? home : r.solutions.front();
  }
};

Eigen::VectorXd Q(double a, double b, double c, double d, double e, double f) {
  Eigen::VectorXd q(6);
  q << a, b, c, d, e, f;
  return q;
}

TEST(JointPlanner, FindsAPathAroundTheWallThatPassesTheDenseCheck) {
  const Cell cell;
  const Eigen::VectorXd kLeft = cell.ToolDownAt({0.45, 0.3, 0.25}), kRight = cell.ToolDownAt({0.45, -0.3, 0.25});
  ASSERT_FALSE(cell.world.InCollision(kLeft));
  ASSERT_FALSE(cell.world.InCollision(kRight));
  JointPlannerOptions options;
  options.seed = 42;
  const JointPlanner planner(cell.world, options);
  ASSERT_FALSE(planner.MotionFree(kLeft, kRight)) << "the wall must be in the way for this test";
  const JointPath path = planner.Plan(kLeft, kRight);
  ASSERT_EQ(path.status, PlanStatus::kSuccess) << path.detail;
  ASSERT_GE(path.waypoints.size(), 3u);
  EXPECT_LT((path.waypoints.front() - kLeft).norm(), 1e-12);
  EXPECT_LT((path.waypoints.back() - kRight).norm(), 1e-12);
  std::string failure;
  const int checked = DenseCheck(cell.world, path.waypoints, 0.001, &failure);
  EXPECT_GT(checked, 100) << failure;
  std::printf("around the wall: %zu waypoints, %.1f ms, dense check %d states\n", path.waypoints.size(), path.planning_ms,
              checked);  // Measured, not asserted.
  // The same with the other planners.
  for (PlannerKind kind : {PlannerKind::kBiTRRT, PlannerKind::kKPIECE1}) {
    JointPlannerOptions o = options;
    o.planner = kind;
    o.timeout_s = 20;  // Slower planners, compared in bench/; here they need only succeed.
    o.max_collision_checks = 10'000'000;
    const JointPath p = JointPlanner(cell.world, o).Plan(kLeft, kRight);
    ASSERT_EQ(p.status, PlanStatus::kSuccess) << PlannerName(kind) << ": " << p.detail;
    std::printf("%s: %zu waypoints, %.1f ms\n", PlannerName(kind).c_str(), p.waypoints.size(), p.planning_ms);
    EXPECT_GT(DenseCheck(cell.world, p.waypoints), 0) << PlannerName(kind);
  }
}

TEST(JointPlanner, TheMotionBoundKeepsEveryRobotPointWithinFiveMillimetres) {
  const Cell cell;
  const JointPlanner planner(cell.world);
  // Over random small joint steps the bound is never exceeded by a link's origin or the tool.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.02, 0.02);
  double worst_ratio = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::VectorXd a = Q(u(rng) * 100, -1.5 + u(rng) * 50, 1.5 + u(rng) * 50, u(rng) * 100, u(rng) * 100, u(rng) * 100);
    Eigen::VectorXd b = a;
    for (int i = 0; i < 6; ++i) b[i] += u(rng);
    const double bound = planner.reach().dot((b - a).cwiseAbs());
    const auto pa = cell.chain.LinkPoses(a), pb = cell.chain.LinkPoses(b);
    for (std::size_t l = 0; l < pa.size(); ++l) {
      worst_ratio = std::max(worst_ratio, (pb[l].translation() - pa[l].translation()).norm() / bound);
    }
  }
  EXPECT_LE(worst_ratio, 1.0);
}

TEST(JointPlanner, TheMotionBoundGrowsWithAHeldPart) {
  Cell cell;
  const JointPlanner planner(cell.world);
  const Eigen::VectorXd bare = planner.reach();
  geometry::TriangleMesh rod;  // A 30 cm rod held along the tool axis.
  rod.vertices = {{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0, 0, 0.3}};
  rod.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  cell.world.SetAttachedPart(std::make_pair(rod, Eigen::Isometry3d::Identity()));
  const Eigen::VectorXd held = planner.reach();
  EXPECT_GT(held[5], bare[5] + 0.2);  // The last joint now swings the rod's far end.
  cell.world.SetAttachedPart(std::nullopt);
  EXPECT_LT((planner.reach() - bare).norm(), 1e-12);
}

TEST(JointPlanner, FailuresAreStatusesThatNameTheCause) {
  const Cell cell;
  const Eigen::VectorXd kLeft = cell.ToolDownAt({0.45, 0.3, 0.25}), kRight = cell.ToolDownAt({0.45, -0.3, 0.25});
  const JointPlanner planner(cell.world);
  const Eigen::VectorXd into_table = cell.ToolDownAt({0.45, 0.3, 0.0});  // The flange on the table.
  Contact contact;
  ASSERT_TRUE(cell.world.InCollision(into_table, &contact));
  JointPath p = planner.Plan(into_table, kRight);
  EXPECT_EQ(p.status, PlanStatus::kStartInCollision);
  EXPECT_NE(p.detail.find("table"), std::string::npos) << p.detail;
  EXPECT_EQ(planner.Plan(kLeft, into_table).status, PlanStatus::kGoalInCollision);
  EXPECT_EQ(planner.Plan(kLeft, Q(0, 0, 4.0, 0, 0, 0)).status, PlanStatus::kOutOfLimits);
  std::atomic<bool> cancel{true};
  EXPECT_EQ(planner.Plan(kLeft, kRight, spec::StopCondition::OnFlag(&cancel)).status, PlanStatus::kCancelled);
  EXPECT_THROW((void)planner.Plan(kLeft, Eigen::VectorXd::Zero(5)), spec::SpecError);
  EXPECT_THROW((void)planner.Plan(kLeft, Q(0, 0, std::nan(""), 0, 0, 0)), spec::SpecError);
  EXPECT_THROW(ParsePlannerKind("astar"), spec::SpecError);
  JointPlannerOptions bad;
  bad.max_point_travel_m = 0;
  EXPECT_THROW(JointPlanner(cell.world, bad), spec::SpecError);
  bad = {};
  bad.max_collision_checks = 0;
  EXPECT_THROW(JointPlanner(cell.world, bad), spec::SpecError);
  // The dense check catches a path through the wall.
  std::string failure;
  EXPECT_EQ(DenseCheck(cell.world, {kLeft, kRight}, 0.001, &failure), -1);
  EXPECT_NE(failure.find("wall"), std::string::npos) << failure;
}

TEST(JointPlanner, APlanIsAFunctionOfTheWorldTheQueryAndTheOptions) {
  const Cell cell;
  const Eigen::VectorXd kLeft = cell.ToolDownAt({0.45, 0.3, 0.25}), kRight = cell.ToolDownAt({0.45, -0.3, 0.25});
  const Eigen::VectorXd kLow = cell.ToolDownAt({0.4, -0.3, 0.1});
  JointPlannerOptions options;
  options.seed = 7;
  const JointPath first = JointPlanner(cell.world, options).Plan(kLeft, kRight);
  ASSERT_EQ(first.status, PlanStatus::kSuccess) << first.detail;
  ASSERT_GE(first.waypoints.size(), 3u) << "the search, not the direct motion, must be tested";
  EXPECT_GT(first.collision_checks, 0);
  // Other searches in between (OMPL's process-wide stream advances) change nothing.
  const JointPlanner planner(cell.world, options);
  ASSERT_EQ(planner.Plan(kRight, kLeft).status, PlanStatus::kSuccess);
  ASSERT_EQ(planner.Plan(kLow, kLeft).status, PlanStatus::kSuccess);
  const JointPath again = planner.Plan(kLeft, kRight);
  ASSERT_EQ(again.status, PlanStatus::kSuccess) << again.detail;
  ASSERT_EQ(again.waypoints.size(), first.waypoints.size());
  for (std::size_t k = 0; k < first.waypoints.size(); ++k) EXPECT_EQ(again.waypoints[k], first.waypoints[k]) << "waypoint " << k;
  EXPECT_EQ(again.collision_checks, first.collision_checks);
  // The shortened path still passes the dense check.
  EXPECT_GT(DenseCheck(cell.world, again.waypoints, 0.001), 0);
}

TEST(JointPlanner, TheSearchEndsAfterItsCollisionChecksNotOnTheClock) {
  const Cell cell;
  const Eigen::VectorXd kLeft = cell.ToolDownAt({0.45, 0.3, 0.25}), kRight = cell.ToolDownAt({0.45, -0.3, 0.25});
  JointPlannerOptions options;
  // RRT (one tree, one extension per step) around the wall in a few hundred checks: too few.
  options.planner = PlannerKind::kRRT;
  options.max_collision_checks = 300;
  options.timeout_s = 1000;
  const JointPlanner planner(cell.world, options);
  const JointPath p = planner.Plan(kLeft, kRight);
  EXPECT_EQ(p.status, PlanStatus::kTimeout);
  EXPECT_NE(p.detail.find("collision checks"), std::string::npos) << p.detail;
  EXPECT_GE(p.collision_checks, 300);
  EXPECT_LT(p.collision_checks, 3000) << "the bound ends the search within one of its steps";
  const JointPath q = planner.Plan(kLeft, kRight);
  EXPECT_EQ(q.collision_checks, p.collision_checks);
}

}  // namespace
}  // namespace binpick::planning
