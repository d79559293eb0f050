#pragma once
/// @file
/// A subsystem call with a deadline: the call runs on a thread of its own and is waited for
/// until `timeout_s` (wall clock); a call that misses it is abandoned (its thread kept in
/// `abandoned`, for the owner to wait for when it goes), and its error says which call and
/// what deadline. What the call throws becomes the error ("<what> failed: ...").

#include <chrono>
#include <exception>
#include <future>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace binpick::module {

template <class T>
struct Called {
  std::optional<T> value;
  std::string error;  // Empty when value is set.
};

template <class T, class Fn>
Called<T> CallWithDeadline(Fn fn, double timeout_s, const char* what, std::vector<std::future<void>>& abandoned) {
  auto result = std::make_shared<std::promise<T>>();
  std::future<T> future = result->get_future();
  std::future<void> runner = std::async(std::launch::async, [fn = std::move(fn), result]() mutable {
    try {
      result->set_value(fn());
    } catch (...) {
      result->set_exception(std::current_exception());
    }
  });
  Called<T> out;
  if (future.wait_for(std::chrono::duration<double>(timeout_s)) != std::future_status::ready) {
    std::ostringstream m;
    m << what << " missed its deadline of " << timeout_s << " s";
    out.error = m.str();
    abandoned.push_back(std::move(runner));
    return out;
  }
  runner.wait();
  try {
    out.value = future.get();
  } catch (const std::exception& e) {
    out.error = std::string(what) + " failed: " + e.what();
  } catch (...) {
    out.error = std::string(what) + " failed with an unknown exception";
  }
  return out;
}

}  // namespace binpick::module
