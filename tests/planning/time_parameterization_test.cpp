#include "binpick/planning/time_parameterization.h"

#include <gtest/gtest.h>

#include "binpick/module/spec/error.h"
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

TEST(TimeParameterize, PassesShallowCornersAtSpeedAndStopsAtSharpOnes) {
  const testing::Ur5eArm arm;
  const Eigen::VectorXd a = testing::Ur5eHome();
  Eigen::VectorXd step(6);
  step << 0.2, 0.1, -0.1, 0.05, 0.1, 0.0;
  Eigen::VectorXd bend = step;
  bend[5] = 0.01;  // A turn of about 2 degrees.
  Eigen::VectorXd sharp = step;
  sharp[0] = -0.2;  // A turn of more than 90 degrees.
  TimingLimits stop, pass;  // The module's non-collaborative limits, where the stops dominate.
  for (TimingLimits* l : {&stop, &pass}) {
    l->max_tcp_speed_mps = 1.0;
    l->default_acceleration = 5.0;
  }
  pass.pass_corner_deg = 5;
  const std::vector<Eigen::VectorXd> shallow = {a, a + step, a + step + bend, a + step + bend + step};
  const Trajectory stopping = TimeParameterize(arm.chain, shallow, stop);
  const Trajectory passing = TimeParameterize(arm.chain, shallow, pass);
  EXPECT_LT(passing.duration(), 0.8 * stopping.duration());
  ASSERT_EQ(passing.times().size(), shallow.size());
  for (std::size_t k = 0; k < shallow.size(); ++k) {
    EXPECT_LT((passing.Position(passing.times()[k]) - shallow[k]).norm(), 1e-9) << k;
  }
  EXPECT_GT(passing.Velocity(passing.times()[1]).norm(), 0.1);  // Not at rest at the waypoint.
  EXPECT_LT(passing.Velocity(passing.duration()).norm(), 1e-9);
  // On the path between waypoints, within the joint speed limits.
  const Eigen::VectorXd v_max = arm.chain.max_velocity();
  for (double t = 0; t <= passing.duration(); t += 1e-3) {
    EXPECT_LE((passing.Velocity(t).cwiseAbs().array() / v_max.array()).maxCoeff(), 1.0 + 1e-6);
  }
  const Trajectory cornered = TimeParameterize(arm.chain, {a, a + step, a + step + sharp}, pass);
  EXPECT_LT(cornered.Velocity(cornered.times()[1]).norm(), 1e-9);  // Sharp: at rest there.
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
