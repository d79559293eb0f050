#include "binpick/planning/cell.h"

#include <gtest/gtest.h>

#include "binpick/cell/cell_file.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include "binpick/module/spec/error.h"
#include "binpick/planning/ur_kinematics.h"
#include "tests/support/scratch_dir.h"

namespace binpick::planning {
namespace {

const std::string kCell = std::string(BINPICK_SOURCE_DIR) + "/data/cells/tless_bin.json";

TEST(PlanningCell, ReadsTheDefaultCell) {
  const PlanningCell cell = cell::CellFile::Read(kCell).planning_cell();
  EXPECT_EQ(cell.base_link, "base_link");
  EXPECT_EQ(cell.tip_link, "tool0");
  EXPECT_EQ(cell.gripper.name, "robotiq_2f85_class");
  EXPECT_EQ(cell.home.size(), 6);
  const std::vector<CellBox> boxes = cell.AllBoxes();
  ASSERT_EQ(boxes.size(), 11u);  // Table, five of the bin, five of the tray.
  EXPECT_EQ(boxes[0].name, "table");
  EXPECT_EQ(boxes[1].name, "bin_floor");
  // The bin is a KLT 4147 on the table, its inside from its floor to its rim.
  const Eigen::AlignedBox3d inner = cell.bin.Inner();
  EXPECT_NEAR(inner.min().z(), 0.005, 1e-12);
  EXPECT_NEAR(inner.max().z(), 0.147, 1e-12);
  EXPECT_NEAR(inner.sizes().x(), 0.39, 1e-12);

  CellWorld w = MakeCellWorld(cell);
  // At home the arm and its gripper touch nothing; the tool counts for the tip's motion bound.
  Contact c;
  EXPECT_FALSE(w.world.InCollision(cell.home, &c)) << c.a << " touches " << c.b;
  ASSERT_EQ(w.world.tool().size(), 3u);
  double tip_radius = 0;
  for (const auto& [index, r] : w.world.GeometryRadii()) {
    if (index + 1 == w.chain.link_names().size()) tip_radius = std::max(tip_radius, r);
  }
  EXPECT_GT(tip_radius, 0.15);  // Fingertips 15 cm below the flange.
  // The flange 10 cm above the table, tool down: the fingers reach into it, the arm does not.
  const UrInverseKinematics ik(w.chain, UrDhParameters::Ur5e());
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_WT.translation() = Eigen::Vector3d(-0.3, -0.2, 0.10);
  const IkResult r = ik.Solve(w.world.X_WB().inverse() * X_WT, &cell.home);
  ASSERT_FALSE(r.solutions.empty()) << r.reason;
  const Eigen::VectorXd q = r.solutions.front();
  ASSERT_TRUE(w.world.InCollision(q, &c));
  EXPECT_TRUE((c.a == "finger_left" || c.a == "finger_right") && c.b == "table") << c.a << " " << c.b;
  // Without the tool the arm alone is free there.
  w.world.SetTool({});
  EXPECT_FALSE(w.world.InCollision(q, &c)) << c.a << " touches " << c.b;
}

TEST(PlanningCell, ToolBoxesAndEnabledObjects) {
  CellWorld w = MakeCellWorld(cell::CellFile::Read(kCell).planning_cell());
  EXPECT_THROW(w.world.SetTool({{"", Eigen::Isometry3d::Identity(), {0.01, 0.01, 0.01}}}), spec::SpecError);
  EXPECT_THROW(w.world.SetTool({{"table", Eigen::Isometry3d::Identity(), {0.01, 0.01, 0.01}}}), spec::SpecError);
  EXPECT_THROW(w.world.SetTool({{"a", Eigen::Isometry3d::Identity(), {0.01, 0, 0.01}}}), spec::SpecError);
  EXPECT_THROW(w.world.SetTool({{"a", Eigen::Isometry3d::Identity(), {0.01, 0.01, 0.01}},
                                {"a", Eigen::Isometry3d::Identity(), {0.01, 0.01, 0.01}}}),
               spec::SpecError);
  EXPECT_EQ(w.world.tool().size(), 3u);  // A refused tool leaves the old one.
  EXPECT_THROW(w.world.SetEnabled("no_such_box", false), spec::SpecError);
  EXPECT_THROW((void)ParallelGripperTool(grasp::ParallelGripper{}, 0.2), spec::SpecError);  // Wider than the stroke.
  // A box in the gripper's way, then taken out.
  const PlanningCell cell = cell::CellFile::Read(kCell).planning_cell();
  const Eigen::Isometry3d X_WT = w.world.X_WB() * w.chain.Forward(cell.home);
  w.world.AddBox("probe", Eigen::Isometry3d(Eigen::Translation3d(X_WT * Eigen::Vector3d(0.0475, 0, 0.14))), {0.02, 0.02, 0.02});
  Contact c;
  ASSERT_TRUE(w.world.InCollision(cell.home, &c));
  EXPECT_EQ(c.a, "finger_right");
  EXPECT_EQ(c.b, "probe");
  const auto touching = w.world.TouchingObjects(cell.home, c.a);
  EXPECT_EQ(touching, std::vector<std::string>{"probe"});
  w.world.SetEnabled("probe", false);
  EXPECT_FALSE(w.world.InCollision(cell.home));
  w.world.SetEnabled("probe", true);
  EXPECT_TRUE(w.world.InCollision(cell.home));
}

}  // namespace
}  // namespace binpick::planning
