// Planning (issue 7), the first part: UR5e inverse kinematics from the repo's URDF.
// - BM_UrIk: planning::UrInverseKinematics::Solve (all solutions within the limits, polished on
//   the URDF's kinematics) for 1000 random reachable poses (fixed seed), against
//   BM_UrIk_Baseline: damped least squares on the same chain from the zero configuration (the
//   generic numeric solver, as KDL's LMA), up to 200 iterations, to the same 1e-12 tolerance.
//   Counters: solutions per pose (ours), success_rate (the share of poses solved).
// - BM_UrIkOutOfReach / _Baseline: the same two on 1000 targets 1.2 to 2 m from the base (out of
//   the 0.95 m reach): the time to refuse one.
#include <benchmark/benchmark.h>

#include <random>

#include "planning/robot_model.h"
#include "planning/ur_kinematics.h"

namespace {

using namespace binpick;

const planning::UrInverseKinematics& Ik() {
  static const planning::UrInverseKinematics ik(
      planning::RobotModel::FromUrdfFile(std::string(BINPICK_SOURCE_DIR) + "/data/robots/ur5e/ur5e.urdf")
          .Chain("base_link", "tool0"),
      planning::UrDhParameters::Ur5e());
  return ik;
}

std::vector<Eigen::Isometry3d> Targets(bool reachable) {
  std::mt19937_64 rng(reachable ? 7001 : 7002);
  std::vector<Eigen::Isometry3d> out;
  const auto& chain = Ik().chain();
  for (int k = 0; k < 1000; ++k) {
    if (reachable) {
      Eigen::VectorXd q(6);
      for (int i = 0; i < 6; ++i) q[i] = std::uniform_real_distribution<double>(chain.lower()[i], chain.upper()[i])(rng);
      out.push_back(chain.Forward(q));
    } else {
      std::normal_distribution<double> n(0, 1);
      const Eigen::Vector3d dir = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = dir * std::uniform_real_distribution<double>(1.2, 2.0)(rng);
      X.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
      out.push_back(X);
    }
  }
  return out;
}

bool Dls(const planning::KinematicChain& chain, const Eigen::Isometry3d& target) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  for (int it = 0; it < 200; ++it) {
    const Eigen::Matrix<double, 6, 1> e = planning::PoseError(target, chain.Forward(q));
    if (e.norm() < 1e-12) return chain.WithinLimits(q);
    const auto J = chain.Jacobian(q);
    const double lambda = 1e-2;
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
    q += J.transpose() * A.ldlt().solve(e);
  }
  return false;
}

void Run(benchmark::State& state, bool reachable, bool baseline) {
  const auto targets = Targets(reachable);
  std::size_t k = 0, solved = 0, poses = 0, solutions = 0;
  for (auto _ : state) {
    const Eigen::Isometry3d& t = targets[k++ % targets.size()];
    if (baseline) {
      solved += Dls(Ik().chain(), t);
    } else {
      const auto r = Ik().Solve(t);
      solved += !r.solutions.empty();
      solutions += r.solutions.size();
    }
    ++poses;
  }
  state.counters["success_rate"] = static_cast<double>(solved) / static_cast<double>(poses);
  if (!baseline) state.counters["solutions"] = static_cast<double>(solutions) / static_cast<double>(poses);
}

void BM_UrIk(benchmark::State& s) { Run(s, true, false); }
void BM_UrIk_Baseline(benchmark::State& s) { Run(s, true, true); }
void BM_UrIkOutOfReach(benchmark::State& s) { Run(s, false, false); }
void BM_UrIkOutOfReach_Baseline(benchmark::State& s) { Run(s, false, true); }

BENCHMARK(BM_UrIk)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_UrIk_Baseline)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_UrIkOutOfReach)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_UrIkOutOfReach_Baseline)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
