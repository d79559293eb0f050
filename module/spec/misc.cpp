// Small tables of module/spec: error text, enum names, subsystem ids.
#include "binpick/module/spec/enums.h"
#include "binpick/module/spec/error.h"
#include "binpick/module/spec/subsystem_id.h"

namespace binpick::spec {
namespace {

std::string JoinIssues(const std::vector<Issue>& issues) {
  std::string text;
  for (const auto& issue : issues) {
    if (!text.empty()) text += "\n";
    text += issue.ToString();
  }
  return text;
}

}  // namespace

std::string Issue::ToString() const { return path.empty() ? message : path + ": " + message; }

SpecError::SpecError(std::vector<Issue> issues)
    : std::runtime_error(JoinIssues(issues)), issues_(std::move(issues)) {}

SpecError::SpecError(std::string path, std::string message)
    : SpecError(std::vector<Issue>{{std::move(path), std::move(message)}}) {}

SpecError SpecError::Under(const std::string& prefix) const {
  std::vector<Issue> moved;
  for (const Issue& issue : issues_) moved.push_back({issue.path.empty() ? prefix : prefix + "." + issue.path, issue.message});
  return SpecError(std::move(moved));
}

template <>
const std::vector<EnumEntry<AreaCategory>>& EnumEntries<AreaCategory>() {
  static const std::vector<EnumEntry<AreaCategory>> entries = {
      {AreaCategory::kCollaborative, "collaborative", "協調作業範囲"},
      {AreaCategory::kNonCollaborative, "non_collaborative", "非協働作業範囲"},
  };
  return entries;
}

template <>
const std::vector<EnumEntry<WorkCommandResponse>>& EnumEntries<WorkCommandResponse>() {
  static const std::vector<EnumEntry<WorkCommandResponse>> entries = {
      {WorkCommandResponse::kReceived, "received", "コマンド受理"},
      {WorkCommandResponse::kBusy, "busy", "動作中"},
      {WorkCommandResponse::kFatalError, "fatal_error", "実行不能"},
  };
  return entries;
}

template <>
const std::vector<EnumEntry<SettingResult>>& EnumEntries<SettingResult>() {
  static const std::vector<EnumEntry<SettingResult>> entries = {
      {SettingResult::kSucceeded, "succeeded", "成功"},
      {SettingResult::kFailed, "failed", "失敗"},
  };
  return entries;
}

const std::vector<SubsystemEntry>& SubsystemTable() {
  static const std::vector<SubsystemEntry> table = {
      {SubsystemId::kManipulationModule, "manipulation_module", "人協働マニピュレーションモジュール"},
      {SubsystemId::kWorkDetection, "work_detection", "ワーク検出サブシステム"},
      {SubsystemId::kDischargeDetection, "discharge_detection", "排出位置検出サブシステム"},
      {SubsystemId::kSurroundingsRecognition, "surroundings_recognition",
       "周辺環境認識サブシステム"},
      {SubsystemId::kWsRecognition, "ws_recognition", "WS内環境認識サブシステム"},
      {SubsystemId::kRobotController, "robot_controller", "マニピュレータ (ロボット・コントローラ)"},
      {SubsystemId::kUpperApp, "upper_app", "上位アプリ"},
  };
  return table;
}

std::optional<SubsystemEntry> FindSubsystem(SubsystemIdValue value) {
  for (const auto& entry : SubsystemTable()) {
    if (ToValue(entry.id) == value) return entry;
  }
  return std::nullopt;
}

}  // namespace binpick::spec
