// Where the module sets a held part down: the footprint it asks discharge detection for.
#include "binpick/module/core/pick_geometry.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "binpick/module/spec/crs.h"
#include "binpick/planning/cell.h"
#include "binpick/planning/inverse_kinematics.h"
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

// The shipped cell's layout: a 40 x 30 cm bin at the origin, a 56 x 40 cm tray beside it, the
// WS sensor at the world origin (points are given in the world).
ModuleCell TwoContainerCell() {
  ModuleCell cell;
  cell.cell.table = {"table", {-0.225, -0.2, -0.025}, {1.15, 1.0, 0.05}};
  cell.cell.bin.center = Eigen::Vector3d::Zero();
  cell.cell.bin.outer_size_m = {0.4, 0.3, 0.147};
  cell.cell.tray.center = {-0.4, -0.48, 0};
  cell.cell.tray.outer_size_m = {0.56, 0.4, 0.03};
  cell.cell.gripper.kind = grasp::GripperKind::kParallel;
  return cell;
}

bool Covered(const std::vector<std::pair<Eigen::Vector3d, double>>& voxels, const Eigen::Vector3d& p) {
  for (const auto& [c, edge] : voxels) {
    if (((p - c).cwiseAbs().array() <= edge / 2 + 1e-9).all()) return true;
  }
  return false;
}

// The same with the UR5e 0.5 m behind the bin, at its home pose.
ModuleCell TwoContainerCellWithArm() {
  ModuleCell cell = TwoContainerCell();
  cell.cell.urdf = std::string(BINPICK_SOURCE_DIR) + "/data/robots/ur5e/ur5e.urdf";
  cell.cell.X_WB = Eigen::Isometry3d(Eigen::Translation3d(-0.5, 0, 0));
  cell.cell.home = (Eigen::VectorXd(6) << 0, -1.5708, 1.5708, -1.5708, -1.5708, 0).finished();
  return cell;
}

TEST(PickRequestFor, TheGraspOrItsHalfTurnWhicheverTheArmReachesWithLessTravel) {
  // A two-finger gripper looks the same turned half a turn about its axis: a grasp and its
  // half turn are one grasp, and the request takes the one whose farthest-moving joint
  // travels less from where the arm stands; the place is the quarter turn nearest the grasp.
  const ModuleCell cell = TwoContainerCellWithArm();
  planning::CellWorld world = planning::MakeCellWorld(cell.cell);
  const auto ik = planning::MakeInverseKinematics(world.chain);
  const geometry::TriangleMesh block = grasp::test::Box({0.06, 0.03, 0.03});
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.translation() = Eigen::Vector3d(0.05, 0.02, 0.02);
  const Eigen::AlignedBox3d place(Eigen::Vector3d(-0.5, -0.55, 0.005), Eigen::Vector3d(-0.4, -0.45, 0.05));
  const auto travel = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).cwiseAbs().maxCoeff(); };
  for (const double yaw_deg : {0.0, 60.0, 120.0, 170.0}) {
    Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();
    X_OG.linear() = (Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();  // From above.
    const Eigen::Isometry3d X_OG_turned = X_OG * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ());
    const PickRequestOutcome a = PickRequestFor(cell.cell, block, X_WO, X_OG, 0.04, place, 0.0, 0.005, 0.0, cell.cell.home, *ik, world.world);
    const PickRequestOutcome b = PickRequestFor(cell.cell, block, X_WO, X_OG_turned, 0.04, place, 0.0, 0.005, 0.0, cell.cell.home, *ik, world.world);
    ASSERT_TRUE(a.request && b.request) << yaw_deg << ": " << a.why << b.why;
    EXPECT_TRUE(a.request->X_WG.isApprox(b.request->X_WG, 1e-9)) << yaw_deg;
    const Eigen::Isometry3d X_BW = world.world.X_WB().inverse();
    const Eigen::Isometry3d X_FG = TcpOffset(cell.cell.gripper);
    const double chosen = travel(ik->Solve(X_BW * a.request->X_WG, &cell.cell.home).solutions.front(), cell.cell.home);
    for (const Eigen::Isometry3d& X : {X_OG, X_OG_turned}) {
      const auto s = ik->Solve(X_BW * X_WO * X * X_FG.inverse(), &cell.cell.home);
      ASSERT_FALSE(s.solutions.empty());
      EXPECT_LE(chosen, travel(s.solutions.front(), cell.cell.home) + 1e-9) << yaw_deg;
    }
    // The place: tool straight down, approached 5 cm from above.
    EXPECT_NEAR(a.request->X_WP.linear().col(2).z(), -1.0, 1e-9);
    EXPECT_NEAR(a.request->place_approach_m, 0.05, 1e-12);
  }
  // With something 12 cm tall beside the place, the transfer ends above it.
  Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();
  X_OG.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const std::vector<std::pair<Eigen::Vector3d, double>> voxels = {{{-0.38, -0.5, 0.115}, 0.01}, {{-0.1, -0.5, 0.3}, 0.01}};
  const double above = HighestAround(voxels, place, 0.05);
  EXPECT_NEAR(above, 0.12, 1e-12);  // The far one (28 cm off) does not count.
  EXPECT_EQ(HighestAround({}, place, 0.05), -std::numeric_limits<double>::infinity());
  const PickRequestOutcome high = PickRequestFor(cell.cell, block, X_WO, X_OG, 0.04, place, 0.0, 0.005, above + 0.01, cell.cell.home, *ik, world.world);
  ASSERT_TRUE(high.request) << high.why;
  EXPECT_NEAR(high.request->place_approach_m, 0.13 - (place.min().z() + 0.005), 1e-12);
}

