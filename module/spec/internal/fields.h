#pragma once
/// @file
/// The one table of every spec type's attributes: JSON key, spec name (Japanese and English),
/// M/O and multiplicity. JSON reading and writing, validation and docs/spec-mapping.md are all
/// driven from here, so a field is described exactly once.
///
/// Each `Reflect<T>` has `info` (the type) and `Fields(s, v)`, which calls `v(FieldInfo, member)`
/// for every attribute in spec order; `s` may be const or not.

#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "binpick/module/spec/types.h"

namespace binpick::spec::internal {

enum class Presence { kMandatory, kOptional };

struct FieldInfo {
  const char* key;           ///< JSON key (snake_case English).
  const char* ja;            ///< Spec attribute name, Japanese (the authority).
  const char* en;            ///< Spec attribute name, English.
  Presence presence;         ///< M or O in the spec.
  const char* multiplicity;  ///< As the spec writes it: "1", "0..N", "1..N Ord", ...
};

struct TypeInfo {
  const char* cpp;      ///< C++ name in binpick::spec.
  const char* section;  ///< Spec section.
  const char* ja;       ///< Spec type name, Japanese.
  const char* en;       ///< Spec type name, English.
  const char* name;     ///< The name `binpick validate --type` takes (snake_case).
};

inline constexpr Presence kM = Presence::kMandatory;
inline constexpr Presence kO = Presence::kOptional;

template <class T>
struct Reflect;  // Specialised for every struct type below.

template <>
struct Reflect<Position> {
  static constexpr TypeInfo info{"Position", "3.2.1.1", "位置", "Position", "position"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"crs_id", "参照座標系 ID", "crsId", kO, "1"}, s.crs_id);
    v(FieldInfo{"position", "位置", "Position", kM, "0..N Ord"}, s.position);
  }
};

template <>
struct Reflect<WorldPosition> {
  static constexpr TypeInfo info{"WorldPosition", "3.2.1.2", "ワールド座標系位置", "World position",
                                 "world_position"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    Reflect<Position>::Fields(s, v);
  }
};

template <>
struct Reflect<SensorPosition> {
  static constexpr TypeInfo info{"SensorPosition", "3.2.1.3", "センサ座標系位置", "Sensor position",
                                 "sensor_position"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    Reflect<Position>::Fields(s, v);
  }
};

template <>
struct Reflect<Pose> {
  static constexpr TypeInfo info{"Pose", "3.2.1.4", "位置・姿勢", "Pose", "pose"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"crs_id", "参照座標系 ID", "crsId", kO, "1"}, s.crs_id);
    v(FieldInfo{"position", "位置", "Position", kM, "0..N Ord"}, s.position);
    v(FieldInfo{"orientation", "姿勢", "Orientation", kM, "0..N Ord"}, s.orientation);
  }
};

template <>
struct Reflect<WorldPose> {
  static constexpr TypeInfo info{"WorldPose", "3.2.1.5", "ワールド座標系位置・姿勢", "World pose",
                                 "world_pose"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    Reflect<Pose>::Fields(s, v);
  }
};

template <>
struct Reflect<WorkPose> {
  static constexpr TypeInfo info{"WorkPose", "3.2.1.6", "ワーク座標系位置・姿勢", "Work pose",
                                 "work_pose"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    Reflect<Pose>::Fields(s, v);
  }
};

template <>
struct Reflect<SensorPose> {
  static constexpr TypeInfo info{"SensorPose", "3.2.1.7", "センサ座標系位置・姿勢", "Sensor pose",
                                 "sensor_pose"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    Reflect<Pose>::Fields(s, v);
  }
};

template <>
struct Reflect<Area3D> {
  static constexpr TypeInfo info{"Area3D", "3.2.1.8", "3Dエリア", "3D area", "area3d"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"start", "開始点位置", "Start position", kM, "1"}, s.start);
    v(FieldInfo{"end", "終了点位置", "End position", kM, "1"}, s.end);
  }
};

template <>
struct Reflect<Property> {
  static constexpr TypeInfo info{"Property", "3.2.1.9", "プロパティ", "Property", "property"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"name", "名称", "Name", kM, "1"}, s.name);
    v(FieldInfo{"value", "値", "Value", kM, "1"}, s.value);
  }
};

template <>
struct Reflect<DischargeCandidateAreaList> {
  static constexpr TypeInfo info{"DischargeCandidateAreaList", "3.2.1.10",
                                 "排出位置候補エリアリスト", "Discharge candidate area list",
                                 "discharge_candidate_area_list"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"areas", "排出位置候補エリア", "Discharge candidate area", kO, "0..N Ord"},
      s.areas);
  }
};

