#pragma once
/// @file
/// When long work (pose search, planning, a dataset run) must stop: a deadline, a flag that
/// another thread raises, or both. Cheap to copy and to poll.

#include <atomic>
#include <chrono>
#include <optional>

namespace binpick::spec {

class StopCondition {
 public:
  using Clock = std::chrono::steady_clock;

  /// Never stops.
  StopCondition() = default;

  /// Stops at `deadline`.
  static StopCondition AtDeadline(Clock::time_point deadline) {
    StopCondition s;
    s.deadline_ = deadline;
    return s;
  }
  /// Stops `budget` from now.
  static StopCondition After(Clock::duration budget) { return AtDeadline(Clock::now() + budget); }
  /// Stops once `*flag` is true. The flag must outlive every copy of the condition.
  static StopCondition OnFlag(const std::atomic<bool>* flag) {
    StopCondition s;
    s.flag_ = flag;
    return s;
  }
  /// This condition, also stopping once `*flag` is true.
  [[nodiscard]] StopCondition OrFlag(const std::atomic<bool>* flag) const {
    StopCondition s = *this;
    s.flag_ = flag;
    return s;
  }

  /// True once the deadline has passed or the flag is raised.
  [[nodiscard]] bool ShouldStop() const {
    if (flag_ != nullptr && flag_->load(std::memory_order_relaxed)) return true;
    return deadline_.has_value() && Clock::now() >= *deadline_;
  }

  [[nodiscard]] std::optional<Clock::time_point> deadline() const { return deadline_; }

 private:
  std::optional<Clock::time_point> deadline_;
  const std::atomic<bool>* flag_ = nullptr;
};

}  // namespace binpick::spec
