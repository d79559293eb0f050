#include "binpick/module/spec/module_state.h"

namespace binpick::spec {
namespace {

struct StateRow {
  ModuleState state;
  std::string_view name;
  std::string_view ja;
  std::optional<ModuleState> parent;
};

struct TriggerRow {
  ModuleTrigger trigger;
  std::string_view name;
  std::string_view ja;
};

constexpr StateRow kStates[] = {
    {ModuleState::kInitializing, "initializing", "初期化中", std::nullopt},
    {ModuleState::kIdle, "idle", "待機中", std::nullopt},
    {ModuleState::kRunning, "running", "実行中", std::nullopt},
    {ModuleState::kPreparing, "preparing", "作業準備中", ModuleState::kRunning},
    {ModuleState::kWorking, "working", "作業中", ModuleState::kRunning},
    {ModuleState::kNonCollaborative, "non_collaborative", "非協働作業中", ModuleState::kWorking},
    {ModuleState::kCollaborative, "collaborative", "協働作業中", ModuleState::kWorking},
    {ModuleState::kPaused, "paused", "一時停止中", ModuleState::kRunning},
    {ModuleState::kFaultStopped, "fault_stopped", "故障停止中", std::nullopt},
    {ModuleState::kShuttingDown, "shutting_down", "終了処理中", std::nullopt},
    {ModuleState::kEnd, "end", "終了", std::nullopt},
};

constexpr TriggerRow kTriggers[] = {
    {ModuleTrigger::kInitializationSucceeded, "initialization_succeeded", "初期化成功"},
    {ModuleTrigger::kWorkStartCommand, "work_start_command", "作業開始指令"},
    {ModuleTrigger::kPreparationSucceeded, "preparation_succeeded", "作業準備成功"},
    {ModuleTrigger::kPreparationFailed, "preparation_failed", "作業準備失敗"},
    {ModuleTrigger::kCollaborationStart, "collaboration_start", "協働作業開始"},
    {ModuleTrigger::kCollaborationEnd, "collaboration_end", "協働作業終了"},
    {ModuleTrigger::kWorkComplete, "work_complete", "作業完了"},
    {ModuleTrigger::kWorkEndCommand, "work_end_command", "作業終了指令"},
    {ModuleTrigger::kWorkInterruptCommand, "work_interrupt_command", "作業中断指令"},
    {ModuleTrigger::kPause, "pause", "一時停止"},
    {ModuleTrigger::kPauseRelease, "pause_release", "一時停止解除"},
    {ModuleTrigger::kSystemShutdownCommand, "system_shutdown_command", "システム終了命令"},
    {ModuleTrigger::kShutdownSucceeded, "shutdown_succeeded", "終了処理成功"},
    {ModuleTrigger::kInitializationFailed, "initialization_failed", "(拡張) 初期化失敗"},
    {ModuleTrigger::kFatalError, "fatal_error", "(拡張) 故障検知"},
    {ModuleTrigger::kRecover, "recover", "(拡張) 復旧"},
};

const StateRow& Row(ModuleState state) {
  for (const auto& row : kStates) {
    if (row.state == state) return row;
  }
  return kStates[0];  // Unreachable: every enumerator has a row (tested).
}

const TriggerRow& Row(ModuleTrigger trigger) {
  for (const auto& row : kTriggers) {
    if (row.trigger == trigger) return row;
  }
  return kTriggers[0];  // Unreachable: every enumerator has a row (tested).
}

}  // namespace

std::string_view StateName(ModuleState state) { return Row(state).name; }
std::string_view StateNameJa(ModuleState state) { return Row(state).ja; }
std::string_view TriggerName(ModuleTrigger trigger) { return Row(trigger).name; }
std::string_view TriggerNameJa(ModuleTrigger trigger) { return Row(trigger).ja; }

std::optional<ModuleState> StateFromName(std::string_view name) {
  for (const auto& row : kStates) {
    if (row.name == name) return row.state;
  }
  return std::nullopt;
}

std::optional<ModuleTrigger> TriggerFromName(std::string_view name) {
  for (const auto& row : kTriggers) {
    if (row.name == name) return row.trigger;
  }
  return std::nullopt;
}

std::optional<ModuleState> ParentState(ModuleState state) { return Row(state).parent; }

bool IsWithin(ModuleState state, ModuleState ancestor) {
  for (std::optional<ModuleState> s = state; s; s = ParentState(*s)) {
    if (*s == ancestor) return true;
  }
  return false;
}

}  // namespace binpick::spec
