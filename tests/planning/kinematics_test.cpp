#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <random>

#include "binpick/module/spec/error.h"
#include "binpick/geometry/errors.h"
#include "binpick/planning/robot_model.h"
#include "binpick/planning/ur_kinematics.h"
#include "tests/planning/ur5e.h"

namespace binpick::planning {
namespace {

const RobotModel& Ur5e() {
  static const testing::Ur5eArm arm;
  return arm.model;
}

TEST(RobotModel, ReadsTheUr5eUrdf) {
  const RobotModel& m = Ur5e();
  EXPECT_EQ(m.name(), "ur5e");
  EXPECT_EQ(m.root_link(), "base_link");
  const KinematicChain chain = m.Chain("base_link", "tool0");
  ASSERT_EQ(chain.dof(), 6);
  EXPECT_EQ(chain.joints()[0].name, "shoulder_pan_joint");
  EXPECT_EQ(chain.joints()[5].name, "wrist_3_joint");
  EXPECT_DOUBLE_EQ(chain.upper()[2], M_PI);  // The elbow: +-180 deg.
  EXPECT_DOUBLE_EQ(chain.max_velocity()[0], M_PI);
  const Link& upper_arm = m.link("upper_arm_link");
  ASSERT_EQ(upper_arm.collision.size(), 1u);
  EXPECT_EQ(upper_arm.collision[0].kind, CollisionShape::Kind::kMesh);
  EXPECT_NE(upper_arm.collision[0].mesh_path.find("data/robots/ur5e/collision/upperarm.stl"), std::string::npos);
  // Zero pose: the arm stretched out along the DH base's -x (a2 + a3 < 0), which is base_link's
  // +x (base_link is the DH base turned by pi).
  const Eigen::Isometry3d X = chain.Forward(Eigen::VectorXd::Zero(6));
  EXPECT_NEAR(X.translation().x(), 0.425 + 0.3922, 1e-9);
  EXPECT_NEAR(X.translation().y(), 0.1333 + 0.0996, 1e-9);
  EXPECT_NEAR(X.translation().z(), 0.1625 - 0.0997, 1e-9);
}

TEST(RobotModel, ForwardKinematicsAgreesWithThePublicDhParameters) {
  const KinematicChain chain = Ur5e().Chain("base_link", "tool0");
  const UrDhParameters dh = UrDhParameters::Ur5e();
  const Eigen::Isometry3d X_BD(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));  // UR's base frame.
  std::mt19937_64 rng(11);
  double worst_p = 0, worst_r = 0;
  for (int k = 0; k < 1000; ++k) {
    const Eigen::VectorXd q = testing::RandomJoints(chain, rng);
    const Eigen::Isometry3d dh_flange = X_BD * dh.Forward(q);
    const Eigen::Isometry3d urdf_tool0 = chain.Forward(q);
    worst_p = std::max(worst_p, (dh_flange.translation() - urdf_tool0.translation()).norm());
    worst_r = std::max(worst_r, Eigen::AngleAxisd(dh_flange.linear().transpose() * urdf_tool0.linear()).angle());
  }
  std::printf("URDF tool0 vs DH flange over 1000 configurations: %.2e m, %.2e rad\n", worst_p, worst_r);
  EXPECT_LT(worst_p, 1e-8);  // The calibrated origins carry 1e-11 m offsets and pi/2 to 9 digits.
  EXPECT_LT(worst_r, 1e-8);
}

TEST(RobotModel, JacobianMatchesFiniteDifferences) {
  const KinematicChain chain = Ur5e().Chain("base_link", "tool0");
  std::mt19937_64 rng(12);
  const Eigen::VectorXd q = testing::RandomJoints(chain, rng);
  const auto J = chain.Jacobian(q);
  for (int i = 0; i < 6; ++i) {
    Eigen::VectorXd dq = Eigen::VectorXd::Zero(6);
    dq[i] = 1e-7;
    const Eigen::Matrix<double, 6, 1> numeric = PoseError(chain.Forward(q + dq), chain.Forward(q)) / 1e-7;
    EXPECT_LT((numeric - J.col(i)).norm(), 1e-5) << "joint " << i;
  }
}

TEST(UrInverseKinematics, AgreesWithForwardKinematicsOverTenThousandPoses) {
  const UrInverseKinematics ik(Ur5e().Chain("base_link", "tool0"), UrDhParameters::Ur5e());
  const KinematicChain& chain = ik.chain();
  std::mt19937_64 rng(13);
  double worst = 0;
  int found_original = 0, total_solutions = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 10000; ++k) {
    const Eigen::VectorXd q = testing::RandomJoints(chain, rng);
    const Eigen::Isometry3d target = chain.Forward(q);
    const IkResult r = ik.Solve(target, &q);
    ASSERT_FALSE(r.solutions.empty()) << r.reason << " at q = " << q.transpose();
    total_solutions += static_cast<int>(r.solutions.size());
    for (const Eigen::VectorXd& s : r.solutions) {
      worst = std::max(worst, PoseError(target, chain.Forward(s)).norm());
      EXPECT_TRUE(chain.WithinLimits(s));
    }
    found_original += (r.solutions.front() - q).norm() < 1e-6;
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / 10000;
  std::printf("10000 poses: worst FK(IK) error %.2e, %.2f solutions per pose, the original first in %d, %.1f us per solve\n",
              worst, total_solutions / 10000.0, found_original, us);
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(found_original, 10000);  // Seeded with it, the configuration that made the pose comes first.
  EXPECT_GT(total_solutions, 10000 * 6);  // Usually all 8 (some fall outside the elbow's limits).
}

TEST(UrInverseKinematics, FindsAllEightSolutionsWhereThereAreEight) {
  const UrInverseKinematics ik(Ur5e().Chain("base_link", "tool0"), UrDhParameters::Ur5e());
  // Shoulder left/right x elbow up/down x wrist flipped or not: all eight reach this pose. (Not
  // every pose has eight: flipping the wrist moves wrist 1, which the elbow may then not reach.)
  Eigen::VectorXd q(6);
  q << 0.5, -1.5, 1.5, -1.5, -1.5, 0.0;
  const IkResult r = ik.Solve(ik.chain().Forward(q));
  EXPECT_EQ(r.solutions.size(), 8u);
  for (std::size_t i = 0; i < r.solutions.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) EXPECT_GT((r.solutions[i] - r.solutions[j]).norm(), 1e-3);
  }
}

