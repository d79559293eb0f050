#pragma once
// The state machine's expected behaviour, written out by hand from spec 2.3 and the documented
// extensions, flattened to leaf states. It is deliberately not derived from TransitionTable():
// the tests compare the two.

#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "binpick/module/spec/module_state.h"

namespace binpick::module::testing {

using spec::ModuleState;
using spec::ModuleTrigger;
using S = ModuleState;
using T = ModuleTrigger;

/// (leaf, trigger) -> leaf entered, for every accepted pair; Paused is entered from
/// NonCollaborative here. Every pair not listed must be refused.
inline const std::map<std::pair<S, T>, S>& ExpectedTransitions() {
  static const std::map<std::pair<S, T>, S> table = {
      {{S::kInitializing, T::kInitializationSucceeded}, S::kIdle},
      {{S::kInitializing, T::kInitializationFailed}, S::kFaultStopped},

      {{S::kIdle, T::kWorkStartCommand}, S::kPreparing},
      {{S::kIdle, T::kSystemShutdownCommand}, S::kShuttingDown},
      {{S::kIdle, T::kFatalError}, S::kFaultStopped},

      {{S::kPreparing, T::kPreparationSucceeded}, S::kNonCollaborative},
      {{S::kPreparing, T::kPreparationFailed}, S::kIdle},
      {{S::kPreparing, T::kWorkEndCommand}, S::kIdle},
      {{S::kPreparing, T::kWorkInterruptCommand}, S::kIdle},
      {{S::kPreparing, T::kSystemShutdownCommand}, S::kShuttingDown},
      {{S::kPreparing, T::kFatalError}, S::kFaultStopped},

      {{S::kNonCollaborative, T::kCollaborationStart}, S::kCollaborative},
      {{S::kNonCollaborative, T::kWorkComplete}, S::kIdle},
      {{S::kNonCollaborative, T::kWorkEndCommand}, S::kIdle},
      {{S::kNonCollaborative, T::kWorkInterruptCommand}, S::kIdle},
      {{S::kNonCollaborative, T::kPause}, S::kPaused},
      {{S::kNonCollaborative, T::kSystemShutdownCommand}, S::kShuttingDown},
      {{S::kNonCollaborative, T::kFatalError}, S::kFaultStopped},

      {{S::kCollaborative, T::kCollaborationEnd}, S::kNonCollaborative},
      {{S::kCollaborative, T::kWorkComplete}, S::kIdle},
      {{S::kCollaborative, T::kWorkEndCommand}, S::kIdle},
      {{S::kCollaborative, T::kWorkInterruptCommand}, S::kIdle},
      {{S::kCollaborative, T::kPause}, S::kPaused},
      {{S::kCollaborative, T::kSystemShutdownCommand}, S::kShuttingDown},
      {{S::kCollaborative, T::kFatalError}, S::kFaultStopped},

      {{S::kPaused, T::kPauseRelease}, S::kNonCollaborative},  // History: paused from there.
      {{S::kPaused, T::kCollaborationStart}, S::kPaused},      // Extension: updates history.
      {{S::kPaused, T::kCollaborationEnd}, S::kPaused},        // Extension: updates history.
      {{S::kPaused, T::kWorkEndCommand}, S::kIdle},
      {{S::kPaused, T::kWorkInterruptCommand}, S::kIdle},
      {{S::kPaused, T::kSystemShutdownCommand}, S::kShuttingDown},
      {{S::kPaused, T::kFatalError}, S::kFaultStopped},

      {{S::kFaultStopped, T::kSystemShutdownCommand}, S::kShuttingDown},
      {{S::kFaultStopped, T::kRecover}, S::kInitializing},

      {{S::kShuttingDown, T::kShutdownSucceeded}, S::kEnd},
  };
  return table;
}

/// Triggers that bring a fresh machine (Initializing) to `leaf`.
inline std::vector<T> PathTo(S leaf) {
  switch (leaf) {
    case S::kInitializing: return {};
    case S::kIdle: return {T::kInitializationSucceeded};
    case S::kPreparing: return {T::kInitializationSucceeded, T::kWorkStartCommand};
    case S::kNonCollaborative:
      return {T::kInitializationSucceeded, T::kWorkStartCommand, T::kPreparationSucceeded};
    case S::kCollaborative:
      return {T::kInitializationSucceeded, T::kWorkStartCommand, T::kPreparationSucceeded,
              T::kCollaborationStart};
    case S::kPaused:
      return {T::kInitializationSucceeded, T::kWorkStartCommand, T::kPreparationSucceeded,
              T::kPause};
    case S::kFaultStopped: return {T::kInitializationSucceeded, T::kFatalError};
    case S::kShuttingDown: return {T::kInitializationSucceeded, T::kSystemShutdownCommand};
    case S::kEnd:
      return {T::kInitializationSucceeded, T::kSystemShutdownCommand, T::kShutdownSucceeded};
    default: return {};
  }
}

/// True when `from --trigger--> to` is a legal change for some history (Paused may return to
/// either Working leaf).
inline bool IsLegal(S from, T trigger, S to) {
  if (from == S::kPaused && trigger == T::kPauseRelease) {
    return to == S::kNonCollaborative || to == S::kCollaborative;
  }
  const auto it = ExpectedTransitions().find({from, trigger});
  return it != ExpectedTransitions().end() && it->second == to;
}

}  // namespace binpick::module::testing
