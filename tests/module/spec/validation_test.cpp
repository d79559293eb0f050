#include "binpick/module/spec/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/json.h"

namespace binpick::spec {
namespace {

WorldPosition At(double x, double y, double z, CrsId crs = crs::kXyzM) {
  WorldPosition p;
  p.crs_id = crs;
  p.position = {x, y, z};
  return p;
}

WorkCommand GoodCommand(WorkCommandId id) {
  WorkCommand c;
  c.work_command_id = id;
  c.work_type_id = 4;
  c.pick_count = 2;
  c.work_area = {At(0.3, -0.2, 0.0), At(0.9, 0.2, 0.2)};
  c.discharge_candidates.areas = {{At(-0.5, 0.3, 0.0), At(-0.2, 0.5, 0.1)}};
  return c;
}

WorkCommandList GoodList() {
  WorkCommandList list;
  list.commands = {GoodCommand(1), GoodCommand(2)};
  return list;
}

std::vector<std::string> Texts(const std::vector<Issue>& issues) {
  std::vector<std::string> out;
  for (const auto& issue : issues) out.push_back(issue.ToString());
  return out;
}


TEST(Validate, GoodListHasNoIssues) { EXPECT_TRUE(Validate(GoodList()).empty()); }

TEST(Validate, ListWithNoCommand) {
  WorkCommandList list;
  EXPECT_EQ(Texts(Validate(list)),
            std::vector<std::string>{"commands: must hold at least one work command (1..N)"});
}

TEST(Validate, DuplicateWorkCommandIds) {
  WorkCommandList list = GoodList();
  list.commands.push_back(GoodCommand(1));
  EXPECT_EQ(Texts(Validate(list)),
            std::vector<std::string>{
                "commands[2].work_command_id: duplicate work command id 1 (also commands[0])"});
}

TEST(Validate, PickCountZero) {
  WorkCommandList list = GoodList();
  list.commands[1].pick_count = 0;
  EXPECT_EQ(Texts(Validate(list)),
            std::vector<std::string>{"commands[1].pick_count: must be at least 1, got 0"});
}

TEST(Validate, NonFiniteNumbersAreNamed) {
  WorkCommandList list = GoodList();
  list.commands[0].work_area.end.position[2] = std::numeric_limits<double>::quiet_NaN();
  list.commands[1].discharge_candidates.areas[0].start.position[0] =
      std::numeric_limits<double>::infinity();
  EXPECT_EQ(Texts(Validate(list)),
            (std::vector<std::string>{
                "commands[0].work_area.end.position[2]: must be a finite number, got nan",
                "commands[1].discharge_candidates.areas[0].start.position[0]: must be a finite "
                "number, got inf"}));
}

TEST(Validate, ZeroVolumeBox) {
  Area3D area{At(0.0, 0.0, 0.1), At(1.0, 1.0, 0.1)};
  EXPECT_EQ(Texts(Validate(area)),
            std::vector<std::string>{"zero-volume box: start.z == end.z == 0.1 m"});
}

TEST(Validate, InvertedBox) {
  Area3D area{At(0.6, 0.0, 0.0), At(0.0, 1.0, 1.0)};
  EXPECT_EQ(Texts(Validate(area)),
            std::vector<std::string>{"inverted box: start.x (0.6 m) > end.x (0 m)"});
}

TEST(Validate, BoxCornersInDifferentUnitsAreCompared) {
  // 500 mm = 0.5 m < 0.6 m: fine; 700 mm > 0.6 m: inverted.
  EXPECT_TRUE(Validate(Area3D{At(500, 0, 0, crs::kXyzMm), At(0.6, 1, 1)}).empty());
  EXPECT_EQ(Texts(Validate(Area3D{At(700, 0, 0, crs::kXyzMm), At(0.6, 1, 1)})),
            std::vector<std::string>{"inverted box: start.x (0.7 m) > end.x (0.6 m)"});
}

TEST(Validate, PositionLengthMustFitCrsId) {
  WorldPosition p;
  p.position = {1.0, 2.0};
  EXPECT_EQ(Texts(Validate(p)),
            std::vector<std::string>{"position: crsId 1 (xyz_m) takes 3 numbers, got 2"});
}

TEST(Validate, UnknownCrsId) {
  WorldPosition p = At(0, 0, 0, 77);
  const auto texts = Texts(Validate(p));
  ASSERT_EQ(texts.size(), 1u);
  EXPECT_EQ(texts[0].rfind("crs_id: unknown crsId 77 (registered for positions: 1 (xyz_m)", 0), 0u)
      << texts[0];
}

TEST(Validate, PoseOnlyCrsIdRejectedForPosition) {
  const auto texts = Texts(Validate(At(0, 0, 0, crs::kMatrix4x4M)));
  ASSERT_EQ(texts.size(), 1u);
  EXPECT_EQ(texts[0].rfind("crs_id: crsId 15 (matrix4x4_m) is not usable for a position", 0), 0u)
      << texts[0];
}

TEST(Validate, PoseOrientationLengthAndQuaternion) {
  SensorPose pose;
  pose.crs_id = crs::kXyzMQuatWxyz;
  pose.position = {0, 0, 1};
  pose.orientation = {1, 0, 0};
  EXPECT_EQ(Texts(Validate(pose)),
            std::vector<std::string>{
                "orientation: crsId 11 (xyz_m_quat_wxyz) takes 4 numbers, got 3"});
  pose.orientation = {2, 0, 0, 0};
  EXPECT_EQ(Texts(Validate(pose)),
            std::vector<std::string>{
                "orientation: quaternion norm is 2, expected 1 (tolerance 0.001)"});
}

TEST(Validate, RecognitionResultPaths) {
  WorkRecognitionResultList list;
  WorkRecognitionResult r;
  r.pose.position = {0, 0, 1};
  r.pose.orientation = {0, 0, 0, 1};
  r.confidence = std::numeric_limits<double>::quiet_NaN();
  WorkPose grasp;
  grasp.crs_id = crs::kBopRtMm;
  grasp.position = {0, 0, 10};
  grasp.orientation = {1, 0, 0, 0, 1, 0, 0, 0, -1};  // A reflection.
  r.grasp_pose = grasp;
  list.works = {r, r};
  list.works[0] = WorkRecognitionResult{};
  list.works[0].pose = r.pose;
  const auto texts = Texts(Validate(list));
  EXPECT_EQ(texts, (std::vector<std::string>{
                       "works[1].confidence: must be a finite number, got nan",
                       "works[1].grasp_pose.orientation: rotation matrix has determinant -1, a "
                       "rotation has +1 (a reflection is not a pose)"}));
}

TEST(Validate, WorkResultAndErrorInfo) {
  WorkResult r;
  r.work_command_id = 1;
  r.pickup_number = 0;
  r.cycle_time = -1.0;
  r.error_infos = {{99, ""}};
  const auto texts = Texts(Validate(r));
  ASSERT_EQ(texts.size(), 4u);
  EXPECT_EQ(texts[0].rfind("error_infos[0].subsystem_id: unknown subsystem id 99 (known: 1 "
                           "(manipulation_module)", 0),
            0u)
      << texts[0];
  EXPECT_EQ(texts[1], "error_infos[0].message: must not be empty");
  EXPECT_EQ(texts[2], "pickup_number: must be at least 1 (picks count from 1), got 0");
  EXPECT_EQ(texts[3], "cycle_time: must be >= 0 s, got -1");
}

TEST(Validate, SurroundingResultNeedsOneIntrusionInfo) {
  EXPECT_EQ(Texts(Validate(SurroundingRecognitionResult{})),
            std::vector<std::string>{"intrusions: must hold at least one intrusion info (1..N: "
                                     "the subsystem's alive signal)"});
}

TEST(Validate, EmptyPropertyName) {
  WorkCommandList list = GoodList();
  list.commands[0].additional_info = {{"", "x"}};
  EXPECT_EQ(Texts(Validate(list)),
            std::vector<std::string>{"commands[0].additional_info[0].name: must not be empty"});
}

TEST(Validate, ReaderReturnsNothingHalfParsed) {
  // Structurally fine but semantically bad: the reader throws rather than return a value.
  EXPECT_THROW(FromJsonText<WorkCommandList>(R"({"commands": []})"), SpecError);
  try {
    FromJsonText<WorkCommandList>(R"({"commands": []})");
  } catch (const SpecError& e) {
    EXPECT_STREQ(e.what(), "commands: must hold at least one work command (1..N)");
  }
}

TEST(Validate, ValidateOrThrowListsEveryIssue) {
  WorkCommandList list = GoodList();
  list.commands[0].pick_count = 0;
  list.commands[1].pick_count = 0;
  try {
    ValidateOrThrow(list);
    FAIL();
  } catch (const SpecError& e) {
    EXPECT_STREQ(e.what(),
                 "commands[0].pick_count: must be at least 1, got 0\n"
                 "commands[1].pick_count: must be at least 1, got 0");
  }
}

}  // namespace
}  // namespace binpick::spec
