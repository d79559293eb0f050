#include "binpick/planning/inverse_kinematics.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <random>

#include "binpick/module/spec/error.h"
#include "binpick/planning/robot_model.h"
#include "binpick/planning/ur_kinematics.h"
#include "tests/planning/ur5e.h"

namespace binpick::planning {
namespace {

// A seven-joint arm that is no UR (the layout of a KUKA iiwa: z, y, z, y, z, y, z, 1.3 m
// stretched), written here so that the solver is tested on a chain the analytic IK cannot
// solve; joint limits in the iiwa's manner (+-170, +-120 deg ...).
const char* kSevenJoint = R"(<?xml version="1.0"?>
<robot name="seven">
  <link name="base"/> <link name="l1"/> <link name="l2"/> <link name="l3"/> <link name="l4"/>
  <link name="l5"/> <link name="l6"/> <link name="l7"/> <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.15"/>
    <axis xyz="0 0 1"/><limit lower="-2.96" upper="2.96" velocity="1.7" effort="100"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.19"/>
    <axis xyz="0 1 0"/><limit lower="-2.09" upper="2.09" velocity="1.7" effort="100"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.21"/>
    <axis xyz="0 0 1"/><limit lower="-2.96" upper="2.96" velocity="1.7" effort="100"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0 0 0.19"/>
    <axis xyz="0 -1 0"/><limit lower="-2.09" upper="2.09" velocity="2.2" effort="100"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0 0 0.21"/>
    <axis xyz="0 0 1"/><limit lower="-2.96" upper="2.96" velocity="2.2" effort="100"/></joint>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><origin xyz="0 0 0.19"/>
    <axis xyz="0 1 0"/><limit lower="-2.09" upper="2.09" velocity="3.1" effort="100"/></joint>
  <joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/><origin xyz="0 0 0.081"/>
    <axis xyz="0 0 1"/><limit lower="-3.05" upper="3.05" velocity="3.1" effort="100"/></joint>
  <joint name="flange" type="fixed"><parent link="l7"/><child link="tool"/><origin xyz="0 0.02 0.07" rpy="0 0.3 0"/></joint>
</robot>)";

KinematicChain SevenJoint() {
  static const RobotModel model = RobotModel::FromUrdfString(kSevenJoint, ".", "seven.urdf");
  return model.Chain("base", "tool");
}

TEST(NumericInverseKinematics, SolvesASevenJointArmToTheTolerance) {
  const KinematicChain chain = SevenJoint();
  ASSERT_EQ(chain.dof(), 7);
  const NumericInverseKinematics ik(chain);
  std::mt19937_64 rng(20261213);
  int solved = 0, seeded_first = 0;
  double worst = 0;
  constexpr int kPoses = 500;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < kPoses; ++k) {
    const Eigen::VectorXd q = testing::RandomJoints(chain, rng);
    const Eigen::Isometry3d X = chain.Forward(q);
    const Eigen::VectorXd seed = testing::RandomJoints(chain, rng);  // Far from q: the restarts must find it.
    const IkResult r = ik.Solve(X, &seed);
    if (r.solutions.empty()) continue;
    ++solved;
    for (const auto& s : r.solutions) {
      EXPECT_TRUE(chain.WithinLimits(s));
      worst = std::max(worst, PoseError(X, chain.Forward(s)).norm());
    }
    // Seeded next to the answer, the answer comes back first.
    const Eigen::VectorXd near = q + Eigen::VectorXd::Constant(7, 1e-3);
    const IkResult r2 = ik.Solve(X, &near);
    if (!r2.solutions.empty() && (r2.solutions.front() - q).cwiseAbs().maxCoeff() < 1e-3) ++seeded_first;
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("seven joints: %d/%d solved from far seeds, %d/%d seeded near come back first, worst error %.2g, %.2f ms per pair\n",
              solved, kPoses, seeded_first, kPoses, worst, ms / kPoses);
  EXPECT_GE(solved, kPoses * 99 / 100);
  EXPECT_GE(seeded_first, kPoses * 99 / 100);
  EXPECT_LT(worst, 1e-9);
}

TEST(NumericInverseKinematics, AgreesWithTheAnalyticUrSolver) {
  const testing::Ur5eArm arm;
  const NumericInverseKinematics numeric(arm.chain);
  const UrInverseKinematics analytic(arm.chain, UrDhParameters::Ur5e());
  std::mt19937_64 rng(77);
  int found = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = testing::RandomJoints(arm.chain, rng);
    const Eigen::Isometry3d X = arm.chain.Forward(q);
    const IkResult n = numeric.Solve(X);
    const IkResult a = analytic.Solve(X);
    ASSERT_FALSE(a.solutions.empty());
    if (n.solutions.empty()) continue;
    ++found;
    // Every numeric solution is one of the analytic ones (joint values equal up to 2 pi turns).
    for (const auto& s : n.solutions) {
      bool match = false;
      for (const auto& t : a.solutions) {
        Eigen::VectorXd d = s - t;
        for (int i = 0; i < 6; ++i) d[i] = std::remainder(d[i], 2 * M_PI);
        match = match || d.cwiseAbs().maxCoeff() < 1e-6;
      }
      EXPECT_TRUE(match) << s.transpose();
    }
  }
  EXPECT_GE(found, 198);
}

TEST(NumericInverseKinematics, RefusesOutOfReachAndBadInput) {
  const KinematicChain chain = SevenJoint();
  const NumericInverseKinematics ik(chain);
  EXPECT_NEAR(ik.reach(), 0.19 + 0.21 + 0.19 + 0.21 + 0.19 + 0.081 + std::hypot(0.02, 0.07), 1e-9);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(2.0, 0, 0.5);
  const auto t0 = std::chrono::steady_clock::now();
  const IkResult r = ik.Solve(far);
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r.solutions.empty());
  EXPECT_NE(r.reason.find("out of reach"), std::string::npos) << r.reason;
  std::printf("out of reach refused in %.1f us: %s\n", us, r.reason.c_str());
  Eigen::Isometry3d nan = Eigen::Isometry3d::Identity();
  nan.translation().x() = std::nan("");
  EXPECT_THROW((void)ik.Solve(nan), spec::SpecError);
  const Eigen::VectorXd short_seed = Eigen::VectorXd::Zero(3);
  EXPECT_THROW((void)ik.Solve(Eigen::Isometry3d::Identity(), &short_seed), spec::SpecError);
  NumericIkOptions bad;
  bad.attempts = 0;
  EXPECT_THROW(NumericInverseKinematics(chain, bad), spec::SpecError);
  // A reachable position in an orientation the wrist cannot take within its limits is no
  // solution, with the reason.
  NumericIkOptions few;
  few.attempts = 3;
  const NumericInverseKinematics quick(chain, few);
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() = Eigen::Vector3d(0, 0, 0.16);  // Inside the first link.
  const IkResult r3 = quick.Solve(inside);
  EXPECT_TRUE(r3.solutions.empty());
  EXPECT_NE(r3.reason.find("no solution"), std::string::npos) << r3.reason;
}

}  // namespace
}  // namespace binpick::planning
