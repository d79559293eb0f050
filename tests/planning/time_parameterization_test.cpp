#include "planning/time_parameterization.h"

#include <gtest/gtest.h>

#include "module/spec/error.h"
#include "tests/planning/ur5e.h"

namespace binpick::planning {
namespace {

TEST(TimeParameterize, StaysWithinJointAndToolSpeedLimits) {
  const testing::Ur5eArm arm;
  Eigen::VectorXd a = testing::Ur5eHome(), b = a, c = a;
  b[0] += 1.2;
  b[1] += 0.3;
  c[0] -= 0.4;
  c[2] -= 0.5;
  c[4] += 0.8;
  TimingLimits limits;
  for (double tcp : {0.25, 1.0}) {
    limits.max_tcp_speed_mps = tcp;
    const Trajectory traj = TimeParameterize(arm.chain, {a, b, c}, limits);
    ASSERT_GT(traj.duration(), 0);
    EXPECT_LT((traj.Position(0) - a).norm(), 1e-12);
    EXPECT_LT((traj.Position(traj.duration()) - c).norm(), 1e-12);
    EXPECT_LT((traj.Position(traj.times()[1]) - b).norm(), 1e-9);
    EXPECT_LT(traj.Velocity(traj.times()[1]).norm(), 1e-9);  // At rest at each waypoint.
    const Eigen::VectorXd v_max = arm.chain.max_velocity();
    double worst_v = 0, worst_a = 0, worst_tcp = 0;
    const double dt = 1e-3;
    for (double t = dt; t < traj.duration() - dt; t += dt) {
      const Eigen::VectorXd v = traj.Velocity(t);
      worst_v = std::max(worst_v, (v.cwiseAbs().array() / v_max.array()).maxCoeff());
      worst_a = std::max(worst_a, ((traj.Velocity(t + dt) - v) / dt).cwiseAbs().maxCoeff() / limits.default_acceleration);
      const Eigen::Vector3d p0 = arm.chain.Forward(traj.Position(t)).translation();
      const Eigen::Vector3d p1 = arm.chain.Forward(traj.Position(t + dt)).translation();
      worst_tcp = std::max(worst_tcp, (p1 - p0).norm() / dt / tcp);
    }
    std::printf("tcp limit %.2f m/s: %.2f s; peaks at %.3f of the joint speed, %.3f of the acceleration, %.3f of the tool speed\n",
                tcp, traj.duration(), worst_v, worst_a, worst_tcp);
    EXPECT_LE(worst_v, 1.0 + 1e-6);
    EXPECT_LE(worst_a, 1.0 + 1e-3);
    EXPECT_LE(worst_tcp, 1.0 + 1e-3);
    EXPECT_GT(worst_tcp, 0.5);  // The tool limit is what binds at 0.25 m/s...
  }
}

TEST(TimeParameterize, BadInputGetsClearErrors) {
  const testing::Ur5eArm arm;
  EXPECT_THROW(TimeParameterize(arm.chain, {}), spec::SpecError);
  EXPECT_THROW(TimeParameterize(arm.chain, {Eigen::VectorXd::Zero(5)}), spec::SpecError);
  Eigen::VectorXd nan = Eigen::VectorXd::Zero(6);
  nan[1] = std::nan("");
  EXPECT_THROW(TimeParameterize(arm.chain, {nan}), spec::SpecError);
  TimingLimits bad;
  bad.max_tcp_speed_mps = 0;
  EXPECT_THROW(TimeParameterize(arm.chain, {Eigen::VectorXd::Zero(6)}, bad), spec::SpecError);
  const Trajectory still = TimeParameterize(arm.chain, {Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(6)});
  EXPECT_EQ(still.duration(), 0.0);
}

}  // namespace
}  // namespace binpick::planning