TEST(UrInverseKinematics, RefusesTargetsOutOfReachWithTheReason) {
  const UrInverseKinematics ik(Ur5e().Chain("base_link", "tool0"), UrDhParameters::Ur5e());
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(2.0, 0.5, 0.3);
  const IkResult r = ik.Solve(far);
  EXPECT_TRUE(r.solutions.empty());
  EXPECT_NE(r.reason.find("out of reach"), std::string::npos) << r.reason;
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();  // Wrist centre on the base axis.
  inside.translation() = Eigen::Vector3d(0, 0, 0.5 + 0.0996);
  inside.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_TRUE(ik.Solve(inside).solutions.empty());
  EXPECT_FALSE(ik.Solve(inside).reason.empty());
}

TEST(Planning, BadInputGetsClearErrors) {
  EXPECT_THROW(RobotModel::FromUrdfFile("/nonexistent/robot.urdf"), geometry::GeometryError);
  EXPECT_THROW(RobotModel::FromUrdfString("not xml", "."), geometry::GeometryError);
  EXPECT_THROW(RobotModel::FromUrdfString("<robot name='r'><link name='a'/><joint name='j' type='revolute'>"
                                          "<parent link='a'/><child link='missing'/></joint></robot>", "."),
               geometry::GeometryError);
  try {
    (void)RobotModel::FromUrdfString("<robot name='r'><link name='a'><collision><geometry><mesh "
                                     "filename='package://x/m.stl'/></geometry></collision></link></robot>", ".", "r.urdf");
    FAIL() << "package:// was accepted";
  } catch (const geometry::GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("package://"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RobotModel::FromUrdfString("<robot name='r'><link name='a'/><link name='b'/><joint name='j' "
                                          "type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
                                          "<limit lower='1' upper='-1' velocity='1' effort='1'/></joint></robot>", "."),
               geometry::GeometryError);
  try {
    (void)Ur5e().Chain("base_link", "gripper_link");
    FAIL() << "an unknown link was accepted";
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown link 'gripper_link' (known: base_link"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Ur5e().Chain("tool0", "base_link"), spec::SpecError);  // Not below it.
  const KinematicChain chain = Ur5e().Chain("base_link", "tool0");
  EXPECT_THROW((void)chain.Forward(Eigen::VectorXd::Zero(5)), spec::SpecError);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[3] = std::nan("");
  EXPECT_THROW((void)chain.Forward(q), spec::SpecError);
  q[3] = 0;
  q[2] = 4.0;  // The elbow's limit is pi.
  try {
    chain.CheckLimits(q);
    FAIL() << "a joint out of its limits was accepted";
  } catch (const spec::SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("elbow_joint"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(chain.WithinLimits(q));
  const UrInverseKinematics ik(chain, UrDhParameters::Ur5e());
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose.translation().x() = std::nan("");
  EXPECT_THROW((void)ik.Solve(nan_pose), spec::SpecError);
  UrDhParameters wrong = UrDhParameters::Ur5e();
  wrong.a2 = -0.6;  // A UR10's upper arm.
  EXPECT_THROW(UrInverseKinematics(chain, wrong), spec::SpecError);
  EXPECT_THROW(UrInverseKinematics(Ur5e().Chain("base_link", "wrist_2_link"), UrDhParameters::Ur5e()), spec::SpecError);
}

}  // namespace
}  // namespace binpick::planning
