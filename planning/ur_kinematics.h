#pragma once
/// @file
/// Analytic inverse kinematics of Universal Robots arms (six revolute joints, the UR DH
/// layout): all eight solutions, within the joint limits, each polished by Newton steps on the
/// chain's own URDF forward kinematics so that it agrees with it to machine precision.
///
/// The DH model (UR documentation): T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i) with
/// a = (0, a2, a3, 0, 0, 0), d = (d1, 0, 0, d4, d5, d6), alpha = (pi/2, 0, 0, pi/2, -pi/2, 0).
/// Solution: the wrist centre p5 = p6 - d6 z6 gives q1 (two: shoulder left or right, needs
/// |p5_xy| >= d4); the tool's position along the shoulder axis gives q5 (two: wrist up or down);
/// the tool axes give q6; the planar chain of joints 2-4 gives q3 (two: elbow up or down), q2
/// and q4 (after Hawkins, "Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10").

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/planning/inverse_kinematics.h"
#include "binpick/planning/robot_model.h"

namespace binpick::planning {

struct UrDhParameters {
  double d1 = 0, a2 = 0, a3 = 0, d4 = 0, d5 = 0, d6 = 0;  ///< m
  /// UR5e: d1 0.1625, a2 -0.425, a3 -0.3922, d4 0.1333, d5 0.0997, d6 0.0996.
  static UrDhParameters Ur5e();
  /// The DH chain's flange in its base frame.
  [[nodiscard]] Eigen::Isometry3d Forward(const Eigen::VectorXd& q) const;
};

class UrInverseKinematics final : public InverseKinematics {
 public:
  /// `chain`: a UR arm from its base link to its tool flange. Finds the fixed frames between the
  /// chain's base and tip and the DH ones and checks that the chain is this arm (their forward
  /// kinematics agree within 1e-6 m and rad at random joint values); throws spec::SpecError
  /// otherwise (a chain of the wrong length or shape, other DH parameters).
  UrInverseKinematics(KinematicChain chain, UrDhParameters dh);

  /// Every solution for X_BT (the tip in the base frame) inside the joint limits, each joint
  /// the 2 pi turn of its value nearest `seed` (zeros when not given), sorted by distance to the
  /// seed, duplicates merged. Each agrees with the chain's Forward to 1e-12 m and rad. Throws
  /// spec::SpecError for a non-finite pose or a seed of the wrong size; a target out of reach
  /// is no solution with the reason.
  [[nodiscard]] IkResult Solve(const Eigen::Isometry3d& X_BT, const Eigen::VectorXd* seed = nullptr) const override;

  [[nodiscard]] const KinematicChain& chain() const override { return chain_; }
  /// The DH base in the chain's base frame, and the chain's tip in the DH flange frame.
  [[nodiscard]] const Eigen::Isometry3d& X_BD() const { return X_BD_; }
  [[nodiscard]] const Eigen::Isometry3d& X_FT() const { return X_FT_; }

 private:
  KinematicChain chain_;
  UrDhParameters dh_;
  Eigen::Isometry3d X_BD_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_FT_ = Eigen::Isometry3d::Identity();
};

}  // namespace binpick::planning