TEST(ObstacleVoxels, ContainersContentsAreObstaclesTheirWallsAndFloorsAndTheWorkZonesAreNot) {
  const ModuleCell cell = TwoContainerCell();
  const Eigen::Vector3d pile(0.05, 0.02, 0.06), by_wall(0.19, 0.0, 0.08), bin_floor(0.0, 0.0, 0.0052),
      bin_wall_top(0.0, 0.148, 0.147), tray_part(-0.3, -0.45, 0.04), tray_floor(-0.4, -0.48, 0.0052), aside(0.5, 0.25, 0.1);
  spec::WsRecognitionResult ws;
  for (const Eigen::Vector3d& p : {pile, by_wall, bin_floor, bin_wall_top, tray_part, tray_floor, aside}) {
    ws.obstacles.emplace_back(spec::PointInfo{spec::FromVector3As<spec::SensorPosition>(p)});
  }
  const auto voxels = ObstacleVoxels(ws, cell, 0.02, 0.01);
  EXPECT_TRUE(Covered(voxels, pile)) << "a part in the bin";
  EXPECT_TRUE(Covered(voxels, tray_part)) << "a part set down on the tray";
  EXPECT_TRUE(Covered(voxels, aside)) << "something beside the bin, over the table";
  EXPECT_FALSE(Covered(voxels, by_wall)) << "the bin's wall as measured (within a voxel of its inner face)";
  EXPECT_FALSE(Covered(voxels, bin_floor));
  EXPECT_FALSE(Covered(voxels, bin_wall_top));
  EXPECT_FALSE(Covered(voxels, tray_floor));

  // A part grasped at the pile point, a place at the tray point: both are work zones, columns
  // through their containers; what stands elsewhere stays.
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.translation() = pile;
  Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();
  X_OG.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // From above.
  const geometry::TriangleMesh block = grasp::test::Box({0.04, 0.04, 0.03});
  const Eigen::AlignedBox3d grasp_zone = GraspZone(cell.cell, block, X_WO, X_OG, 0.05, 0.1, 0.015);
  const Eigen::AlignedBox3d place_zone =
      PlaceZone(cell.cell, Eigen::AlignedBox3d(tray_part - Eigen::Vector3d(0.04, 0.04, 0.035), tray_part + Eigen::Vector3d(0.04, 0.04, 0.0)), 0.015);
  EXPECT_TRUE(grasp_zone.contains(pile + Eigen::Vector3d(0, 0, 0.2))) << "the column over the part, above the rim";
  EXPECT_LE(grasp_zone.max().x(), 0.2 + 0.02 + 1e-9) << "inside the bin's outer box";
  const auto zoned = ObstacleVoxels(ws, cell, 0.02, 0.01, {grasp_zone, place_zone});
  EXPECT_FALSE(Covered(zoned, pile));
  EXPECT_FALSE(Covered(zoned, tray_part));
  // Over the place, above the part's height: something put there later is an obstacle.
  ws.obstacles.emplace_back(spec::PointInfo{spec::FromVector3As<spec::SensorPosition>(tray_part + Eigen::Vector3d(0, 0, 0.06))});
  EXPECT_TRUE(Covered(ObstacleVoxels(ws, cell, 0.02, 0.01, {grasp_zone, place_zone}), tray_part + Eigen::Vector3d(0, 0, 0.06)));
  ws.obstacles.pop_back();
  EXPECT_TRUE(Covered(zoned, aside));
  // A neighbour 12 cm from the grasped part is outside the zone: still an obstacle.
  ws.obstacles.emplace_back(spec::PointInfo{spec::FromVector3As<spec::SensorPosition>(pile + Eigen::Vector3d(-0.12, 0, 0))});
  EXPECT_TRUE(Covered(ObstacleVoxels(ws, cell, 0.02, 0.01, {grasp_zone, place_zone}), pile + Eigen::Vector3d(-0.12, 0, 0)));
}