template <>
struct Reflect<WorkCommand> {
  static constexpr TypeInfo info{"WorkCommand", "3.2.1.11", "作業指令", "Work command",
                                 "work_command"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"work_command_id", "作業指令 ID", "Work command ID", kM, "1"}, s.work_command_id);
    v(FieldInfo{"work_type_id", "ワーク種類 ID", "Work type ID", kM, "1"}, s.work_type_id);
    v(FieldInfo{"pick_count", "ピッキング個数", "Pick count", kM, "1"}, s.pick_count);
    v(FieldInfo{"work_area", "ワークが存在するエリア", "Work area", kM, "1"}, s.work_area);
    v(FieldInfo{"discharge_candidates", "排出位置候補", "Discharge candidates", kM, "1"},
      s.discharge_candidates);
    v(FieldInfo{"additional_info", "追加情報", "Additional information", kO, "0..N"},
      s.additional_info);
  }
};

template <>
struct Reflect<WorkCommandList> {
  static constexpr TypeInfo info{"WorkCommandList", "3.2.1.12", "作業指令リスト",
                                 "Work command list", "work_command_list"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"list_id", "作業指令リスト ID", "Work command list ID", kO, "1"}, s.list_id);
    v(FieldInfo{"commands", "作業指令リスト", "Work commands", kM, "1..N Ord"}, s.commands);
  }
};

template <>
struct Reflect<WorkResult> {
  static constexpr TypeInfo info{"WorkResult", "3.2.1.13", "作業結果", "Work result",
                                 "work_result"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"work_command_id", "作業指令 ID", "Work command ID", kM, "1"}, s.work_command_id);
    v(FieldInfo{"pickup_number", "ピックアップ番号", "Pickup number", kM, "1"}, s.pickup_number);
    v(FieldInfo{"result", "作業結果", "Result", kM, "1"}, s.result);
    v(FieldInfo{"cycle_time", "サイクルタイム", "Cycle time", kO, "1"}, s.cycle_time);
    v(FieldInfo{"error_infos", "エラー情報", "Error information", kO, "0..N"}, s.error_infos);
  }
};

template <>
struct Reflect<ErrorInfo> {
  static constexpr TypeInfo info{"ErrorInfo", "3.2.1.14", "エラー情報", "Error information",
                                 "error_info"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"subsystem_id", "エラー発生サブシステム ID", "Error subsystem ID", kM, "1"},
      s.subsystem_id);
    v(FieldInfo{"message", "エラー内容", "Error message", kM, "1"}, s.message);
  }
};

template <>
struct Reflect<WorkRecognitionResult> {
  static constexpr TypeInfo info{"WorkRecognitionResult", "3.2.1.15", "ワーク認識結果",
                                 "Work recognition result", "work_recognition_result"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"work_type_id", "ワーク種類 ID", "Work type ID", kM, "1"}, s.work_type_id);
    v(FieldInfo{"measurement_time", "計測時刻", "Measurement time", kO, "1"}, s.measurement_time);
    v(FieldInfo{"pose", "位置・姿勢", "Pose", kM, "1"}, s.pose);
    v(FieldInfo{"confidence", "信頼度", "Confidence", kO, "1"}, s.confidence);
    v(FieldInfo{"grasp_pose", "把持位置・姿勢", "Grasp pose", kO, "1"}, s.grasp_pose);
    v(FieldInfo{"graspability", "把持容易性", "Graspability", kO, "1"}, s.graspability);
  }
};

template <>
struct Reflect<WorkRecognitionResultList> {
  static constexpr TypeInfo info{"WorkRecognitionResultList", "3.2.1.16", "ワーク認識結果リスト",
                                 "Work recognition result list", "work_recognition_result_list"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"works", "ワーク情報", "Works", kM, "0..N"}, s.works);
  }
};

template <>
struct Reflect<DischargeCandidate> {
  static constexpr TypeInfo info{"DischargeCandidate", "3.2.1.17", "排出位置候補",
                                 "Discharge candidate", "discharge_candidate"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"area", "排出可能エリア", "Dischargeable area", kM, "1"}, s.area);
    v(FieldInfo{"confidence", "信頼度", "Confidence", kO, "1"}, s.confidence);
  }
};

template <>
struct Reflect<DischargeDetectionResult> {
  static constexpr TypeInfo info{"DischargeDetectionResult", "3.2.1.18", "排出位置検出結果",
                                 "Discharge detection result", "discharge_detection_result"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"work_command_id", "作業指令 ID", "Work command ID", kM, "1"}, s.work_command_id);
    v(FieldInfo{"candidates", "排出位置候補", "Discharge candidates", kO, "1..N Ord"},
      s.candidates);
  }
};

template <>
struct Reflect<AreaSettingList> {
  static constexpr TypeInfo info{"AreaSettingList", "3.2.1.19", "エリア設定リスト",
                                 "Area setting list", "area_setting_list"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"settings", "エリア設定情報", "Area settings", kM, "0..N"}, s.settings);
  }
};

template <>
struct Reflect<AreaSetting> {
  static constexpr TypeInfo info{"AreaSetting", "3.2.1.20", "エリア設定", "Area setting",
                                 "area_setting"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"area", "対象エリア", "Area", kM, "1"}, s.area);
    v(FieldInfo{"category", "エリア区分", "Area category", kM, "1"}, s.category);
  }
};

