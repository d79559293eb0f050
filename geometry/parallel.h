#pragma once
// How many threads binpick's parallel stages use, and the loops that use them.
//
// One setting serves every stage (pose estimation, the grasp check, graspability, the occupancy
// map, grasp generation, the depth sensor, dataset generation): `BINPICK_THREADS` in the
// environment (a positive integer), else the machine's hardware threads; `SetThreadCount`
// overrides both for the process, and `binpick --threads N` sets it from the command line.
// Every stage gives the same results for any thread count: work is cut into items whose
// results do not depend on which thread ran them, and merged in item order.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace binpick {

/// The threads a parallel stage may use, at least 1.
[[nodiscard]] int ThreadCount();

/// Sets the thread count for the process; 0 returns to the default (BINPICK_THREADS, else the
/// hardware threads). Throws std::invalid_argument for a negative count.
void SetThreadCount(int threads);

/// Runs f(worker) for worker = 0 .. workers - 1, worker 0 on the calling thread, the others on
/// threads of their own; returns when all have. The first exception a worker throws is rethrown
/// here after all have finished.
template <class F>
void RunWorkers(int workers, F&& f) {
  workers = std::max(1, workers);
  if (workers == 1) {
    f(0);
    return;
  }
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto guarded = [&](int w) {
    try {
      f(w);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  std::vector<std::thread> others;
  others.reserve(static_cast<std::size_t>(workers - 1));
  for (int w = 1; w < workers; ++w) others.emplace_back(guarded, w);
  guarded(0);
  for (std::thread& t : others) t.join();
  if (error) std::rethrow_exception(error);
}

/// The number of workers for n items: ThreadCount(), but no more than the items.
[[nodiscard]] inline int WorkersFor(std::size_t n) {
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(ThreadCount()), std::max<std::size_t>(n, 1)));
}

/// f(i) for every i in [0, n), the items handed out in order to WorkersFor(n) workers, each
/// taking the next when it is done; no item is taken once stop() returns true.
template <class F, class Stop>
void ParallelFor(std::size_t n, F&& f, Stop&& stop) {
  std::atomic<std::size_t> next{0};
  RunWorkers(WorkersFor(n), [&](int) {
    for (std::size_t i = next++; i < n && !stop(); i = next++) f(i);
  });
}

template <class F>
void ParallelFor(std::size_t n, F&& f) {
  ParallelFor(n, std::forward<F>(f), [] { return false; });
}

/// The workers for n items in ranges of at least min_items each: ThreadCount(), but no more
/// than n / min_items, and at least 1.
[[nodiscard]] inline int RangeWorkers(std::size_t n, std::size_t min_items) {
  const std::size_t most = std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_items));
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(ThreadCount()), most));
}

/// f(worker, begin, end) over [0, n) cut into `workers` contiguous ranges (in order: worker w's
/// range precedes worker w + 1's). For stages that keep a buffer per worker, sized by the same
/// count (RangeWorkers), and merge them in worker order.
template <class F>
void ParallelRanges(std::size_t n, int workers, F&& f) {
  const int w = std::max(1, workers);
  RunWorkers(w, [&](int k) {
    const std::size_t begin = n * static_cast<std::size_t>(k) / static_cast<std::size_t>(w);
    const std::size_t end = n * static_cast<std::size_t>(k + 1) / static_cast<std::size_t>(w);
    f(k, begin, end);
  });
}

}  // namespace binpick
