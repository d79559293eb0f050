#pragma once
/// @file
/// The states and triggers of the manipulation module's state machine (spec 2.3,
/// 人協働マニピュレーションモジュールの状態遷移). The machine itself lives in module/core; the
/// names live here because the module's interface (interfaces.h) reports them.

#include <cstdint>
#include <optional>
#include <string_view>

namespace binpick::spec {

/// Every state of spec 2.3. Composite states hold others: Running holds Preparing, Working and
/// Paused; Working holds NonCollaborative and Collaborative. The machine is always in a leaf.
enum class ModuleState {
  kInitializing,      ///< 初期化中 (leaf)
  kIdle,              ///< 待機中 (leaf)
  kRunning,           ///< 実行中 (composite: Preparing, Working, Paused)
  kPreparing,         ///< 作業準備中 (leaf, in Running)
  kWorking,           ///< 作業中 (composite in Running: NonCollaborative, Collaborative)
  kNonCollaborative,  ///< 非協働作業中 (leaf, in Working)
  kCollaborative,     ///< 協働作業中 (leaf, in Working)
  kPaused,            ///< 一時停止中 (leaf, in Running)
  kFaultStopped,      ///< 故障停止中 (leaf)
  kShuttingDown,      ///< 終了処理中 (leaf)
  kEnd,               ///< 終了 (final)
};

/// Every trigger of spec 2.3, and binpick's extensions (marked).
enum class ModuleTrigger {
  kInitializationSucceeded,  ///< 初期化成功
  kWorkStartCommand,         ///< 作業開始指令
  kPreparationSucceeded,     ///< 作業準備成功
  kPreparationFailed,        ///< 作業準備失敗
  kCollaborationStart,       ///< 協働作業開始
  kCollaborationEnd,         ///< 協働作業終了
  kWorkComplete,             ///< 作業完了
  kWorkEndCommand,           ///< 作業終了指令
  kWorkInterruptCommand,     ///< 作業中断指令 (fired when the named command has finished)
  kPause,                    ///< 一時停止
  kPauseRelease,             ///< 一時停止解除
  kSystemShutdownCommand,    ///< システム終了命令
  kShutdownSucceeded,        ///< 終了処理成功
  kInitializationFailed,     ///< extension: initialisation found a fault
  kFatalError,               ///< extension: a fault that stops all work
  kRecover,                  ///< extension: the fault was cleared (like PackML's Clear)
};

/// snake_case name, e.g. "non_collaborative".
std::string_view StateName(ModuleState state);
/// snake_case name, e.g. "work_start_command".
std::string_view TriggerName(ModuleTrigger trigger);
/// The spec's Japanese name, e.g. "非協働作業中".
std::string_view StateNameJa(ModuleState state);
/// The spec's Japanese name (extensions: an English note).
std::string_view TriggerNameJa(ModuleTrigger trigger);
/// The state/trigger with that snake_case name, or nullopt.
std::optional<ModuleState> StateFromName(std::string_view name);
std::optional<ModuleTrigger> TriggerFromName(std::string_view name);

/// The composite directly holding `state`, or nullopt at top level.
std::optional<ModuleState> ParentState(ModuleState state);
/// True when `state` is `ancestor` or lies (transitively) inside it.
bool IsWithin(ModuleState state, ModuleState ancestor);

inline constexpr ModuleState kAllStates[] = {
    ModuleState::kInitializing,  ModuleState::kIdle,          ModuleState::kRunning,
    ModuleState::kPreparing,     ModuleState::kWorking,       ModuleState::kNonCollaborative,
    ModuleState::kCollaborative, ModuleState::kPaused,        ModuleState::kFaultStopped,
    ModuleState::kShuttingDown,  ModuleState::kEnd};
inline constexpr ModuleState kLeafStates[] = {
    ModuleState::kInitializing,     ModuleState::kIdle,          ModuleState::kPreparing,
    ModuleState::kNonCollaborative, ModuleState::kCollaborative, ModuleState::kPaused,
    ModuleState::kFaultStopped,     ModuleState::kShuttingDown,  ModuleState::kEnd};
inline constexpr ModuleTrigger kAllTriggers[] = {
    ModuleTrigger::kInitializationSucceeded, ModuleTrigger::kWorkStartCommand,
    ModuleTrigger::kPreparationSucceeded,    ModuleTrigger::kPreparationFailed,
    ModuleTrigger::kCollaborationStart,      ModuleTrigger::kCollaborationEnd,
    ModuleTrigger::kWorkComplete,            ModuleTrigger::kWorkEndCommand,
    ModuleTrigger::kWorkInterruptCommand,    ModuleTrigger::kPause,
    ModuleTrigger::kPauseRelease,            ModuleTrigger::kSystemShutdownCommand,
    ModuleTrigger::kShutdownSucceeded,       ModuleTrigger::kInitializationFailed,
    ModuleTrigger::kFatalError,              ModuleTrigger::kRecover};

/// One state change as the module reports it: the leaf left, the trigger, the leaf entered, and
/// a sequence number that increases by one with every change.
struct StateChange {
  std::uint64_t sequence = 0;
  ModuleState from = ModuleState::kInitializing;
  ModuleTrigger trigger = ModuleTrigger::kInitializationSucceeded;
  ModuleState to = ModuleState::kInitializing;
};

}  // namespace binpick::spec
