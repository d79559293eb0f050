#pragma once
/// @file
/// The subscribers of a continuous stream (WS recognition, surroundings recognition): callbacks
/// called in order, never concurrently; unsubscribing waits for a publication in progress and may
/// be done from inside a callback.

#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <utility>
#include <vector>

#include "binpick/module/spec/error.h"
#include "binpick/module/spec/interfaces.h"

namespace binpick::subsystems::internal {

template <class Result>
class SubscriberList {
 public:
  spec::Subscription Subscribe(std::function<void(const Result&)> on_result) {
    if (!on_result) throw spec::SpecError("on_result", "empty callback");
    std::lock_guard<std::recursive_mutex> lock(mutex_);
    const std::size_t id = next_++;
    callbacks_.emplace(id, std::move(on_result));
    return spec::Subscription([this, id] {
      std::lock_guard<std::recursive_mutex> inner(mutex_);
      callbacks_.erase(id);
    });
  }

  void Publish(const Result& result) {
    std::lock_guard<std::recursive_mutex> lock(mutex_);
    // Visit the ids subscribed now, skipping any a callback has unsubscribed by its turn.
    std::vector<std::size_t> ids;
    ids.reserve(callbacks_.size());
    for (const auto& entry : callbacks_) ids.push_back(entry.first);
    for (std::size_t id : ids) {
      const auto it = callbacks_.find(id);
      if (it == callbacks_.end()) continue;
      const auto callback = it->second;
      callback(result);
    }
  }

 private:
  std::recursive_mutex mutex_;
  std::map<std::size_t, std::function<void(const Result&)>> callbacks_;
  std::size_t next_ = 0;
};

}  // namespace binpick::subsystems::internal
