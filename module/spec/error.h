#pragma once
/// @file
/// The error every reader and checker in module/spec reports bad input with.

#include <stdexcept>
#include <string>
#include <vector>

namespace binpick::spec {

/// One problem found in a value: where (a field path such as `commands[1].work_area.end`) and
/// what, with the offending value in the text.
struct Issue {
  std::string path;
  std::string message;

  /// "path: message", or the message alone when the path is empty (the value itself).
  [[nodiscard]] std::string ToString() const;
  bool operator==(const Issue& other) const {
    return path == other.path && message == other.message;
  }
};

/// Thrown for bad caller input (a malformed document, a value that fails validation). Holds
/// every issue found; what() lists them one per line.
class SpecError : public std::runtime_error {
 public:
  explicit SpecError(std::vector<Issue> issues);
  SpecError(std::string path, std::string message);

  [[nodiscard]] const std::vector<Issue>& issues() const { return issues_; }
  /// The same issues, each path put under `prefix` ("prefix.path", or `prefix` for an empty
  /// path): a nested value's error reported where the value sits.
  [[nodiscard]] SpecError Under(const std::string& prefix) const;

 private:
  std::vector<Issue> issues_;
};

}  // namespace binpick::spec
