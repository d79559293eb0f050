#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "binpick/module/core/state_machine.h"
#include "tests/module/core/expected_transitions.h"

namespace binpick::module {
namespace {

using S = ModuleState;
using T = ModuleTrigger;

// Several threads fire random triggers; an observer checks that every reported transition is
// legal, that they chain (each starts where the last ended) and that sequence numbers count up
// by one: the machine applied them one at a time and reported them in order.
TEST(ConcurrentStateMachine, ConcurrentTriggersYieldALegalOrderedHistory) {
  ConcurrentStateMachine machine;
  std::mutex seen_mutex;
  std::vector<spec::StateChange> seen;
  auto subscription = machine.Subscribe([&](const spec::StateChange& change) {
    std::lock_guard<std::mutex> lock(seen_mutex);
    seen.push_back(change);
  });

  // Shutdown and its success are left out so that the run does not end early in End.
  std::vector<T> triggers;
  for (T t : spec::kAllTriggers) {
    if (t != T::kSystemShutdownCommand && t != T::kShutdownSucceeded) triggers.push_back(t);
  }
  constexpr int kThreads = 6;
  constexpr int kFiresPerThread = 3000;
  std::atomic<int> accepted{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&, i] {
      std::mt19937 rng(1000 + i);
      std::uniform_int_distribution<std::size_t> pick(0, triggers.size() - 1);
      for (int k = 0; k < kFiresPerThread; ++k) {
        const FireOutcome o = machine.Fire(triggers[pick(rng)]);
        if (o.accepted) ++accepted;
      }
    });
  }
  for (auto& t : threads) t.join();
  machine.Flush();

  std::lock_guard<std::mutex> lock(seen_mutex);
  ASSERT_EQ(static_cast<int>(seen.size()), accepted.load());
  ASSERT_GT(seen.size(), 100u) << "the random walk should move a lot";
  S expected_from = S::kInitializing;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const auto& c = seen[i];
    ASSERT_EQ(c.sequence, i + 1);
    ASSERT_EQ(c.from, expected_from) << "at sequence " << c.sequence;
    ASSERT_TRUE(testing::IsLegal(c.from, c.trigger, c.to))
        << spec::StateName(c.from) << " --" << spec::TriggerName(c.trigger) << "--> "
        << spec::StateName(c.to);
    expected_from = c.to;
  }
  EXPECT_EQ(machine.state(), expected_from);
}

TEST(ConcurrentStateMachine, CallbacksMayCallBackIn) {
  ConcurrentStateMachine machine;
  std::vector<S> states;
  auto subscription = machine.Subscribe([&](const spec::StateChange& change) {
    states.push_back(change.to);
    // The module reacts to its own state: preparation finishes as soon as it starts.
    if (change.to == S::kPreparing) (void)machine.Fire(T::kPreparationSucceeded);
  });
  ASSERT_TRUE(machine.Fire(T::kInitializationSucceeded).accepted);
  ASSERT_TRUE(machine.Fire(T::kWorkStartCommand).accepted);
  // The re-entrant Fire may still be queued behind delivery; wait for it.
  for (int i = 0; i < 1000 && machine.state() != S::kNonCollaborative; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  machine.Flush();
  EXPECT_EQ(states, (std::vector<S>{S::kIdle, S::kPreparing, S::kNonCollaborative}));
}

TEST(ConcurrentStateMachine, UnsubscribedCallbackIsNotCalledAgain) {
  ConcurrentStateMachine machine;
  int first = 0;
  int second = 0;
  spec::Subscription a = machine.Subscribe([&](const spec::StateChange&) { ++first; });
  spec::Subscription b;
  b = machine.Subscribe([&](const spec::StateChange&) {
    ++second;
    b.Reset();  // Unsubscribing from inside its own callback is allowed.
  });
  ASSERT_TRUE(machine.Fire(T::kInitializationSucceeded).accepted);
  machine.Flush();
  a.Reset();
  ASSERT_TRUE(machine.Fire(T::kWorkStartCommand).accepted);
  machine.Flush();
  EXPECT_EQ(first, 1);
  EXPECT_EQ(second, 1);
}

TEST(ConcurrentStateMachine, RefusalsAreNotReported) {
  ConcurrentStateMachine machine;
  int calls = 0;
  auto s = machine.Subscribe([&](const spec::StateChange&) { ++calls; });
  EXPECT_FALSE(machine.Fire(T::kPause).accepted);
  machine.Flush();
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(machine.state(), S::kInitializing);
}

}  // namespace
}  // namespace binpick::module
