#include "binpick/planning/cartesian_path.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "binpick/module/spec/error.h"
#include "tests/planning/ur5e.h"

namespace binpick::planning {
namespace {

using Cell = testing::Ur5eOnTable;

TEST(StraightLine, MovesTheToolOnALineAndStopsAtTheTable) {
  const Cell cell;
  const JointPlanner planner(cell.world);
  const Eigen::VectorXd home = testing::Ur5eHome();
  const Eigen::Isometry3d X0 = cell.chain.Forward(home);
  Eigen::Isometry3d down = X0;
  down.translation().z() -= 0.15;  // 15 cm along the tool axis (it points down).
  const CartesianPath p = StraightLine(cell.ik, planner, home, down);
  ASSERT_TRUE(p.ok) << p.reason;
  // Thinned from 76 steps of 2 mm; between the kept waypoints the tool stays within 1 mm of the
  // line (joints interpolated, 1000 samples a segment).
  EXPECT_LT(p.waypoints.size(), 20u);
  double at_waypoints = 0, between = 0;
  for (std::size_t k = 0; k < p.waypoints.size(); ++k) {
    const Eigen::Isometry3d X = cell.chain.Forward(p.waypoints[k]);
    at_waypoints = std::max(at_waypoints, (X.translation() - X0.translation()).head<2>().norm());
    at_waypoints = std::max(at_waypoints, Eigen::AngleAxisd(X.linear().transpose() * X0.linear()).angle());
    if (k + 1 == p.waypoints.size()) break;
    for (int s = 0; s <= 1000; ++s) {
      const Eigen::VectorXd q = p.waypoints[k] + (s / 1000.0) * (p.waypoints[k + 1] - p.waypoints[k]);
      between = std::max(between, (cell.chain.Forward(q).translation() - X0.translation()).head<2>().norm());
    }
  }
  std::printf("15 cm down: %zu waypoints, off the line %.2e at them, %.2e m between\n", p.waypoints.size(), at_waypoints,
              between);
  EXPECT_LT(at_waypoints, 1e-9);
  EXPECT_LT(between, 0.0011);
  CartesianOptions all;
  all.max_deviation_m = 0;
  EXPECT_GE(StraightLine(cell.ik, planner, home, down, all).waypoints.size(), 76u);  // 2 mm steps.
  EXPECT_LT((cell.chain.Forward(p.waypoints.back()).translation() - down.translation()).norm(), 1e-9);
  // Through the table: it stops short and says why.
  Eigen::Isometry3d through = X0;
  through.translation().z() = -0.05;
  const CartesianPath q = StraightLine(cell.ik, planner, home, through);
  EXPECT_FALSE(q.ok);
  EXPECT_NE(q.reason.find("collision"), std::string::npos) << q.reason;
  EXPECT_GT(q.fraction, 0.5);
  EXPECT_LT(q.fraction, 1.0);
  EXPECT_GE(cell.chain.Forward(q.waypoints.back()).translation().z(), 0.0);
  // Out of reach: stops where IK ends.
  Eigen::Isometry3d far = X0;
  far.translation().x() += 1.0;
  const CartesianPath r = StraightLine(cell.ik, planner, home, far);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("no IK"), std::string::npos) << r.reason;
  // Bad input.
  EXPECT_THROW(StraightLine(cell.ik, planner, Eigen::VectorXd::Zero(5), down), spec::SpecError);
  CartesianOptions bad;
  bad.step_m = 0;
  EXPECT_THROW(StraightLine(cell.ik, planner, home, down, bad), spec::SpecError);
}

}  // namespace
}  // namespace binpick::planning