// A block grasped from 20 degrees off its top face (it leaned in the bin) is set down on its
// bottom face: the tool tilts by those 20 degrees so that the face is level, and the part's
// height is then the block's own. Beyond the allowed tilt the tool stays straight down.
TEST(SmallestFootprint, APartGraspedAslantIsSetDownOnItsRestingFace) {
  const geometry::TriangleMesh block = grasp::test::Box({0.08, 0.04, 0.03});
  const std::vector<geometry::RestingFace> faces = geometry::RestingFaces(block);
  ASSERT_EQ(faces.size(), 6u);
  grasp::Gripper gripper;
  gripper.kind = grasp::GripperKind::kParallel;
  Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();
  // From above, tilted 20 degrees about the closing axis (the part's y).
  X_OG.linear() = Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                  Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_OG.translation() = Eigen::Vector3d(0, 0, 0.005);
  const Eigen::Isometry3d X_WO(Eigen::Translation3d(0.1, 0.2, 0.015));
  const double tilt = 30 * M_PI / 180;
  const PlacedPart placed = SmallestFootprint(block, X_WO, X_OG, gripper, 0.05, faces, tilt);
  EXPECT_NEAR(placed.tilt_rad, 20 * M_PI / 180, 1e-6);
  EXPECT_NEAR(placed.extent.z(), 0.03, 1e-6);  // Lying flat: the block's height.
  const PlacedPart upright = SmallestFootprint(block, X_WO, X_OG, gripper, 0.05, faces, 10 * M_PI / 180);
  EXPECT_EQ(upright.tilt_rad, 0.0);
  EXPECT_GT(upright.extent.z(), 0.03 + 0.01);  // Held aslant and let go as it is.

  // The request sets the place so: the block's bottom face level, the tool 20 degrees off vertical.
  const ModuleCell cell = TwoContainerCellWithArm();
  planning::CellWorld world = planning::MakeCellWorld(cell.cell);
  const auto ik = planning::MakeInverseKinematics(world.chain);
  const Eigen::Vector3d c = cell.cell.tray.center;
  const Eigen::AlignedBox3d place(Eigen::Vector3d(c.x() - 0.08, c.y() - 0.08, 0.005), Eigen::Vector3d(c.x() + 0.08, c.y() + 0.08, 0.1));
  Eigen::Isometry3d X_WO_bin = X_WO;
  X_WO_bin.translation() = Eigen::Vector3d(0, 0, 0.02);
  const PickRequestOutcome r = PickRequestFor(cell.cell, block, X_WO_bin, X_OG, 0.05, place, placed.yaw, 0.005, 0.0,
                                              cell.cell.home, *ik, world.world, faces, tilt);
  ASSERT_TRUE(r.request) << r.why;
  const Eigen::Isometry3d X_WO_place = r.request->X_WP * r.request->part->second;  // Flange at the place, part in it.
  EXPECT_NEAR(std::abs(X_WO_place.linear().col(2).z()), 1.0, 1e-6) << "the block's faces are level";
  EXPECT_NEAR(std::acos(-r.request->X_WP.linear().col(2).z()) * 180 / M_PI, 20.0, 1e-4);
}

}  // namespace
}  // namespace binpick::module
