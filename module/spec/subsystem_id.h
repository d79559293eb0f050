#pragma once
/// @file
/// The fixed table of subsystem ids carried in ErrorInfo::subsystem_id (spec 3.2.1.14:
/// エラー発生サブシステム ID). The numbers are part of binpick's wire format: never renumber.

#include <optional>
#include <string_view>
#include <vector>

#include "binpick/module/spec/types.h"

namespace binpick::spec {

enum class SubsystemId : SubsystemIdValue {
  /// 人協働マニピュレーションモジュール: the module itself (internal causes).
  kManipulationModule = 1,
  /// ワーク検出サブシステム.
  kWorkDetection = 2,
  /// 排出位置検出サブシステム.
  kDischargeDetection = 3,
  /// 周辺環境認識サブシステム.
  kSurroundingsRecognition = 4,
  /// WS内環境認識サブシステム.
  kWsRecognition = 5,
  /// マニピュレータ (robot and its controller, end effector included).
  kRobotController = 6,
  /// 上位アプリ.
  kUpperApp = 7,
};

struct SubsystemEntry {
  SubsystemId id;
  std::string_view name;  ///< snake_case English, e.g. "work_detection".
  std::string_view ja;    ///< The spec's Japanese name.
};

/// The whole table, in id order.
const std::vector<SubsystemEntry>& SubsystemTable();

/// The entry for a wire value, or nullopt when the value is not in the table.
std::optional<SubsystemEntry> FindSubsystem(SubsystemIdValue value);

/// The wire value of `id`.
constexpr SubsystemIdValue ToValue(SubsystemId id) { return static_cast<SubsystemIdValue>(id); }

}  // namespace binpick::spec
