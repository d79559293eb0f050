#pragma once
// The repo's UR5e for the planning tests: its model, the base_link-to-tool0 chain, the upright
// home configuration.

#include <string>

#include "planning/robot_model.h"

namespace binpick::testing {

inline const std::string kUr5eUrdf = std::string(BINPICK_SOURCE_DIR) + "/data/robots/ur5e/ur5e.urdf";

struct Ur5eArm {
  planning::RobotModel model = planning::RobotModel::FromUrdfFile(kUr5eUrdf);
  planning::KinematicChain chain = model.Chain("base_link", "tool0");
};

/// Upright, tool pointing down.
inline Eigen::VectorXd Ur5eHome() {
  Eigen::VectorXd q(6);
  q << 0, -M_PI / 2, M_PI / 2, -M_PI / 2, -M_PI / 2, 0;
  return q;
}

}  // namespace binpick::testing