template <>
struct Reflect<WsRecognitionResult> {
  static constexpr TypeInfo info{"WsRecognitionResult", "3.2.2.1", "WS内認識結果",
                                 "WS recognition result", "ws_recognition_result"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"obstacles", "人・障害物", "Humans and obstacles", kM, "0..N"}, s.obstacles);
  }
};

template <>
struct Reflect<PointInfo> {
  static constexpr TypeInfo info{"PointInfo", "3.2.2.3", "点情報", "Point information",
                                 "point_info"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"position", "位置", "Position", kM, "1"}, s.position);
  }
};

template <>
struct Reflect<HumanObstaclePresence> {
  static constexpr TypeInfo info{"HumanObstaclePresence", "3.2.2.4", "人・障害物有無",
                                 "Human/obstacle presence", "human_obstacle_presence"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"area", "対象エリア", "Area", kM, "1"}, s.area);
    v(FieldInfo{"present", "人・障害物有無", "Present", kM, "1"}, s.present);
  }
};

template <>
struct Reflect<SurroundingRecognitionResult> {
  static constexpr TypeInfo info{"SurroundingRecognitionResult", "3.2.2.5", "周辺環境認識結果",
                                 "Surrounding recognition result",
                                 "surrounding_recognition_result"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"intrusions", "侵入物検出情報", "Intrusion information", kM, "1..N"},
      s.intrusions);
  }
};

template <>
struct Reflect<IntrusionInfo> {
  static constexpr TypeInfo info{"IntrusionInfo", "3.2.2.6", "侵入物有無情報",
                                 "Intrusion information", "intrusion_info"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"category", "エリア区分", "Area category", kM, "1"}, s.category);
    v(FieldInfo{"intruded", "侵入物有無", "Intruded", kM, "1"}, s.intruded);
  }
};

template <>
struct Reflect<WorkRecognitionRequest> {
  static constexpr TypeInfo info{"WorkRecognitionRequest", "3.2.3.7", "ワークを認識する (引数)",
                                 "Recognize works (in-parameters)", "work_recognition_request"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"work_command_id", "作業指令 ID", "Work command ID", kM, "1"}, s.work_command_id);
    v(FieldInfo{"work_type_id", "ワーク種類 ID", "Work type ID", kM, "1"}, s.work_type_id);
    v(FieldInfo{"area", "対象エリア", "Area", kM, "1"}, s.area);
    v(FieldInfo{"properties", "追加情報", "Additional information", kO, "0..N Ord"},
      s.properties);
  }
};

template <>
struct Reflect<DischargeDetectionRequest> {
  static constexpr TypeInfo info{"DischargeDetectionRequest", "3.2.3.8",
                                 "排出位置を検出する (引数)",
                                 "Detect discharge position (in-parameters)",
                                 "discharge_detection_request"};
  template <class S, class V>
  static void Fields(S& s, V&& v) {
    v(FieldInfo{"work_command_id", "作業指令 ID (拡張)", "Work command ID (binpick extension)", kM,
                "1"},
      s.work_command_id);
    v(FieldInfo{"areas", "排出位置候補エリアリスト", "Discharge candidate areas", kO, "0..N Ord"},
      s.areas);
    v(FieldInfo{"part_extent_m", "保持ワーク外形 (拡張)", "Held part's extent, m (binpick extension)", kO,
                "0..3 Ord"},
      s.part_extent_m);
  }
};

}  // namespace binpick::spec::internal

namespace binpick::spec::internal {

/// Every reflected struct type, for explicit instantiation and the type-name registry.
#define BINPICK_SPEC_STRUCT_TYPES(X)                                                         \
  X(Position) X(WorldPosition) X(SensorPosition) X(Pose) X(WorldPose) X(WorkPose)            \
  X(SensorPose) X(Area3D) X(Property) X(DischargeCandidateAreaList) X(WorkCommand)           \
  X(WorkCommandList) X(WorkResult) X(ErrorInfo) X(WorkRecognitionResult)                     \
  X(WorkRecognitionResultList) X(DischargeCandidate) X(DischargeDetectionResult)             \
  X(AreaSettingList) X(AreaSetting) X(WsRecognitionResult) X(PointInfo)                      \
  X(HumanObstaclePresence) X(SurroundingRecognitionResult) X(IntrusionInfo)                  \
  X(WorkRecognitionRequest) X(DischargeDetectionRequest)

/// The enumerations, with their type names for `--type`.
#define BINPICK_SPEC_ENUM_TYPES(X) \
  X(AreaCategory, "area_category") \
  X(WorkCommandResponse, "work_command_response") X(SettingResult, "setting_result")

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};

template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};

/// "a.b", "a" + "b"; the root path is empty.
inline std::string Join(const std::string& path, const char* key) {
  return path.empty() ? std::string(key) : path + "." + key;
}
inline std::string Index(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

/// A number as error messages show it: up to 10 significant digits, "nan", "inf".
inline std::string Num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace binpick::spec::internal
