#include "binpick/module/core/drivers.h"

#include <chrono>
#include <thread>

namespace binpick::module {

namespace {
double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

SteadyClock::SteadyClock() : start_(SteadySeconds()) {}

double SteadyClock::Now() const { return SteadySeconds() - start_; }

void SteadyClock::Sleep(double seconds) {
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

}  // namespace binpick::module
