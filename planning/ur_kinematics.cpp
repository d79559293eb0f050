#include "binpick/planning/ur_kinematics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "binpick/module/spec/error.h"

namespace binpick::planning {

namespace {

constexpr double kAlpha[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};

Eigen::Isometry3d DhLink(double theta, double d, double a, double alpha) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  T.translate(Eigen::Vector3d(a, 0, d));
  T.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  return T;
}

}  // namespace

UrDhParameters UrDhParameters::Ur5e() { return {0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996}; }

Eigen::Isometry3d UrDhParameters::Forward(const Eigen::VectorXd& q) const {
  const double d[6] = {d1, 0, 0, d4, d5, d6};
  const double a[6] = {0, a2, a3, 0, 0, 0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) T = T * DhLink(q[i], d[i], a[i], kAlpha[i]);
  return T;
}

UrInverseKinematics::UrInverseKinematics(KinematicChain chain, UrDhParameters dh) : chain_(std::move(chain)), dh_(dh) {
  if (chain_.dof() != 6) {
    throw spec::SpecError("chain", "a UR arm has 6 joints; the chain " + chain_.base() + " to " + chain_.tip() + " has " +
                                       std::to_string(chain_.dof()));
  }
  for (const Joint& j : chain_.joints()) {
    if (j.type == JointType::kPrismatic) throw spec::SpecError("chain", "joint '" + j.name + "' is prismatic");
  }
  // X_chain(q) = X_BD * DH(q) * X_FT. The DH base turns about the first axis relative to the
  // chain's base (UR's "base" is base_link turned by pi); try the turns that UR descriptions use,
  // take X_FT from q = 0 and keep the pair that holds at random joint values.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  bool found = false;
  double worst = 0;
  for (double turn : {M_PI, 0.0, M_PI / 2, -M_PI / 2}) {
    const Eigen::Isometry3d X_BD(Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()));
    const Eigen::Isometry3d X_FT = dh_.Forward(zero).inverse() * X_BD.inverse() * chain_.Forward(zero);
    double err = 0;
    for (int k = 0; k < 20; ++k) {
      Eigen::VectorXd q(6);
      for (int i = 0; i < 6; ++i) q[i] = angle(rng);
      err = std::max(err, PoseError(chain_.Forward(q), X_BD * dh_.Forward(q) * X_FT).norm());
    }
    if (err < 1e-6) {
      X_BD_ = X_BD;
      X_FT_ = X_FT;
      found = true;
      break;
    }
    worst = std::max(worst, err);
  }
  if (!found) {
    throw spec::SpecError("chain", "the chain " + chain_.base() + " to " + chain_.tip() +
                                       " is not a UR arm with these DH parameters (forward kinematics differ by up to " +
                                       std::to_string(worst) + ")");
  }
}

