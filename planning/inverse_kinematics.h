#pragma once
/// @file
/// Inverse kinematics of a serial chain: the interface planning uses, and a numeric solver for
/// any chain (the UR arms have an analytic one, ur_kinematics.h).
///
/// NumericInverseKinematics: Levenberg-Marquardt steps on the 6-vector pose error (position,
/// rotation as angle-axis) with the chain's geometric Jacobian, the damping adapted per step
/// (halved after a step that lowers the error, raised fourfold and the step undone after one
/// that does not), joints clamped to their limits; from the seed first, then from random
/// configurations within the limits (a fixed sequence per call, so results are repeatable).
/// A target farther from the first joint than the chain can stretch is refused before any
/// iteration.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/planning/robot_model.h"

namespace binpick::planning {

struct IkResult {
  std::vector<Eigen::VectorXd> solutions;  ///< Nearest to the seed first.
  std::string reason;                      ///< Why there is none (empty when there are).
};

class InverseKinematics {
 public:
  virtual ~InverseKinematics() = default;
  /// Solutions for X_BT (the tip in the chain's base frame) within the joint limits, nearest
  /// `seed` first (zeros when not given). Throws spec::SpecError for a non-finite pose or a seed
  /// of the wrong size; no solution is a result with the reason.
  [[nodiscard]] virtual IkResult Solve(const Eigen::Isometry3d& X_BT, const Eigen::VectorXd* seed = nullptr) const = 0;
  [[nodiscard]] virtual const KinematicChain& chain() const = 0;
};

struct NumericIkOptions {
  double tolerance = 1e-10;  ///< Pose error norm (m and rad together) to accept.
  int max_iterations = 100;  ///< Per attempt.
  int attempts = 40;         ///< The seed, then random restarts.
  int max_solutions = 4;     ///< Stop after this many distinct ones.
  std::uint64_t seed = 7;    ///< Of the restarts' random configurations.
  void Validate() const;
};

class NumericInverseKinematics final : public InverseKinematics {
 public:
  /// Throws spec::SpecError for bad options or a chain without joints.
  explicit NumericInverseKinematics(KinematicChain chain, NumericIkOptions options = {});
  [[nodiscard]] IkResult Solve(const Eigen::Isometry3d& X_BT, const Eigen::VectorXd* seed = nullptr) const override;
  [[nodiscard]] const KinematicChain& chain() const override { return chain_; }
  /// The farthest the tip can be from the first joint's origin (an upper bound), m.
  [[nodiscard]] double reach() const { return reach_; }

 private:
  KinematicChain chain_;
  NumericIkOptions options_;
  Eigen::Vector3d first_joint_B_ = Eigen::Vector3d::Zero();
  double reach_ = 0;
};

/// The 6-vector error (position, rotation as angle-axis) between two poses, as X_target * X^-1.
Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& X_target, const Eigen::Isometry3d& X);

}  // namespace binpick::planning
