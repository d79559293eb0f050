#include "binpick/module/core/state_machine.h"

#include <sstream>

namespace binpick::module {
namespace {

using S = ModuleState;
using T = ModuleTrigger;
using E = RuleEffect;

std::string Name(ModuleState s) { return std::string(spec::StateName(s)); }
std::string Name(ModuleTrigger t) { return std::string(spec::TriggerName(t)); }

// Nesting depth, for "the innermost rule wins".
int Depth(ModuleState s) {
  int depth = 0;
  for (auto p = spec::ParentState(s); p; p = spec::ParentState(*p)) ++depth;
  return depth;
}

}  // namespace

const std::vector<TransitionRule>& TransitionTable() {
  static const std::vector<TransitionRule> table = {
      // Spec 2.3, in the spec's order.
      {S::kInitializing, T::kInitializationSucceeded, S::kIdle, E::kNone, false,
       "hardware diagnosis, initialisation, software load done"},
      {S::kIdle, T::kWorkStartCommand, S::kRunning, E::kNone, false,
       "a work command list arrived from the upper app"},
      {S::kPreparing, T::kPreparationSucceeded, S::kWorking, E::kNone, false,
       "peripherals confirmed ready"},
      {S::kPreparing, T::kPreparationFailed, S::kIdle, E::kNone, false,
       "peripherals out of reach: work impossible"},
      {S::kNonCollaborative, T::kCollaborationStart, S::kCollaborative, E::kNone, false,
       "a person entered the collaborative range, or a manual command"},
      {S::kCollaborative, T::kCollaborationEnd, S::kNonCollaborative, E::kNone, false,
       "the person left, or a manual command"},
      {S::kWorking, T::kWorkComplete, S::kIdle, E::kNone, false,
       "no workable command left in the list"},
      {S::kRunning, T::kWorkEndCommand, S::kIdle, E::kNone, false,
       "end the line work: abort what is running"},
      {S::kRunning, T::kWorkInterruptCommand, S::kIdle, E::kNone, false,
       "the commands up to the named one are finished"},
      {S::kWorking, T::kPause, S::kPaused, E::kRememberLeaf, false,
       "supply empty, discharge tray full, or a pause command"},
      {S::kPaused, T::kPauseRelease, S::kWorking, E::kReturnToRemembered, false,
       "the line resumes; back to the sub-state left (history)"},
      {S::kRunning, T::kSystemShutdownCommand, S::kShuttingDown, E::kNone, false,
       "shut the system down and power off"},
      {S::kFaultStopped, T::kSystemShutdownCommand, S::kShuttingDown, E::kNone, false,
       "shut the system down and power off"},
      {S::kShuttingDown, T::kShutdownSucceeded, S::kEnd, E::kNone, false,
       "log writing and the rest of shutdown done"},
      // binpick's extensions (docs/state-machine.md says why).
      {S::kIdle, T::kSystemShutdownCommand, S::kShuttingDown, E::kNone, true,
       "shut down while waiting for work"},
      {S::kInitializing, T::kInitializationFailed, S::kFaultStopped, E::kNone, true,
       "initialisation found a fault"},
      {S::kIdle, T::kFatalError, S::kFaultStopped, E::kNone, true,
       "a fault (robot alarm, lost subsystem) stops everything"},
      {S::kRunning, T::kFatalError, S::kFaultStopped, E::kNone, true,
       "a fault (robot alarm, lost subsystem) stops everything"},
      {S::kFaultStopped, T::kRecover, S::kInitializing, E::kNone, true,
       "the fault was cleared; initialise again (like PackML's Clear)"},
      {S::kPaused, T::kCollaborationStart, S::kPaused, E::kRememberCollaborative, true,
       "a person entered while paused: resume collaborative"},
      {S::kPaused, T::kCollaborationEnd, S::kPaused, E::kRememberNonCollaborative, true,
       "the person left while paused: resume non-collaborative"},
  };
  return table;
}

ModuleState InitialLeaf(ModuleState state) {
  switch (state) {
    case S::kRunning: return S::kPreparing;
    case S::kWorking: return S::kNonCollaborative;
    default: return state;
  }
}

const TransitionRule* StateMachine::FindRule(ModuleTrigger trigger) const {
  const TransitionRule* best = nullptr;
  for (const auto& rule : TransitionTable()) {
    if (rule.trigger != trigger || !spec::IsWithin(state_, rule.from)) continue;
    if (best == nullptr || Depth(rule.from) > Depth(best->from)) best = &rule;
  }
  return best;
}

std::vector<ModuleState> LeavesAccepting(ModuleTrigger trigger) {
  std::vector<ModuleState> leaves;
  for (ModuleState leaf : spec::kLeafStates) {
    for (const auto& rule : TransitionTable()) {
      if (rule.trigger == trigger && spec::IsWithin(leaf, rule.from)) {
        leaves.push_back(leaf);
        break;
      }
    }
  }
  return leaves;
}

FireOutcome StateMachine::Fire(ModuleTrigger trigger) {
  FireOutcome outcome;
  outcome.from = state_;
  outcome.to = state_;
  const TransitionRule* rule = FindRule(trigger);
  if (rule == nullptr) {
    std::string accepted;
    for (ModuleState leaf : LeavesAccepting(trigger)) {
      accepted += (accepted.empty() ? "" : ", ") + Name(leaf);
    }
    outcome.reason = Name(trigger) + " is not accepted in state " + Name(state_) +
                     " (accepted in: " + (accepted.empty() ? "none" : accepted) + ")";
    return outcome;
  }
  ModuleState next = InitialLeaf(rule->to);
  switch (rule->effect) {
    case E::kNone: break;
    case E::kRememberLeaf: remembered_ = state_; break;
    case E::kReturnToRemembered:
      next = remembered_.value_or(InitialLeaf(rule->to));
      remembered_.reset();
      break;
    case E::kRememberCollaborative: remembered_ = S::kCollaborative; break;
    case E::kRememberNonCollaborative: remembered_ = S::kNonCollaborative; break;
  }
  // Leaving Running by any route forgets the paused sub-state.
  if (!spec::IsWithin(next, S::kRunning)) remembered_.reset();
  state_ = next;
  outcome.accepted = true;
  outcome.to = next;
  return outcome;
}

spec::WorkCommandResponse WorkStartResponse(const FireOutcome& outcome) {
  if (outcome.accepted) return spec::WorkCommandResponse::kReceived;
  switch (outcome.from) {
    case S::kFaultStopped:
    case S::kShuttingDown:
    case S::kEnd: return spec::WorkCommandResponse::kFatalError;
    default: return spec::WorkCommandResponse::kBusy;
  }
}

spec::OperationResult ToOperationResult(const FireOutcome& outcome) {
  return outcome.accepted ? spec::OperationResult::Accepted()
                          : spec::OperationResult::Refused(outcome.reason);
}

// ----------------------------------------------------------------------------------------------

ConcurrentStateMachine::ConcurrentStateMachine() : notifier_([this] { NotifierLoop(); }) {}

ConcurrentStateMachine::~ConcurrentStateMachine() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  pending_.notify_all();
  notifier_.join();
}