IkResult UrInverseKinematics::Solve(const Eigen::Isometry3d& X_BT, const Eigen::VectorXd* seed) const {
  if (!X_BT.matrix().allFinite()) throw spec::SpecError("X_BT", "target pose is not finite");
  Eigen::VectorXd centre = Eigen::VectorXd::Zero(6);
  if (seed != nullptr) {
    if (seed->size() != 6 || !seed->allFinite()) throw spec::SpecError("seed", "needs 6 finite joint values");
    centre = *seed;
  }
  IkResult result;
  const Eigen::Isometry3d T = X_BD_.inverse() * X_BT * X_FT_.inverse();  // DH flange in DH base.
  const Eigen::Vector3d p6 = T.translation();
  const Eigen::Vector3d x6 = T.linear().col(0), y6 = T.linear().col(1), z6 = T.linear().col(2);
  const Eigen::Vector3d p5 = p6 - dh_.d6 * z6;
  const double r = std::hypot(p5.x(), p5.y());
  if (r < std::abs(dh_.d4) - 1e-12) {
    result.reason = "out of reach: the wrist centre is " + std::to_string(r) + " m from the base axis, closer than d4 = " +
                    std::to_string(std::abs(dh_.d4)) + " m";
    return result;
  }
  // Farther than the stretched arm can reach: refuse before any trigonometry.
  const double shoulder_to_wrist = (p5 - Eigen::Vector3d(0, 0, dh_.d1)).norm();
  const double reach = std::abs(dh_.a2) + std::abs(dh_.a3) + std::abs(dh_.d4) + 1e-9;
  if (shoulder_to_wrist > reach) {
    result.reason = "out of reach: the wrist centre is " + std::to_string(shoulder_to_wrist) +
                    " m from the shoulder, the arm reaches at most " + std::to_string(reach) + " m";
    return result;
  }
  const double psi = std::atan2(p5.y(), p5.x());
  const double phi = std::acos(std::clamp(dh_.d4 / r, -1.0, 1.0));
  const double d[6] = {dh_.d1, 0, 0, dh_.d4, dh_.d5, dh_.d6};
  const double a[6] = {0, dh_.a2, dh_.a3, 0, 0, 0};
  std::vector<Eigen::VectorXd> raw;
  bool planar_out_of_reach = false;
  for (double q1 : {psi + phi + M_PI / 2, psi - phi + M_PI / 2}) {
    const double s1 = std::sin(q1), c1 = std::cos(q1);
    const Eigen::Vector3d n(s1, -c1, 0);  // The axis of joints 2 to 4.
    const double c5 = std::clamp((p6.dot(n) - dh_.d4) / dh_.d6, -1.0, 1.0);
    for (double q5 : {std::acos(c5), -std::acos(c5)}) {
      const double s5 = std::sin(q5);
      double q6 = centre[5];  // Wrist singularity: any q6; keep the seed's.
      if (std::abs(s5) > 1e-10) q6 = std::atan2(-y6.dot(n) / s5, x6.dot(n) / s5);
      const Eigen::Isometry3d T01 = DhLink(q1, d[0], a[0], kAlpha[0]);
      const Eigen::Isometry3d T46 = DhLink(q5, d[4], a[4], kAlpha[4]) * DhLink(q6, d[5], a[5], kAlpha[5]);
      const Eigen::Isometry3d T14 = T01.inverse() * T * T46.inverse();
      const double x = T14.translation().x(), y = T14.translation().y();
      const double c3 = (x * x + y * y - dh_.a2 * dh_.a2 - dh_.a3 * dh_.a3) / (2 * dh_.a2 * dh_.a3);
      if (std::abs(c3) > 1 + 1e-12) {
        planar_out_of_reach = true;
        continue;
      }
      const double a3c = std::acos(std::clamp(c3, -1.0, 1.0));
      for (double q3 : {a3c, -a3c}) {
        const double q2 = std::atan2(y, x) - std::atan2(dh_.a3 * std::sin(q3), dh_.a2 + dh_.a3 * std::cos(q3));
        const double q234 = std::atan2(T14.linear()(1, 0), T14.linear()(0, 0));
        Eigen::VectorXd q(6);
        q << q1, q2, q3, q234 - q2 - q3, q5, q6;
        raw.push_back(q);
      }
    }
  }
  // Into the limits (the 2 pi turn nearest the seed), polished on the chain's own kinematics.
  const Eigen::VectorXd lo = chain_.lower(), hi = chain_.upper();
  int outside_limits = 0;
  for (Eigen::VectorXd q : raw) {
    bool ok = true;
    for (int i = 0; i < 6 && ok; ++i) {
      double best = std::numeric_limits<double>::quiet_NaN();
      for (int k = -3; k <= 3; ++k) {
        const double v = q[i] + 2 * M_PI * k;
        if (v < lo[i] || v > hi[i]) continue;
        if (std::isnan(best) || std::abs(v - centre[i]) < std::abs(best - centre[i])) best = v;
      }
      ok = !std::isnan(best);
      q[i] = best;
    }
    if (!ok) {
      ++outside_limits;
      continue;
    }
    Eigen::Matrix<double, 6, 1> e = PoseError(X_BT, chain_.Forward(q));
    for (int it = 0; it < 5 && e.norm() > 1e-14; ++it) {
      q += chain_.Jacobian(q).colPivHouseholderQr().solve(e);
      e = PoseError(X_BT, chain_.Forward(q));
    }
    if (e.norm() > 1e-12 || !chain_.WithinLimits(q)) {
      ++outside_limits;
      continue;
    }
    const bool duplicate = std::any_of(result.solutions.begin(), result.solutions.end(),
                                       [&q](const Eigen::VectorXd& s) { return (s - q).norm() < 1e-9; });
    if (!duplicate) result.solutions.push_back(q);
  }
  std::sort(result.solutions.begin(), result.solutions.end(), [&centre](const Eigen::VectorXd& a_, const Eigen::VectorXd& b_) {
    return (a_ - centre).norm() < (b_ - centre).norm();
  });
  if (result.solutions.empty()) {
    result.reason = planar_out_of_reach && raw.empty()
                        ? "out of reach: the elbow cannot stretch or fold to the wrist centre"
                        : std::to_string(outside_limits) + " solutions, none within the joint limits";
  }
  return result;
}

}  // namespace binpick::planning
