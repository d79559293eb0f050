// The small pieces of module/spec that the interfaces stand on: subscriptions, stop conditions,
// operation results, the subsystem table and the state/trigger names.
#include "binpick/module/spec/interfaces.h"

#include <gtest/gtest.h>

#include <set>
#include <thread>

#include "binpick/module/spec/subsystem_id.h"

namespace binpick::spec {
namespace {

TEST(Subscription, UnsubscribesOnceOnDestructionResetAndMove) {
  int calls = 0;
  {
    Subscription s([&] { ++calls; });
    EXPECT_TRUE(s.active());
    Subscription moved = std::move(s);
    EXPECT_FALSE(s.active());  // NOLINT(bugprone-use-after-move): checking the moved-from state.
    EXPECT_EQ(calls, 0);
  }
  EXPECT_EQ(calls, 1);
  Subscription r([&] { ++calls; });
  r.Reset();
  r.Reset();
  EXPECT_EQ(calls, 2);
  Subscription a([&] { ++calls; });
  a = Subscription([&] { calls += 10; });  // Assigning over an active one unsubscribes it.
  EXPECT_EQ(calls, 3);
}

TEST(StopCondition, DeadlineAndFlag) {
  EXPECT_FALSE(StopCondition().ShouldStop());
  EXPECT_TRUE(StopCondition::AtDeadline(StopCondition::Clock::now()).ShouldStop());
  EXPECT_FALSE(StopCondition::After(std::chrono::hours(1)).ShouldStop());
  std::atomic<bool> flag{false};
  const StopCondition s = StopCondition::After(std::chrono::hours(1)).OrFlag(&flag);
  EXPECT_FALSE(s.ShouldStop());
  std::thread([&] { flag = true; }).join();
  EXPECT_TRUE(s.ShouldStop());
  EXPECT_TRUE(StopCondition::OnFlag(&flag).ShouldStop());
}

TEST(OperationResult, AcceptedAndRefused) {
  EXPECT_TRUE(OperationResult::Accepted());
  const OperationResult refused = OperationResult::Refused("not now");
  EXPECT_FALSE(refused);
  EXPECT_EQ(refused.reason, "not now");
}

TEST(SubsystemTable, FixedIdsAndNames) {
  ASSERT_EQ(SubsystemTable().size(), 7u);
  EXPECT_EQ(FindSubsystem(1)->name, "manipulation_module");
  EXPECT_EQ(FindSubsystem(2)->name, "work_detection");
  EXPECT_EQ(FindSubsystem(3)->name, "discharge_detection");
  EXPECT_EQ(FindSubsystem(4)->name, "surroundings_recognition");
  EXPECT_EQ(FindSubsystem(5)->name, "ws_recognition");
  EXPECT_EQ(FindSubsystem(6)->name, "robot_controller");
  EXPECT_EQ(FindSubsystem(7)->name, "upper_app");
  EXPECT_FALSE(FindSubsystem(0));
  EXPECT_FALSE(FindSubsystem(8));
}

TEST(ModuleStateNames, EveryStateAndTriggerHasAUniqueNameThatRoundTrips) {
  std::set<std::string_view> names;
  for (ModuleState s : kAllStates) {
    EXPECT_TRUE(names.insert(StateName(s)).second) << StateName(s);
    EXPECT_EQ(StateFromName(StateName(s)), s);
    EXPECT_FALSE(StateNameJa(s).empty());
  }
  names.clear();
  for (ModuleTrigger t : kAllTriggers) {
    EXPECT_TRUE(names.insert(TriggerName(t)).second) << TriggerName(t);
    EXPECT_EQ(TriggerFromName(TriggerName(t)), t);
  }
  EXPECT_FALSE(StateFromName("running_fast"));
  EXPECT_FALSE(TriggerFromName(""));
}

TEST(ModuleStateNames, Nesting) {
  EXPECT_TRUE(IsWithin(ModuleState::kCollaborative, ModuleState::kWorking));
  EXPECT_TRUE(IsWithin(ModuleState::kCollaborative, ModuleState::kRunning));
  EXPECT_TRUE(IsWithin(ModuleState::kPaused, ModuleState::kRunning));
  EXPECT_FALSE(IsWithin(ModuleState::kPaused, ModuleState::kWorking));
  EXPECT_FALSE(IsWithin(ModuleState::kIdle, ModuleState::kRunning));
  EXPECT_EQ(ParentState(ModuleState::kPreparing), ModuleState::kRunning);
  EXPECT_FALSE(ParentState(ModuleState::kFaultStopped));
}

}  // namespace
}  // namespace binpick::spec