FireOutcome ConcurrentStateMachine::Fire(ModuleTrigger trigger) {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::uint64_t ticket = next_ticket_++;
  turn_.wait(lock, [&] { return serving_ == ticket; });
  FireOutcome outcome = machine_.Fire(trigger);
  if (outcome.accepted) {
    queue_.push_back({next_sequence_++, outcome.from, trigger, outcome.to});
    pending_.notify_one();
  }
  ++serving_;
  turn_.notify_all();
  return outcome;
}

ModuleState ConcurrentStateMachine::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return machine_.state();
}

spec::Subscription ConcurrentStateMachine::Subscribe(
    std::function<void(const spec::StateChange&)> callback) {
  std::uint64_t id = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    id = next_subscriber_++;
    subscribers_.emplace(id, std::move(callback));
  }
  return spec::Subscription([this, id] {
    // Waits for a delivery in progress on another thread; from inside a callback (the notifier
    // thread) it must not wait for itself.
    std::unique_lock<std::mutex> delivery(delivery_mutex_, std::defer_lock);
    if (std::this_thread::get_id() != notifier_.get_id()) delivery.lock();
    std::lock_guard<std::mutex> lock(mutex_);
    subscribers_.erase(id);
  });
}

void ConcurrentStateMachine::Flush() {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::uint64_t target = next_sequence_ - 1;
  delivered_.wait(lock, [&] { return delivered_sequence_ >= target; });
}

