#include "binpick/geometry/parallel.h"

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace binpick {

namespace {

std::atomic<int> g_threads{0};  // 0: the default, read on first use.

int DefaultThreads() {
  static const int threads = [] {
    const int hardware = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    const char* env = std::getenv("BINPICK_THREADS");
    if (env == nullptr || *env == '\0') return hardware;
    char* end = nullptr;
    const long n = std::strtol(env, &end, 10);
    if (end == env || *end != '\0' || n < 1 || n > 4096) {
      std::fprintf(stderr, "binpick: BINPICK_THREADS='%s' is not a thread count from 1 to 4096; using %d (the hardware threads)\n",
                   env, hardware);
      return hardware;
    }
    return static_cast<int>(n);
  }();
  return threads;
}

}  // namespace

int ThreadCount() {
  const int set = g_threads.load(std::memory_order_relaxed);
  return set > 0 ? set : DefaultThreads();
}

void SetThreadCount(int threads) {
  if (threads < 0) throw std::invalid_argument("thread count must be 0 (the default) or positive, not " + std::to_string(threads));
  g_threads.store(threads, std::memory_order_relaxed);
}

}  // namespace binpick
