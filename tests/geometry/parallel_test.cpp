#include "binpick/geometry/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace binpick {
namespace {

TEST(Parallelism, TheCountIsSetForTheProcessAndResetToTheDefault) {
  const int by_default = ThreadCount();
  EXPECT_GE(by_default, 1);
  SetThreadCount(5);
  EXPECT_EQ(ThreadCount(), 5);
  SetThreadCount(0);
  EXPECT_EQ(ThreadCount(), by_default);
  EXPECT_THROW(SetThreadCount(-1), std::invalid_argument);
  EXPECT_EQ(ThreadCount(), by_default);
}

TEST(Parallelism, EveryItemRunsOnceOnAtMostTheSetThreads) {
  for (const int threads : {1, 2, 7}) {
    SetThreadCount(threads);
    std::vector<std::atomic<int>> runs(1000);
    std::mutex mutex;
    std::set<std::thread::id> ids;
    ParallelFor(runs.size(), [&](std::size_t i) {
      ++runs[i];
      std::lock_guard<std::mutex> lock(mutex);
      ids.insert(std::this_thread::get_id());
    });
    for (std::size_t i = 0; i < runs.size(); ++i) ASSERT_EQ(runs[i].load(), 1) << "item " << i << ", " << threads << " threads";
    EXPECT_LE(static_cast<int>(ids.size()), threads);
    EXPECT_EQ(WorkersFor(3), std::min(threads, 3));
  }
  SetThreadCount(0);
}

TEST(Parallelism, NoItemIsTakenOnceStopSaysSo) {
  SetThreadCount(3);
  std::atomic<int> done{0};
  ParallelFor(100000, [&](std::size_t) { ++done; }, [&] { return done.load() >= 10; });
  EXPECT_GE(done.load(), 10);
  EXPECT_LE(done.load(), 10 + 3);  // At most one item per worker past the stop.
  SetThreadCount(0);
}

TEST(Parallelism, RangesCoverTheItemsInOrder) {
  for (const int threads : {1, 4}) {
    SetThreadCount(threads);
    std::vector<std::pair<std::size_t, std::size_t>> ranges(static_cast<std::size_t>(threads));
    const int workers = RangeWorkers(103, 10);
    ASSERT_EQ(workers, threads);
    ParallelRanges(103, workers, [&](int w, std::size_t begin, std::size_t end) { ranges[static_cast<std::size_t>(w)] = {begin, end}; });
    std::size_t at = 0;
    for (int w = 0; w < workers; ++w) {
      EXPECT_EQ(ranges[static_cast<std::size_t>(w)].first, at);
      at = ranges[static_cast<std::size_t>(w)].second;
    }
    EXPECT_EQ(at, 103u);
    // Fewer items than min_items per worker: fewer workers.
    EXPECT_EQ(RangeWorkers(15, 10), 1);
  }
  SetThreadCount(0);
}

TEST(Parallelism, AWorkersExceptionReachesTheCallerAfterAllFinish) {
  SetThreadCount(4);
  std::atomic<int> finished{0};
  EXPECT_THROW(RunWorkers(4,
                          [&](int w) {
                            if (w == 2) throw std::runtime_error("worker 2");
                            ++finished;
                          }),
               std::runtime_error);
  EXPECT_EQ(finished.load(), 3);
  SetThreadCount(0);
}

}  // namespace
}  // namespace binpick
