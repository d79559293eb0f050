#pragma once
/// @file
/// Names of the spec's enumerations as they appear in JSON (snake_case English).

#include <optional>
#include <string_view>
#include <vector>

#include "binpick/module/spec/types.h"

namespace binpick::spec {

/// One constant of a spec enumeration with its JSON name and the spec's Japanese name.
template <class E>
struct EnumEntry {
  E value;
  std::string_view name;
  std::string_view ja;
};

/// All constants of `E`, in spec order. Defined for AreaCategory, WorkCommandResponse and
/// SettingResult.
template <class E>
const std::vector<EnumEntry<E>>& EnumEntries();

/// The JSON name of `value`.
template <class E>
std::string_view EnumName(E value) {
  for (const auto& entry : EnumEntries<E>()) {
    if (entry.value == value) return entry.name;
  }
  return "?";
}

/// The constant whose JSON name is `name`, or nullopt.
template <class E>
std::optional<E> EnumFromName(std::string_view name) {
  for (const auto& entry : EnumEntries<E>()) {
    if (entry.name == name) return entry.value;
  }
  return std::nullopt;
}

}  // namespace binpick::spec
