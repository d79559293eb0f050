#include "binpick/module/spec/json.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/error.h"
#include "binpick/module/spec/internal/fields.h"

namespace binpick::spec {
namespace {

using internal::FieldInfo;
using internal::IsOptional;
using internal::IsVector;
using internal::Reflect;

// ---- Samples with every optional attribute set, so that a round trip exercises every field.

WorldPosition Corner(double x, double y, double z) {
  WorldPosition p;
  p.crs_id = crs::kXyzM;
  p.position = {x, y, z};
  return p;
}

Area3D Box(double x0, double x1) {
  return {Corner(x0, -0.2, 0.0), Corner(x1, 0.2, 0.25)};
}

template <class P>
P SamplePose() {
  P p;
  p.crs_id = crs::kXyzMQuatXyzw;
  p.position = {0.1, -0.25, 0.75};
  p.orientation = {0.0, 0.0, 0.38268343236508978, 0.92387953251128674};
  return p;
}

template <class T>
T Sample();

template <> Position Sample() { return Corner(0.5, 0.25, -0.125); }
template <> WorldPosition Sample() { return Corner(1.5, 2.0, 3.0); }
template <> SensorPosition Sample() {
  SensorPosition p;
  p.crs_id = crs::kXyzMm;
  p.position = {12.5, -3.0, 800.0};
  return p;
}
template <> Pose Sample() { return SamplePose<Pose>(); }
template <> WorldPose Sample() { return SamplePose<WorldPose>(); }
template <> WorkPose Sample() { return SamplePose<WorkPose>(); }
template <> SensorPose Sample() { return SamplePose<SensorPose>(); }
template <> Area3D Sample() { return Box(0.3, 0.9); }
template <> Property Sample() { return {"arm", "left"}; }
template <> DischargeCandidateAreaList Sample() { return {{Box(-0.5, -0.2), Box(-0.1, 0.1)}}; }
template <> WorkCommand Sample() {
  WorkCommand c;
  c.work_command_id = 7;
  c.work_type_id = 4;
  c.pick_count = 3;
  c.work_area = Box(0.3, 0.9);
  c.discharge_candidates = Sample<DischargeCandidateAreaList>();
  c.additional_info = {{"arm", "right"}, {"speed", "0.5"}};
  return c;
}
template <> WorkCommandList Sample() {
  WorkCommandList list;
  list.list_id = 42;
  list.commands = {Sample<WorkCommand>(), Sample<WorkCommand>()};
  list.commands[1].work_command_id = 8;
  return list;
}
template <> ErrorInfo Sample() { return {2, "no part found in the work area"}; }
template <> WorkResult Sample() {
  WorkResult r;
  r.work_command_id = 7;
  r.pickup_number = 2;
  r.result = true;
  r.cycle_time = 4.25;
  r.error_infos = {Sample<ErrorInfo>()};
  return r;
}
template <> WorkRecognitionResult Sample() {
  WorkRecognitionResult r;
  r.work_type_id = 4;
  r.measurement_time = "2026-12-13T06:00:00.125Z";
  r.pose = SamplePose<SensorPose>();
  r.confidence = 0.875;
  r.grasp_pose = SamplePose<WorkPose>();
  r.graspability = 0.5;
  return r;
}
template <> WorkRecognitionResultList Sample() {
  return {{Sample<WorkRecognitionResult>(), Sample<WorkRecognitionResult>()}};
}
template <> DischargeCandidate Sample() { return {Box(-0.5, -0.2), 0.75}; }
template <> DischargeDetectionResult Sample() { return {7, {Sample<DischargeCandidate>()}}; }
template <> AreaSetting Sample() { return {Box(-1.0, 1.0), AreaCategory::kCollaborative}; }
template <> AreaSettingList Sample() {
  return {{Sample<AreaSetting>(), {Box(1.5, 3.0), AreaCategory::kNonCollaborative}}};
}
template <> PointInfo Sample() { return {Sample<SensorPosition>()}; }
template <> HumanObstaclePresence Sample() { return {Box(0.0, 0.5), true}; }
template <> WsRecognitionResult Sample() {
  return {{Sample<PointInfo>(), Sample<HumanObstaclePresence>()}};
}
template <> IntrusionInfo Sample() { return {AreaCategory::kCollaborative, true}; }
template <> SurroundingRecognitionResult Sample() {
  return {{Sample<IntrusionInfo>(), {AreaCategory::kNonCollaborative, false}}};
}
template <> WorkRecognitionRequest Sample() { return {7, 4, Box(0.3, 0.9), {{"mode", "fast"}}}; }
template <> DischargeDetectionRequest Sample() { return {7, {Box(-0.5, -0.2)}, {0.05, 0.12, 0.03}}; }

// Structural equality through the field table, so that no field is skipped.
template <class T>
bool Equal(const T& a, const T& b) {
  if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, double> ||
                std::is_same_v<T, Natural> || std::is_same_v<T, std::string> ||
                std::is_enum_v<T>) {
    return a == b;
  } else if constexpr (IsOptional<T>::value) {
    return a.has_value() == b.has_value() && (!a || Equal(*a, *b));
  } else if constexpr (IsVector<T>::value) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!Equal(a[i], b[i])) return false;
    }
    return true;
  } else if constexpr (std::is_same_v<T, HumanObstacleInfo>) {
    if (a.index() != b.index()) return false;
    if (a.index() == 0) return Equal(std::get<0>(a), std::get<0>(b));
    return Equal(std::get<1>(a), std::get<1>(b));
  } else {
    // Walk both values in step: collect b's members in field order, then compare a's with them.
    bool equal = true;
    std::size_t i = 0;
    std::vector<const void*> members_b;
    Reflect<T>::Fields(b, [&](const FieldInfo&, const auto& member_b) {
      members_b.push_back(&member_b);
    });
    Reflect<T>::Fields(a, [&](const FieldInfo&, const auto& member_a) {
      using M = std::decay_t<decltype(member_a)>;
      equal = equal && Equal(member_a, *static_cast<const M*>(members_b[i++]));
    });
    return equal;
  }
}

