#pragma once
/// @file
/// JSON for every spec type (nlohmann-json, `ordered_json` so that keys keep spec order), keys
/// as in docs/spec-mapping.md.
///
/// Reading is strict: a missing mandatory key, an unknown key, a value of the wrong JSON type,
/// a negative or fractional id, an unknown enum string: each throws SpecError naming the field
/// path and the value. A value read from JSON is also validated (validation.h), so a reader
/// returns either a complete, valid value or nothing.
///
/// Writing omits absent optionals and empty optional lists; mandatory lists are always written.

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "binpick/module/spec/types.h"

namespace binpick::spec {

/// `value` as JSON. Defined for every type of types.h.
template <class T>
nlohmann::ordered_json ToJson(const T& value);

/// Reads and validates a `T`. Throws SpecError.
template <class T>
T FromJson(const nlohmann::ordered_json& json);

/// Parses text and reads a `T` from it. Throws SpecError (a syntax error names line and column).
template <class T>
T FromJsonText(std::string_view text);

/// `value` as indented JSON text, ending in a newline.
template <class T>
std::string ToJsonText(const T& value);

/// The names `--type` accepts, one per spec type ("work_command_list", "area3d", ...).
std::vector<std::string> SpecTypeNames();

/// Reads `text` as the spec type called `type_name`, validates it and writes it back
/// normalised (keys in spec order, defaults dropped, indented). Throws SpecError, also for an
/// unknown type name.
std::string NormalizeJsonText(std::string_view type_name, std::string_view text);

}  // namespace binpick::spec
