#include "grasp/gripper.h"

#include <fstream>

#include <gtest/gtest.h>

#include "module/spec/error.h"
#include "tests/support/scratch_dir.h"

namespace binpick::grasp {
namespace {

// Reads `text` as a cell file of this test's own; the error text, or "" when it reads.
std::string ErrorOf(const std::string& text) {
  const binpick::testing::ScratchDir scratch("binpick_gripper");
  const std::string file = scratch.str() + "/cell.json";
  std::ofstream(file) << text;
  try {
    (void)GrippersFromCellFile(file);
  } catch (const spec::SpecError& e) {
    return e.what();
  }
  return "";
}

TEST(Gripper, DefaultsAreValidAndOfThe2F85Class) {
  const ParallelGripper p;
  EXPECT_NO_THROW(p.Validate());
  EXPECT_DOUBLE_EQ(p.stroke_m, 0.085);
  EXPECT_NO_THROW(SuctionGripper{}.Validate());
}

TEST(Gripper, TheShippedCellFileHasAParallelGripperAndTwoSuctionCups) {
  const auto grippers = GrippersFromCellFile(std::string(BINPICK_SOURCE_DIR) + "/data/cells/tless_bin.json");
  ASSERT_EQ(grippers.size(), 3u);
  EXPECT_EQ(grippers[0].kind, GripperKind::kParallel);
  EXPECT_EQ(grippers[1].kind, GripperKind::kSuction);
  EXPECT_EQ(grippers[2].kind, GripperKind::kSuction);
  EXPECT_EQ(grippers[2].name, "suction_10mm");
  EXPECT_DOUBLE_EQ(grippers[2].suction.cup_diameter_m, 0.010);
}

TEST(Gripper, CellFileFieldsAreRead) {
  const binpick::testing::ScratchDir scratch("binpick_gripper");
  const std::string file = scratch.str() + "/cell.json";
  std::ofstream(file) << R"({"grippers": [
    {"name": "wide", "type": "parallel", "stroke_m": 0.14, "finger_length_m": 0.06, "palm_size_m": [0.2, 0.07, 0.1],
     "X_FG": [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0.2]},
    {"name": "cup", "type": "suction", "cup_diameter_m": 0.03, "min_flat_patch_m": 0.035}]})";
  const auto g = GrippersFromCellFile(file);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0].name, "wide");
  EXPECT_DOUBLE_EQ(g[0].parallel.stroke_m, 0.14);
  EXPECT_DOUBLE_EQ(g[0].parallel.finger_length_m, 0.06);
  EXPECT_DOUBLE_EQ(g[0].parallel.palm_size_m.x(), 0.2);
  EXPECT_DOUBLE_EQ(g[0].parallel.X_FG.translation().z(), 0.2);
  EXPECT_DOUBLE_EQ(g[0].parallel.finger_width_m, ParallelGripper{}.finger_width_m);  // Default kept.
  EXPECT_DOUBLE_EQ(g[1].suction.cup_diameter_m, 0.03);
  // No grippers at all is an empty list, not an error.
  EXPECT_EQ(ErrorOf(R"({"work_types": []})"), "");
}

TEST(Gripper, BadCellFilesNameTheFileAndField) {
  EXPECT_NE(ErrorOf(R"({"grippers": [{"name": "a", "type": "parallel", "strok_m": 0.1}]})").find("grippers[0].strok_m: unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"grippers": [{"name": "a", "type": "parallel", "stroke_m": "85"}]})").find("grippers[0].stroke_m: must be a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"grippers": [{"name": "a", "type": "parallel", "stroke_m": -0.1}]})").find("grippers[0].stroke_m"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"grippers": [{"name": "a", "type": "magnet"}]})").find("grippers[0].type"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"grippers": [{"type": "suction"}]})").find("grippers[0].name: missing"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"grippers": [{"name": "a", "type": "suction"}, {"name": "a", "type": "suction"}]})").find("duplicate"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"grippers": [{"name": "a", "type": "parallel", "X_FG": [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]}]})").find("not a rotation"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"grippers": {}})").find("grippers: must be an array"), std::string::npos);
  EXPECT_NE(ErrorOf("{not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"grippers": [{"name": "a", "type": "parallel", "pad_length_m": 0.07}]})").find("pad_length_m"),
            std::string::npos);
}

}  // namespace
}  // namespace binpick::grasp