// Every field of a fully-set sample is written: a field missing from the writer would not
// survive, and a field missing from the reader would make the round trip unequal.
template <class T>
void ExpectEveryKeyWritten(const T& value, const nlohmann::ordered_json& json) {
  Reflect<T>::Fields(value, [&](const FieldInfo& field, const auto&) {
    EXPECT_TRUE(json.contains(field.key)) << Reflect<T>::info.cpp << "." << field.key;
  });
}

template <class T>
class JsonRoundTrip : public ::testing::Test {};

using AllTypes = ::testing::Types<
    Position, WorldPosition, SensorPosition, Pose, WorldPose, WorkPose, SensorPose, Area3D,
    Property, DischargeCandidateAreaList, WorkCommand, WorkCommandList, ErrorInfo, WorkResult,
    WorkRecognitionResult, WorkRecognitionResultList, DischargeCandidate,
    DischargeDetectionResult, AreaSetting, AreaSettingList, PointInfo, HumanObstaclePresence,
    WsRecognitionResult, IntrusionInfo, SurroundingRecognitionResult, WorkRecognitionRequest,
    DischargeDetectionRequest>;
TYPED_TEST_SUITE(JsonRoundTrip, AllTypes);

TYPED_TEST(JsonRoundTrip, TextRoundTripKeepsEveryField) {
  const TypeParam original = Sample<TypeParam>();
  const std::string text = ToJsonText(original);
  ExpectEveryKeyWritten(original, nlohmann::ordered_json::parse(text));
  const TypeParam back = FromJsonText<TypeParam>(text);
  EXPECT_TRUE(Equal(original, back)) << text;
  EXPECT_EQ(ToJsonText(back), text);
}

TYPED_TEST(JsonRoundTrip, ObjectRoundTrip) {
  const TypeParam original = Sample<TypeParam>();
  EXPECT_TRUE(Equal(original, FromJson<TypeParam>(ToJson(original))));
}

TEST(JsonEnums, RoundTripEveryConstant) {
  for (auto v : {AreaCategory::kCollaborative, AreaCategory::kNonCollaborative}) {
    EXPECT_EQ(FromJsonText<AreaCategory>(ToJsonText(v)), v);
  }
  for (auto v : {WorkCommandResponse::kReceived, WorkCommandResponse::kBusy,
                 WorkCommandResponse::kFatalError}) {
    EXPECT_EQ(FromJsonText<WorkCommandResponse>(ToJsonText(v)), v);
  }
  for (auto v : {SettingResult::kSucceeded, SettingResult::kFailed}) {
    EXPECT_EQ(FromJsonText<SettingResult>(ToJsonText(v)), v);
  }
  EXPECT_EQ(ToJsonText(WorkCommandResponse::kFatalError), "\"fatal_error\"\n");
}

TEST(JsonVariant, HumanObstacleInfoRoundTrip) {
  const HumanObstacleInfo point = Sample<PointInfo>();
  const HumanObstacleInfo presence = Sample<HumanObstaclePresence>();
  EXPECT_TRUE(Equal(point, FromJsonText<HumanObstacleInfo>(ToJsonText(point))));
  EXPECT_TRUE(Equal(presence, FromJsonText<HumanObstacleInfo>(ToJsonText(presence))));
  EXPECT_TRUE(ToJson(presence).contains("human_obstacle_presence"));
}

TEST(JsonWrite, OmitsAbsentOptionalsAndKeepsMandatoryEmptyLists) {
  WorkRecognitionResultList empty;
  EXPECT_EQ(ToJson(empty).dump(), R"({"works":[]})");
  WorkResult result;
  result.work_command_id = 1;
  result.pickup_number = 1;
  EXPECT_EQ(ToJson(result).dump(), R"({"work_command_id":1,"pickup_number":1,"result":false})");
  DischargeDetectionResult none;
  none.work_command_id = 3;
  EXPECT_EQ(ToJson(none).dump(), R"({"work_command_id":3})");
}