void ConcurrentStateMachine::NotifierLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    pending_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // Stopping with nothing left to deliver.
    const spec::StateChange change = queue_.front();
    queue_.pop_front();
    std::vector<std::uint64_t> ids;
    for (const auto& [id, callback] : subscribers_) ids.push_back(id);
    lock.unlock();
    {
      std::lock_guard<std::mutex> delivery(delivery_mutex_);
      for (std::uint64_t id : ids) {
        std::function<void(const spec::StateChange&)> callback;
        {
          std::lock_guard<std::mutex> relock(mutex_);
          const auto it = subscribers_.find(id);
          if (it == subscribers_.end()) continue;  // Unsubscribed meanwhile.
          callback = it->second;
        }
        callback(change);
      }
    }
    lock.lock();
    delivered_sequence_ = change.sequence;
    delivered_.notify_all();
  }
}

// ----------------------------------------------------------------------------------------------

namespace {

std::string Pascal(ModuleState s) {
  std::string out;
  bool upper = true;
  for (char c : spec::StateName(s)) {
    if (c == '_') {
      upper = true;
      continue;
    }
    out += upper ? static_cast<char>(c - 'a' + 'A') : c;
    upper = false;
  }
  return out;
}

std::string EffectText(RuleEffect effect) {
  switch (effect) {
    case E::kNone: return "";
    case E::kRememberLeaf: return "remember the leaf left";
    case E::kReturnToRemembered: return "return to the remembered leaf (history)";
    case E::kRememberCollaborative: return "resume in collaborative";
    case E::kRememberNonCollaborative: return "resume in non_collaborative";
  }
  return "";
}

// The composite whose Mermaid block a transition belongs in: the innermost composite holding
// both ends, or none (top level).
std::optional<ModuleState> Scope(ModuleState a, ModuleState b) {
  for (auto p = spec::ParentState(a); p; p = spec::ParentState(*p)) {
    if (spec::IsWithin(b, *p) && b != *p) return p;
  }
  return std::nullopt;
}

void MermaidEdges(std::ostringstream& out, std::optional<ModuleState> scope,
                  const std::string& indent) {
  for (const auto& rule : TransitionTable()) {
    if (Scope(rule.from, rule.to) != scope) continue;
    std::string label = Name(rule.trigger);
    if (rule.effect == E::kReturnToRemembered) label += " [H]";
    if (rule.effect == E::kRememberCollaborative) label += " / resume collaborative";
    if (rule.effect == E::kRememberNonCollaborative) label += " / resume non_collaborative";
    if (rule.extension) label += " (ext)";
    out << indent << Pascal(rule.from) << " --> " << Pascal(rule.to) << " : " << label << "\n";
  }
}

}  // namespace

std::string StateMachineMarkdown() {
  std::ostringstream out;
  out << "| from | trigger | to | effect | spec or extension | note |\n";
  out << "|---|---|---|---|---|---|\n";
  for (const auto& rule : TransitionTable()) {
    out << "| " << Name(rule.from) << " (" << spec::StateNameJa(rule.from) << ") | "
        << Name(rule.trigger) << " (" << spec::TriggerNameJa(rule.trigger) << ") | "
        << Name(rule.to) << " | " << EffectText(rule.effect) << " | "
        << (rule.extension ? "extension" : "spec 2.3") << " | " << rule.note << " |\n";
  }
  out << "\n```mermaid\nstateDiagram-v2\n";
  out << "  [*] --> Initializing\n";
  out << "  state Running {\n";
  out << "    [*] --> Preparing\n";
  out << "    state Working {\n";
  out << "      [*] --> NonCollaborative\n";
  MermaidEdges(out, S::kWorking, "      ");
  out << "    }\n";
  MermaidEdges(out, S::kRunning, "    ");
  out << "  }\n";
  MermaidEdges(out, std::nullopt, "  ");
  out << "  End --> [*]\n";
  out << "```\n";
  return out.str();
}

}  // namespace binpick::module
