#pragma once
/// @file
/// The data types of the RRI Human-Collaborative Manipulation Function Interface Specification
/// v1.2 (人協働マニピュレーション機能 インターフェース仕様書), sections 3.2.1 (data types) and 3.2.2
/// (continuous data), as plain C++ value types.
///
/// Conventions:
/// - Mandatory (M) attributes are plain members; optional (O) ones are `std::optional`, or a
///   vector for lists with lower bound 0.
/// - Lists marked "Ord" keep their order; unordered lists are vectors too (order is kept but has
///   no meaning).
/// - Numbers in positions and orientations are interpreted by the crsId registry (crs.h); when
///   `crs_id` is absent the registry's default for that kind of value applies.
/// - Values are not checked on construction; `Validate()` (validation.h) checks a value and the
///   JSON readers (json.h) never return one that fails it.

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace binpick::spec {

/// Spec "Unlimited Natural": an unbounded natural number. 64 bits are ample for every id here.
using Natural = std::uint64_t;
/// 参照座標系 ID: which registered representation (layout and units) a position or pose uses.
using CrsId = Natural;
/// 作業指令 ID.
using WorkCommandId = Natural;
/// ワーク種類 ID.
using WorkTypeId = Natural;
/// 作業指令リスト ID.
using WorkCommandListId = Natural;
/// エラー発生サブシステム ID (see subsystem_id.h for the fixed table).
using SubsystemIdValue = Natural;

// ---------------------------------------------------------------------------------------------
// 3.2.1 Data types
// ---------------------------------------------------------------------------------------------

/// 3.2.1.1 位置 (Position): a position in the work area, as an ordered list of numbers whose
/// meaning (and units) the crsId defines.
struct Position {
  /// 参照座標系 ID (O): the representation; absent means the agreed default (crs.h).
  std::optional<CrsId> crs_id;
  /// 位置 (M, 0..N Ord): the numbers, interpreted by crs_id.
  std::vector<double> position;
};

/// 3.2.1.2 ワールド座標系位置 (WorldPosition): a position relative to the work area's origin.
struct WorldPosition : Position {};

/// 3.2.1.3 センサ座標系位置 (SensorPosition): a position in a detection subsystem's sensor frame;
/// the crsId identifies the frame and the representation.
struct SensorPosition : Position {};

/// 3.2.1.4 位置・姿勢 (Pose): a position and an orientation, each an ordered list of numbers
/// whose meaning the crsId defines.
struct Pose {
  /// 参照座標系 ID (O): the representation; absent means the agreed default (crs.h).
  std::optional<CrsId> crs_id;
  /// 位置 (M, 0..N Ord).
  std::vector<double> position;
  /// 姿勢 (M, 0..N Ord).
  std::vector<double> orientation;
};

/// 3.2.1.5 ワールド座標系位置・姿勢 (WorldPose): a pose relative to the work area's origin.
struct WorldPose : Pose {};

/// 3.2.1.6 ワーク座標系位置・姿勢 (WorkPose): a pose relative to the part's own origin.
struct WorkPose : Pose {};

/// 3.2.1.7 センサ座標系位置・姿勢 (SensorPose): a pose in a detection subsystem's sensor frame.
struct SensorPose : Pose {};

/// 3.2.1.8 3Dエリア (Area3D): a region given by two diagonal corners; a box when the corners are
/// Cartesian. We require start < end on every axis (validation.h).
struct Area3D {
  /// 開始点位置 (M, 1).
  WorldPosition start;
  /// 終了点位置 (M, 1).
  WorldPosition end;
};

/// 3.2.1.9 プロパティ (Property): extra information for a work command; names are agreed
/// beforehand.
struct Property {
  /// 名称 (M, 1).
  std::string name;
  /// 値 (M, 1).
  std::string value;
};

/// 3.2.1.10 排出位置候補エリアリスト (DischargeCandidateAreaList): where discharge detection looks.
struct DischargeCandidateAreaList {
  /// 排出位置候補エリア (O, 0..N Ord).
  std::vector<Area3D> areas;
};

/// 3.2.1.11 作業指令 (WorkCommand): pick a number of parts of one type from one area.
struct WorkCommand {
  /// 作業指令 ID (M, 1): echoed in every WorkResult for this command.
  WorkCommandId work_command_id = 0;
  /// ワーク種類 ID (M, 1): the part type, as registered in work detection.
  WorkTypeId work_type_id = 0;
  /// ピッキング個数 (M, 1): how many parts to pick; at least 1.
  Natural pick_count = 0;
  /// ワークが存在するエリア (M, 1): where the parts are (e.g. the bin).
  Area3D work_area;
  /// 排出位置候補 (M, 1): where they go (e.g. one area per container).
  DischargeCandidateAreaList discharge_candidates;
  /// 追加情報 (O, 0..N): e.g. which arm of a dual-arm robot.
  std::vector<Property> additional_info;
};

/// 3.2.1.12 作業指令リスト (WorkCommandList): the commands the upper app sends in one go.
struct WorkCommandList {
  /// 作業指令リスト ID (O, 1): when set, echoed in the work completion.
  std::optional<WorkCommandListId> list_id;
  /// 作業指令リスト (M, 1..N Ord): executed in order.
  std::vector<WorkCommand> commands;
};

/// 3.2.1.14 エラー情報 (ErrorInfo): why a work failed.
struct ErrorInfo {
  /// エラー発生サブシステム ID (M, 1): the subsystem that caused it (subsystem_id.h).
  SubsystemIdValue subsystem_id = 0;
  /// エラー内容 (M, 1).
  std::string message;
};

/// 3.2.1.13 作業結果 (WorkResult): the outcome of one pick of a work command.
struct WorkResult {
  /// 作業指令 ID (M, 1).
  WorkCommandId work_command_id = 0;
  /// ピックアップ番号 (M, 1): which pick of the command this is (1-based).
  Natural pickup_number = 0;
  /// 作業結果 (M, 1): true on success.
  bool result = false;
  /// サイクルタイム (O, 1): seconds from receiving the command to finishing this pick.
  std::optional<double> cycle_time;
  /// エラー情報 (O, 0..N): why it failed.
  std::vector<ErrorInfo> error_infos;
};

/// 3.2.1.15 ワーク認識結果 (WorkRecognitionResult): one detected part.
struct WorkRecognitionResult {
  /// ワーク種類 ID (M, 1).
  WorkTypeId work_type_id = 0;
  /// 計測時刻 (O, 1): when it was measured (ISO 8601 in binpick), for moving parts.
  std::optional<std::string> measurement_time;
  /// 位置・姿勢 (M, 1): the part's pose in the work detection sensor frame.
  SensorPose pose;
  /// 信頼度 (O, 1): how certain the pose is.
  std::optional<double> confidence;
  /// 把持位置・姿勢 (O, 1): the end-effector pose in the part's frame.
  std::optional<WorkPose> grasp_pose;
  /// 把持容易性 (O, 1): ease of grasping; higher is easier.
  std::optional<double> graspability;
};

/// 3.2.1.16 ワーク認識結果リスト (WorkRecognitionResultList).
struct WorkRecognitionResultList {
  /// ワーク情報 (M, 0..N).
  std::vector<WorkRecognitionResult> works;
};

/// 3.2.1.17 排出位置候補 (DischargeCandidate): a place a part may be put down.
struct DischargeCandidate {
  /// 排出可能エリア (M, 1): in the discharge detection sensor's frame.
  Area3D area;
  /// 信頼度 (O, 1).
  std::optional<double> confidence;
};

/// 3.2.1.18 排出位置検出結果 (DischargeDetectionResult).
struct DischargeDetectionResult {
  /// 作業指令 ID (M, 1): which command this detection was for (detection may be retried).
  WorkCommandId work_command_id = 0;
  /// 排出位置候補 (O, 1..N Ord): best first; empty means none was found (the attribute is
  /// absent).
  std::vector<DischargeCandidate> candidates;
};

/// 3.2.1.21 エリア区分 (AreaCategory).
enum class AreaCategory {
  /// 協調作業範囲: range, speed and force limited; people work here with the manipulator.
  kCollaborative,
  /// 非協働作業範囲: full performance; no people expected.
  kNonCollaborative,
};

/// 3.2.1.20 エリア設定 (AreaSetting): the category of one monitored area.
struct AreaSetting {
  /// 対象エリア (M, 1).
  Area3D area;
  /// エリア区分 (M, 1).
  AreaCategory category = AreaCategory::kNonCollaborative;
};

/// 3.2.1.19 エリア設定リスト (AreaSettingList): what surroundings recognition should watch.
struct AreaSettingList {
  /// エリア設定情報 (M, 0..N).
  std::vector<AreaSetting> settings;
};

// ---------------------------------------------------------------------------------------------
// 3.2.2 Continuous data
// ---------------------------------------------------------------------------------------------

/// 3.2.2.3 点情報 (PointInfo): one measured point of a person or obstacle (a cloud point, a depth
/// pixel, a laser return).
struct PointInfo {
  /// 位置 (M, 1): in the WS recognition sensor frame.
  SensorPosition position;
};

/// 3.2.2.4 人・障害物有無 (HumanObstaclePresence): whether anything is inside an area.
struct HumanObstaclePresence {
  /// 対象エリア (M, 1).
  Area3D area;
  /// 人・障害物有無 (M, 1).
  bool present = false;
};

/// 3.2.2.2 人・障害物情報 (HumanObstacleInfo): the spec's abstract type, as a closed variant of its
/// two derived types.
using HumanObstacleInfo = std::variant<PointInfo, HumanObstaclePresence>;

/// 3.2.2.1 WS内認識結果 (WSRecognitionResult).
struct WsRecognitionResult {
  /// 人・障害物 (M, 0..N).
  std::vector<HumanObstacleInfo> obstacles;
};

/// 3.2.2.6 侵入物有無情報 (IntrusionInfo).
struct IntrusionInfo {
  /// エリア区分 (M, 1).
  AreaCategory category = AreaCategory::kNonCollaborative;
  /// 侵入物有無 (M, 1).
  bool intruded = false;
};

/// 3.2.2.5 周辺環境認識結果 (SurroundingRecognitionResult): published every cycle with at least
/// one category, so that the receiver knows the subsystem is alive.
struct SurroundingRecognitionResult {
  /// 侵入物検出情報 (M, 1..N).
  std::vector<IntrusionInfo> intrusions;
};

// ---------------------------------------------------------------------------------------------
// 3.2.3 Enumerations of the event-driven interfaces
// ---------------------------------------------------------------------------------------------

/// 3.2.3.2 作業指令応答 (WorkCommandResponse): whether a work command list was taken. It is the
/// reception state, not the work result.
enum class WorkCommandResponse {
  /// コマンド受理: received.
  kReceived,
  /// 動作中: cannot take a new command now; may once the current one is finished.
  kBusy,
  /// 実行不能: cannot operate (e.g. hardware); needs recovery before it takes commands again.
  kFatalError,
};

/// 3.2.3.10 設定結果 (SettingResult).
enum class SettingResult {
  /// 成功: every area was set.
  kSucceeded,
  /// 失敗: some areas could not be set.
  kFailed,
};

/// The in-parameters of 3.2.3.7 ワークを認識する (recognize works), bundled as one value so that
/// it can be logged, validated and sent as JSON.
struct WorkRecognitionRequest {
  /// 作業指令 ID (M).
  WorkCommandId work_command_id = 0;
  /// ワーク種類 ID (M).
  WorkTypeId work_type_id = 0;
  /// 対象エリア (M).
  Area3D area;
  /// 追加情報 (0..N Ord).
  std::vector<Property> properties;
};

/// The in-parameters of 3.2.3.8 排出位置を検出する (detect discharge position). binpick extensions:
/// the work command id travels with the request so that the result can carry it (3.2.1.18), and
/// the manipulation module may say how big the held part is as it will be set down.
struct DischargeDetectionRequest {
  /// 作業指令 ID (extension; echoed in the result).
  WorkCommandId work_command_id = 0;
  /// 排出位置候補エリアリスト (0..N Ord).
  std::vector<Area3D> areas;
  /// 保持ワーク外形 (extension, 0 or 3 numbers): the held part's extent along the candidate
  /// areas' x, y and z as it will be set down, m. A place must fit it one way round or turned a
  /// quarter about z. Empty: the detector's own footprint for the part.
  std::vector<double> part_extent_m;
};

}  // namespace binpick::spec
