#include "binpick/module/core/state_machine.h"

#include <gtest/gtest.h>

#include "tests/module/core/expected_transitions.h"

namespace binpick::module {
namespace {

using testing::ExpectedTransitions;
using testing::PathTo;
using S = ModuleState;
using T = ModuleTrigger;

StateMachine MachineIn(S leaf) {
  StateMachine m;
  for (T t : PathTo(leaf)) {
    const FireOutcome o = m.Fire(t);
    EXPECT_TRUE(o.accepted) << o.reason;
  }
  EXPECT_EQ(m.state(), leaf);
  return m;
}

// Every (leaf, trigger) pair: 9 leaves x 16 triggers, accepted or refused as expected.
TEST(StateMachine, EveryStateTriggerPair) {
  int accepted = 0;
  int refused = 0;
  for (S leaf : spec::kLeafStates) {
    for (T trigger : spec::kAllTriggers) {
      SCOPED_TRACE(std::string(spec::StateName(leaf)) + " + " +
                   std::string(spec::TriggerName(trigger)));
      StateMachine m = MachineIn(leaf);
      const FireOutcome outcome = m.Fire(trigger);
      const auto expected = ExpectedTransitions().find({leaf, trigger});
      EXPECT_EQ(outcome.from, leaf);
      if (expected == ExpectedTransitions().end()) {
        EXPECT_FALSE(outcome.accepted);
        EXPECT_EQ(m.state(), leaf) << "a refused trigger must change nothing";
        EXPECT_EQ(outcome.to, leaf);
        EXPECT_EQ(outcome.reason.rfind(std::string(spec::TriggerName(trigger)) +
                                           " is not accepted in state " +
                                           std::string(spec::StateName(leaf)) + " (accepted in: ",
                                       0),
                  0u)
            << outcome.reason;
        ++refused;
      } else {
        EXPECT_TRUE(outcome.accepted) << outcome.reason;
        EXPECT_EQ(outcome.to, expected->second);
        EXPECT_EQ(m.state(), expected->second);
        EXPECT_TRUE(outcome.reason.empty());
        ++accepted;
      }
    }
  }
  EXPECT_EQ(accepted + refused, 9 * 16);
  EXPECT_EQ(accepted, static_cast<int>(ExpectedTransitions().size()));
}

TEST(StateMachine, RefusalNamesWhereTheTriggerIsAccepted) {
  StateMachine m = MachineIn(S::kIdle);
  EXPECT_EQ(m.Fire(T::kPause).reason,
            "pause is not accepted in state idle (accepted in: non_collaborative, collaborative)");
  EXPECT_EQ(MachineIn(S::kEnd).Fire(T::kRecover).reason,
            "recover is not accepted in state end (accepted in: fault_stopped)");
}

TEST(StateMachine, PauseReleaseReturnsToTheLeafLeft) {
  StateMachine m = MachineIn(S::kCollaborative);
  ASSERT_TRUE(m.Fire(T::kPause).accepted);
  EXPECT_EQ(m.remembered(), S::kCollaborative);
  ASSERT_TRUE(m.Fire(T::kPauseRelease).accepted);
  EXPECT_EQ(m.state(), S::kCollaborative);
  EXPECT_FALSE(m.remembered());

  StateMachine n = MachineIn(S::kNonCollaborative);
  ASSERT_TRUE(n.Fire(T::kPause).accepted);
  ASSERT_TRUE(n.Fire(T::kPauseRelease).accepted);
  EXPECT_EQ(n.state(), S::kNonCollaborative);
}

TEST(StateMachine, CollaborationWhilePausedChangesWhereWorkResumes) {
  StateMachine m = MachineIn(S::kPaused);  // Paused from NonCollaborative.
  ASSERT_TRUE(m.Fire(T::kCollaborationStart).accepted);
  EXPECT_EQ(m.state(), S::kPaused);
  ASSERT_TRUE(m.Fire(T::kPauseRelease).accepted);
  EXPECT_EQ(m.state(), S::kCollaborative);

  ASSERT_TRUE(m.Fire(T::kPause).accepted);
  ASSERT_TRUE(m.Fire(T::kCollaborationEnd).accepted);
  ASSERT_TRUE(m.Fire(T::kPauseRelease).accepted);
  EXPECT_EQ(m.state(), S::kNonCollaborative);
}

TEST(StateMachine, LeavingRunningForgetsThePausedLeaf) {
  StateMachine m = MachineIn(S::kCollaborative);
  ASSERT_TRUE(m.Fire(T::kPause).accepted);
  ASSERT_TRUE(m.Fire(T::kWorkEndCommand).accepted);
  EXPECT_EQ(m.state(), S::kIdle);
  EXPECT_FALSE(m.remembered());
  // A new run starts afresh at Preparing, then NonCollaborative.
  ASSERT_TRUE(m.Fire(T::kWorkStartCommand).accepted);
  ASSERT_TRUE(m.Fire(T::kPreparationSucceeded).accepted);
  EXPECT_EQ(m.state(), S::kNonCollaborative);
}

TEST(StateMachine, FaultStoppedIsLeftByRecoverOrShutdown) {
  StateMachine m = MachineIn(S::kCollaborative);
  ASSERT_TRUE(m.Fire(T::kFatalError).accepted);
  EXPECT_EQ(m.state(), S::kFaultStopped);
  EXPECT_FALSE(m.Fire(T::kWorkStartCommand).accepted);
  ASSERT_TRUE(m.Fire(T::kRecover).accepted);
  EXPECT_EQ(m.state(), S::kInitializing);
  ASSERT_TRUE(m.Fire(T::kInitializationSucceeded).accepted);
  EXPECT_EQ(m.state(), S::kIdle);
}

TEST(StateMachine, WorkCommandResponseFollowsTheSpec) {
  using spec::WorkCommandResponse;
  const auto response_in = [](S leaf) {
    StateMachine m = MachineIn(leaf);
    return WorkStartResponse(m.Fire(T::kWorkStartCommand));
  };
  EXPECT_EQ(response_in(S::kIdle), WorkCommandResponse::kReceived);
  EXPECT_EQ(response_in(S::kInitializing), WorkCommandResponse::kBusy);
  EXPECT_EQ(response_in(S::kPreparing), WorkCommandResponse::kBusy);
  EXPECT_EQ(response_in(S::kNonCollaborative), WorkCommandResponse::kBusy);
  EXPECT_EQ(response_in(S::kCollaborative), WorkCommandResponse::kBusy);
  EXPECT_EQ(response_in(S::kPaused), WorkCommandResponse::kBusy);
  EXPECT_EQ(response_in(S::kFaultStopped), WorkCommandResponse::kFatalError);
  EXPECT_EQ(response_in(S::kShuttingDown), WorkCommandResponse::kFatalError);
  EXPECT_EQ(response_in(S::kEnd), WorkCommandResponse::kFatalError);
}

TEST(StateMachine, RefusedOperationIsAStatusNotAnException) {
  StateMachine m = MachineIn(S::kIdle);
  const spec::OperationResult r = ToOperationResult(m.Fire(T::kCollaborationStart));
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason,
            "collaboration_start is not accepted in state idle (accepted in: non_collaborative, "
            "paused)");
  EXPECT_TRUE(ToOperationResult(m.Fire(T::kWorkStartCommand)).accepted);
}

TEST(StateMachine, TableRowsAreWellFormed) {
  for (const auto& rule : TransitionTable()) {
    SCOPED_TRACE(std::string(spec::StateName(rule.from)) + " + " +
                 std::string(spec::TriggerName(rule.trigger)));
    EXPECT_NE(rule.from, S::kEnd) << "End is final";
    EXPECT_NE(rule.note, nullptr);
    // No two rules for the same trigger from the same state.
    int same = 0;
    for (const auto& other : TransitionTable()) {
      same += other.from == rule.from && other.trigger == rule.trigger;
    }
    EXPECT_EQ(same, 1);
  }
}

}  // namespace
}  // namespace binpick::module
