#include "planning/cartesian_path.h"

#include <gtest/gtest.h>

#include "module/spec/error.h"
#include "tests/planning/ur5e.h"

namespace binpick::planning {
namespace {

struct Cell : testing::Ur5eArm {
  CollisionWorld world{model, chain, Eigen::Isometry3d::Identity()};
  UrInverseKinematics ik{chain, UrDhParameters::Ur5e()};
  Cell() {
    world.AddBox("table", Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.05)), {2.0, 2.0, 0.1});
    world.Allow("base_link_inertia", "table");
  }
};

TEST(StraightLine, MovesTheToolOnALineAndStopsAtTheTable) {
  const Cell cell;
  const JointPlanner planner(cell.world);
  const Eigen::VectorXd home = testing::Ur5eHome();
  const Eigen::Isometry3d X0 = cell.chain.Forward(home);
  Eigen::Isometry3d down = X0;
  down.translation().z() -= 0.15;  // 15 cm along the tool axis (it points down).
  const CartesianPath p = StraightLine(cell.ik, planner, home, down);
  ASSERT_TRUE(p.ok) << p.reason;
  EXPECT_GE(p.waypoints.size(), 76u);  // 2 mm steps.
  double off_line = 0;
  for (const auto& q : p.waypoints) {
    const Eigen::Isometry3d X = cell.chain.Forward(q);
    off_line = std::max(off_line, (X.translation() - X0.translation()).head<2>().norm());
    off_line = std::max(off_line, Eigen::AngleAxisd(X.linear().transpose() * X0.linear()).angle());
  }
  EXPECT_LT(off_line, 1e-9);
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
