// Where the module sets a held part down: the footprint it asks discharge detection for.
#include "binpick/module/core/pick_geometry.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/grasp/test_meshes.h"

namespace binpick::module {
namespace {

TEST(SmallestFootprint, APartGraspedAcrossItsWidthIsSetDownSquareToTheWorld) {
  // An 80 x 40 x 30 mm block lying turned 30 degrees in the bin, grasped from above across its
  // 40 mm width with the fingers 50 mm apart. Set down tool-down, its footprint (the block and
  // the 10 mm fingers beside it) is smallest square to the world axes: 80 by 70 mm.
  const geometry::TriangleMesh block = grasp::test::Box({0.08, 0.04, 0.03});
  grasp::Gripper gripper;
  gripper.kind = grasp::GripperKind::kParallel;
  const double opening = 0.05;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = Eigen::AngleAxisd(30 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WO.translation() = Eigen::Vector3d(0.1, 0.2, 0.015);
  Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();
  X_OG.linear().col(0) = Eigen::Vector3d::UnitY();   // Closing across the width.
  X_OG.linear().col(1) = Eigen::Vector3d::UnitX();
  X_OG.linear().col(2) = -Eigen::Vector3d::UnitZ();  // From above.
  X_OG.translation() = Eigen::Vector3d(0, 0, 0.005);
  const PlacedPart placed = SmallestFootprint(block, X_WO, X_OG, gripper, opening);
  const double finger = gripper.parallel.finger_thickness_m;
  const double a = std::min(placed.extent.x(), placed.extent.y()), b = std::max(placed.extent.x(), placed.extent.y());
  EXPECT_NEAR(a, opening + 2 * finger, 1e-3);
  EXPECT_NEAR(b, 0.08, 1e-3);
  EXPECT_NEAR(placed.extent.z(), 0.03, 1e-9);  // The part's height; the fingers rise above it.
  EXPECT_GE(placed.yaw, 0.0);
  EXPECT_LT(placed.yaw, M_PI / 2);
  // Without the fingers (a suction cup), only the block: 80 by 40 mm.
  grasp::Gripper cup;
  cup.kind = grasp::GripperKind::kSuction;
  const PlacedPart sucked = SmallestFootprint(block, X_WO, X_OG, cup, 0);
  EXPECT_NEAR(std::min(sucked.extent.x(), sucked.extent.y()), 0.04, 1e-3);
  EXPECT_NEAR(std::max(sucked.extent.x(), sucked.extent.y()), 0.08, 1e-3);
}

}  // namespace
}  // namespace binpick::module
