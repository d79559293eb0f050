#pragma once
// The repo's UR5e for the planning tests: its model, the base_link-to-tool0 chain, the upright
// home configuration; random joint values for any chain.

#include <random>
#include <string>

#include "binpick/geometry/mesh.h"
#include "binpick/planning/collision_world.h"
#include "binpick/planning/robot_model.h"
#include "binpick/planning/ur_kinematics.h"

namespace binpick::testing {

inline const std::string kUr5eUrdf = std::string(BINPICK_SOURCE_DIR) + "/data/robots/ur5e/ur5e.urdf";

struct Ur5eArm {
  planning::RobotModel model = planning::RobotModel::FromUrdfFile(kUr5eUrdf);
  planning::KinematicChain chain = model.Chain("base_link", "tool0");
};

/// The arm on a 2 x 2 m table (its top at z = 0; the base stands on it), with its IK.
struct Ur5eOnTable : Ur5eArm {
  planning::CollisionWorld world{model, chain, Eigen::Isometry3d::Identity()};
  planning::UrInverseKinematics ik{chain, planning::UrDhParameters::Ur5e()};
  Ur5eOnTable() {
    world.AddBox("table", Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.05)), {2.0, 2.0, 0.1});
    world.Allow("base_link_inertia", "table");
  }
};

/// A closed cube mesh centred at the origin, m.
inline geometry::TriangleMesh CubeMesh(double edge) {
  geometry::TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back((i & 1 ? 0.5 : -0.5) * edge, (i & 2 ? 0.5 : -0.5) * edge, (i & 4 ? 0.5 : -0.5) * edge);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.triangles.emplace_back(t[0], t[1], t[2]);
  return m;
}

/// Joint values drawn uniformly within the chain's limits.
inline Eigen::VectorXd RandomJoints(const planning::KinematicChain& chain, std::mt19937_64& rng) {
  Eigen::VectorXd q(chain.dof());
  for (int i = 0; i < chain.dof(); ++i) {
    q[i] = std::uniform_real_distribution<double>(chain.lower()[i], chain.upper()[i])(rng);
  }
  return q;
}

/// Upright, tool pointing down.
inline Eigen::VectorXd Ur5eHome() {
  Eigen::VectorXd q(6);
  q << 0, -M_PI / 2, M_PI / 2, -M_PI / 2, -M_PI / 2, 0;
  return q;
}

}  // namespace binpick::testing
