#pragma once
/// @file
/// The operations of spec 3.2.3 (インターフェース定義 (イベントドリブンデータ)) and the continuous
/// streams of 3.2.2 as abstract C++ classes. Each side of an arrow in the cell diagram can be
/// binpick's own implementation or a third party's, in-process or behind a transport; nothing
/// here knows which. No implementation belongs in this file.
///
/// Threading: every method may be called from any thread. Listener and subscriber callbacks
/// are called from a thread of the implementation's choosing, never concurrently for one
/// subscription, and in the order of the events.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "binpick/module/spec/module_state.h"
#include "binpick/module/spec/stop_condition.h"
#include "binpick/module/spec/types.h"

namespace binpick::spec {

/// The answer to an operation that the spec gives no return value (interrupt, end,
/// collaboration, pause, shutdown): accepted, or refused with the reason. binpick extension:
/// the spec says nothing of refusals; a refused call changes nothing.
struct [[nodiscard]] OperationResult {
  bool accepted = false;
  /// Why it was refused (empty when accepted), e.g. "pause is not accepted in state idle
  /// (accepted in: non_collaborative, collaborative)".
  std::string reason;

  static OperationResult Accepted() { return {true, {}}; }
  static OperationResult Refused(std::string why) { return {false, std::move(why)}; }
  explicit operator bool() const { return accepted; }
};

/// Keeps a stream subscription alive; unsubscribes when destroyed or reset. Move-only.
class Subscription {
 public:
  Subscription() = default;
  explicit Subscription(std::function<void()> unsubscribe) : unsubscribe_(std::move(unsubscribe)) {}
  Subscription(Subscription&& other) noexcept : unsubscribe_(std::exchange(other.unsubscribe_, {})) {}
  Subscription& operator=(Subscription&& other) noexcept {
    if (this != &other) {
      Reset();
      unsubscribe_ = std::exchange(other.unsubscribe_, {});
    }
    return *this;
  }
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;
  ~Subscription() { Reset(); }

  /// Unsubscribes now; after it returns no callback of this subscription runs again.
  void Reset() {
    if (unsubscribe_) std::exchange(unsubscribe_, {})();
  }
  [[nodiscard]] bool active() const { return static_cast<bool>(unsubscribe_); }

 private:
  std::function<void()> unsubscribe_;
};

/// What the manipulation module tells the upper app: 3.2.3.5 作業結果を伝達する, 3.2.3.6
/// 作業完了を伝達する, and (binpick extension) every state change of spec 2.3.
class ModuleListener {
 public:
  virtual ~ModuleListener() = default;
  /// 3.2.3.5: one pick of a work command finished, successfully or not.
  virtual void OnWorkResult(const WorkResult& result) = 0;
  /// 3.2.3.6: every command of a list is done; carries the list id when the list had one.
  virtual void OnWorkCompletion(std::optional<WorkCommandListId> list_id) = 0;
  /// The state machine moved (extension; the spec leaves state reporting open).
  virtual void OnStateChanged(const StateChange& change) = 0;
};

/// The manipulation module as the upper app sees it (3.2.3.1 to 3.2.3.13).
class ManipulationModule {
 public:
  virtual ~ManipulationModule() = default;

  /// 3.2.3.1 作業指令を伝達する: hand over a work command list. The response is the reception
  /// state (received, busy, fatal error), not the work result.
  [[nodiscard]] virtual WorkCommandResponse SendWorkCommandList(const WorkCommandList& list) = 0;
  /// 3.2.3.3 作業を中断する: finish the commands up to and including `last_command_id`, then
  /// stop and go Idle.
  virtual OperationResult InterruptWork(WorkCommandId last_command_id) = 0;
  /// 3.2.3.4 作業を終了する: abort what is running and go Idle.
  virtual OperationResult EndWork() = 0;
  /// 3.2.3.11 協調作業を制御する: start collaborative work (manual command).
  virtual OperationResult StartCollaboration() = 0;
  /// 3.2.3.11: end collaborative work (manual command).
  virtual OperationResult EndCollaboration() = 0;
  /// 3.2.3.12 一時停止を制御する: pause.
  virtual OperationResult Pause() = 0;
  /// 3.2.3.12: release the pause; work resumes in the sub-state it was paused in.
  virtual OperationResult ReleasePause() = 0;
  /// 3.2.3.13 システムを終了する: shut the system down.
  virtual OperationResult ShutDown() = 0;

  /// Registers a listener for results, completions and state changes. The listener must stay
  /// alive while the subscription is active.
  virtual Subscription AddListener(ModuleListener* listener) = 0;
};

/// The work detection subsystem (ワーク検出サブシステム), 3.2.3.7 ワークを認識する.
class WorkDetector {
 public:
  virtual ~WorkDetector() = default;
  /// Recognises the parts of `request.work_type_id` inside `request.area`, best first. Returns
  /// what was found by the time `stop` says so. An unknown work type id throws SpecError.
  [[nodiscard]] virtual WorkRecognitionResultList Recognize(const WorkRecognitionRequest& request,
                                                            const StopCondition& stop) = 0;
};

/// The discharge position detection subsystem (排出位置検出サブシステム), 3.2.3.8.
class DischargeDetector {
 public:
  virtual ~DischargeDetector() = default;
  /// Free places inside the requested areas, best first; no candidates when nothing fits.
  [[nodiscard]] virtual DischargeDetectionResult DetectDischargePosition(
      const DischargeDetectionRequest& request, const StopCondition& stop) = 0;
};

/// The outcome of 3.2.3.9 監視エリアを設定する: the spec's SettingResult and (extension) why each
/// area that could not be set was refused.
struct [[nodiscard]] AreaSettingOutcome {
  SettingResult result = SettingResult::kSucceeded;
  /// One entry per refused area: its index in the list and the reason.
  std::vector<std::pair<std::size_t, std::string>> refused;
};

/// The surroundings recognition subsystem (周辺環境認識サブシステム), 3.2.3.9 and 3.2.2.5.
class SurroundingsRecognizer {
 public:
  virtual ~SurroundingsRecognizer() = default;
  /// Replaces the monitored areas. On failure the areas that could be set are in force.
  virtual AreaSettingOutcome SetMonitoringAreas(const AreaSettingList& areas) = 0;
  /// Receives every surroundings recognition result (at least one intrusion info each cycle).
  virtual Subscription Subscribe(
      std::function<void(const SurroundingRecognitionResult&)> on_result) = 0;
};

/// The WS (workspace) environment recognition subsystem (WS内環境認識サブシステム), 3.2.2.1.
class WsRecognizer {
 public:
  virtual ~WsRecognizer() = default;
  /// Receives every WS recognition result.
  virtual Subscription Subscribe(std::function<void(const WsRecognitionResult&)> on_result) = 0;
};

}  // namespace binpick::spec