TEST(JsonWrite, KeysInSpecOrder) {
  const std::string text = ToJson(Sample<WorkCommand>()).dump();
  EXPECT_LT(text.find("work_command_id"), text.find("work_type_id"));
  EXPECT_LT(text.find("work_type_id"), text.find("pick_count"));
  EXPECT_LT(text.find("pick_count"), text.find("work_area"));
  EXPECT_LT(text.find("discharge_candidates"), text.find("additional_info"));
}

// ---- Strict reading: each error names the path and the value.

std::string ErrorOf(std::string_view type, std::string_view text) {
  try {
    NormalizeJsonText(type, text);
  } catch (const SpecError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(JsonRead, MissingMandatoryField) {
  EXPECT_EQ(ErrorOf("property", R"({"name": "arm"})"), "value: missing mandatory field");
}

TEST(JsonRead, UnknownFieldIsNamed) {
  EXPECT_EQ(ErrorOf("property", R"({"name": "arm", "value": "x", "vaule": "y"})"),
            "vaule: unknown field for Property (fields: name, value)");
}

TEST(JsonRead, WrongJsonTypeNamesValue) {
  EXPECT_EQ(ErrorOf("intrusion_info", R"({"category": "collaborative", "intruded": "yes"})"),
            "intruded: expected true or false, got a string \"yes\"");
}

TEST(JsonRead, UnknownEnumString) {
  EXPECT_EQ(ErrorOf("area_setting", R"({"area": {"start": {"position": [0,0,0]},
                                               "end": {"position": [1,1,1]}},
                                      "category": "colaborative"})"),
            "category: unknown value \"colaborative\" (expected one of: collaborative, "
            "non_collaborative)");
}

TEST(JsonRead, NegativeAndFractionalIds) {
  EXPECT_EQ(ErrorOf("error_info", R"({"subsystem_id": -1, "message": "x"})"),
            "subsystem_id: must be a natural number (0 or more), got -1");
  EXPECT_EQ(ErrorOf("error_info", R"({"subsystem_id": 2.5, "message": "x"})"),
            "subsystem_id: must be a whole number, got 2.5");
}

TEST(JsonRead, SyntaxErrorNamesLineAndColumn) {
  const std::string error = ErrorOf("property", "{\n  \"name\": \"arm\",\n}");
  EXPECT_NE(error.find("not valid JSON"), std::string::npos) << error;
  EXPECT_NE(error.find("line 3"), std::string::npos) << error;
}

TEST(JsonRead, NumberOutOfRangeIsAnErrorNotACrash) {
  EXPECT_NE(ErrorOf("position", R"({"position": [1e999, 0, 0]})").find("number overflow"),
            std::string::npos);
}

TEST(JsonRead, UnknownTypeName) {
  EXPECT_EQ(ErrorOf("work_comand", "{}").rfind("unknown spec type \"work_comand\" (known: ", 0),
            0u);
}

TEST(JsonRead, VariantNeedsExactlyOneKnownKey) {
  EXPECT_EQ(ErrorOf("human_obstacle_info", R"({"laser_point": {}})"),
            "laser_point: unknown kind of human/obstacle info (expected \"point_info\" or "
            "\"human_obstacle_presence\")");
  EXPECT_NE(ErrorOf("human_obstacle_info", "{}").find("exactly one key"), std::string::npos);
}

TEST(JsonRead, NullOptionalIsAbsent) {
  const auto r = FromJsonText<WorkResult>(
      R"({"work_command_id": 1, "pickup_number": 1, "result": true, "cycle_time": null})");
  EXPECT_FALSE(r.cycle_time.has_value());
}

TEST(JsonRead, EveryIssueIsReportedAtOnce) {
  try {
    FromJsonText<WorkCommandList>(R"({"commands": [{"work_command_id": "7"}], "list_id": -3})");
    FAIL() << "expected SpecError";
  } catch (const SpecError& e) {
    // The bad id, four missing mandatory fields and the bad list id.
    EXPECT_EQ(e.issues().size(), 6u) << e.what();
    EXPECT_EQ(e.issues().front().path, "list_id");
  }
}

TEST(JsonRead, ExampleFileIsValidAndRealistic) {
  std::ifstream in(std::string(BINPICK_SOURCE_DIR) + "/examples/work_commands.json");
  ASSERT_TRUE(in);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const auto list = FromJsonText<WorkCommandList>(buffer.str());
  ASSERT_EQ(list.commands.size(), 2u);
  EXPECT_NE(list.commands[0].work_type_id, list.commands[1].work_type_id);
  EXPECT_EQ(list.commands[0].discharge_candidates.areas.size(), 2u);
  EXPECT_FALSE(list.commands[0].additional_info.empty());
}

}  // namespace
}  // namespace binpick::spec
