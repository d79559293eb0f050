#include "binpick/module/spec/json.h"

#include <functional>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "binpick/module/spec/enums.h"
#include "binpick/module/spec/error.h"
#include "binpick/module/spec/internal/fields.h"
#include "binpick/module/spec/validation.h"

namespace binpick::spec {
namespace {

using internal::FieldInfo;
using internal::Index;
using internal::IsOptional;
using internal::IsVector;
using internal::Join;
using internal::Reflect;
using Json = nlohmann::ordered_json;

// ----------------------------------------------------------------------------------------------
// Writing
// ----------------------------------------------------------------------------------------------

template <class T>
Json Write(const T& value);

template <class M>
void WriteField(Json& object, const FieldInfo& field, const M& member) {
  if constexpr (IsOptional<M>::value) {
    if (member.has_value()) object[field.key] = Write(*member);
  } else if constexpr (IsVector<M>::value) {
    // An optional list that is empty is absent; a mandatory one is written even when empty.
    if (field.presence == internal::kM || !member.empty()) object[field.key] = Write(member);
  } else {
    object[field.key] = Write(member);
  }
}

template <class T>
Json Write(const T& value) {
  if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, double> ||
                std::is_same_v<T, Natural> || std::is_same_v<T, std::string>) {
    return Json(value);
  } else if constexpr (std::is_enum_v<T>) {
    return Json(std::string(EnumName(value)));
  } else if constexpr (IsVector<T>::value) {
    Json array = Json::array();
    for (const auto& element : value) array.push_back(Write(element));
    return array;
  } else if constexpr (std::is_same_v<T, HumanObstacleInfo>) {
    // The abstract type is written as an object with one key, the concrete type's name.
    return std::visit(
        [](const auto& concrete) {
          using C = std::decay_t<decltype(concrete)>;
          Json object = Json::object();
          object[Reflect<C>::info.name] = Write(concrete);
          return object;
        },
        value);
  } else {
    Json object = Json::object();
    Reflect<T>::Fields(value, [&](const FieldInfo& field, const auto& member) {
      WriteField(object, field, member);
    });
    return object;
  }
}

// ----------------------------------------------------------------------------------------------
// Reading: every structural issue is collected; the caller throws them together.
// ----------------------------------------------------------------------------------------------

std::string Describe(const Json& json) {
  std::string text = json.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

const char* JsonKind(const Json& json) {
  switch (json.type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::object: return "an object";
    case Json::value_t::array: return "an array";
    case Json::value_t::string: return "a string";
    case Json::value_t::boolean: return "a boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float: return "a number";
    default: return "an unsupported value";
  }
}

using Issues = std::vector<Issue>;

void Expected(const std::string& path, const char* what, const Json& got, Issues& issues) {
  issues.push_back({path, std::string("expected ") + what + ", got " + JsonKind(got) + " " +
                              Describe(got)});
}

template <class T>
void Read(const Json& json, const std::string& path, T& out, Issues& issues);

template <class E>
std::string EnumChoices() {
  std::string out;
  for (const auto& entry : EnumEntries<E>()) {
    if (!out.empty()) out += ", ";
    out += std::string(entry.name);
  }
  return out;
}

template <class T>
void Read(const Json& json, const std::string& path, T& out, Issues& issues) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!json.is_boolean()) return Expected(path, "true or false", json, issues);
    out = json.get<bool>();
  } else if constexpr (std::is_same_v<T, double>) {
    if (!json.is_number()) return Expected(path, "a number", json, issues);
    out = json.get<double>();
  } else if constexpr (std::is_same_v<T, Natural>) {
    if (json.is_number_unsigned()) {
      out = json.get<Natural>();
    } else if (json.is_number_integer()) {
      issues.push_back({path, "must be a natural number (0 or more), got " + Describe(json)});
    } else if (json.is_number_float()) {
      issues.push_back({path, "must be a whole number, got " + Describe(json)});
    } else {
      Expected(path, "a natural number", json, issues);
    }
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!json.is_string()) return Expected(path, "a string", json, issues);
    out = json.get<std::string>();
  } else if constexpr (std::is_enum_v<T>) {
    if (!json.is_string()) return Expected(path, "a string", json, issues);
    const auto value = EnumFromName<T>(json.get<std::string>());
    if (!value) {
      issues.push_back({path, "unknown value " + Describe(json) + " (expected one of: " +
                                  EnumChoices<T>() + ")"});
      return;
    }
    out = *value;
  } else if constexpr (IsVector<T>::value) {
    if (!json.is_array()) return Expected(path, "an array", json, issues);
    out.clear();
    out.resize(json.size());
    for (std::size_t i = 0; i < json.size(); ++i) Read(json[i], Index(path, i), out[i], issues);
  } else if constexpr (std::is_same_v<T, HumanObstacleInfo>) {
    const std::string point = Reflect<PointInfo>::info.name;
    const std::string presence = Reflect<HumanObstaclePresence>::info.name;
    if (!json.is_object() || json.size() != 1) {
      issues.push_back({path, "expected an object with exactly one key, \"" + point + "\" or \"" +
                                  presence + "\", got " + Describe(json)});
      return;
    }
    const std::string& key = json.begin().key();
    if (key == point) {
      PointInfo value;
      Read(json.begin().value(), Join(path, point.c_str()), value, issues);
      out = value;
    } else if (key == presence) {
      HumanObstaclePresence value;
      Read(json.begin().value(), Join(path, presence.c_str()), value, issues);
      out = value;
    } else {
      issues.push_back({Join(path, key.c_str()), "unknown kind of human/obstacle info (expected \"" +
                                                     point + "\" or \"" + presence + "\")"});
    }
  } else {
    if (!json.is_object()) return Expected(path, "an object", json, issues);
    std::set<std::string> known;
    Reflect<T>::Fields(out, [&](const FieldInfo& field, auto& member) {
      using M = std::decay_t<decltype(member)>;
      known.insert(field.key);
      const auto it = json.find(field.key);
      const std::string at = Join(path, field.key);
      if (it == json.end() || (it->is_null() && field.presence == internal::kO)) {
        if (field.presence == internal::kM) {
          issues.push_back({at, "missing mandatory field"});
        }
        return;  // An absent optional stays nullopt / empty.
      }
      if constexpr (IsOptional<M>::value) {
        typename M::value_type value{};
        Read(*it, at, value, issues);
        member = std::move(value);
      } else {
        Read(*it, at, member, issues);
      }
    });
    for (auto it = json.begin(); it != json.end(); ++it) {
      if (known.count(it.key()) == 0) {
        std::string keys;
        for (const auto& k : known) keys += (keys.empty() ? "" : ", ") + k;
        issues.push_back({Join(path, it.key().c_str()),
                          "unknown field for " + std::string(Reflect<T>::info.cpp) +
                              " (fields: " + keys + ")"});
      }
    }
  }
}

template <class T>
T ReadValidated(const Json& json) {
  T value{};
  Issues issues;
  Read(json, "", value, issues);
  if (!issues.empty()) throw SpecError(std::move(issues));
  ValidateOrThrow(value);
  return value;
}

Json ParseText(std::string_view text) {
  try {
    return Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {
    // A syntax error (nlohmann names line and column) or a number out of double's range.
    throw SpecError("", std::string("not valid JSON: ") + e.what());
  }
}

struct TypeEntry {
  std::function<std::string(std::string_view)> normalize;
};

const std::map<std::string, TypeEntry>& TypeRegistry() {
  static const std::map<std::string, TypeEntry> registry = [] {
    std::map<std::string, TypeEntry> r;
#define BINPICK_REGISTER(T)                                                       \
  r[Reflect<T>::info.name] = {[](std::string_view text) {                         \
    return ToJsonText(FromJsonText<T>(text));                                     \
  }};
    BINPICK_SPEC_STRUCT_TYPES(BINPICK_REGISTER)
#undef BINPICK_REGISTER
#define BINPICK_REGISTER_ENUM(T, NAME) \
  r[NAME] = {[](std::string_view text) { return ToJsonText(FromJsonText<T>(text)); }};
    BINPICK_SPEC_ENUM_TYPES(BINPICK_REGISTER_ENUM)
#undef BINPICK_REGISTER_ENUM
    r["human_obstacle_info"] = {[](std::string_view text) {
      return ToJsonText(FromJsonText<HumanObstacleInfo>(text));
    }};
    return r;
  }();
  return registry;
}

}  // namespace

template <class T>
nlohmann::ordered_json ToJson(const T& value) {
  return Write(value);
}

template <class T>
T FromJson(const nlohmann::ordered_json& json) {
  return ReadValidated<T>(json);
}

template <class T>
T FromJsonText(std::string_view text) {
  return ReadValidated<T>(ParseText(text));
}

template <class T>
std::string ToJsonText(const T& value) {
  return Write(value).dump(2) + "\n";
}

std::vector<std::string> SpecTypeNames() {
  std::vector<std::string> names;
  for (const auto& [name, entry] : TypeRegistry()) names.push_back(name);
  return names;
}

std::string NormalizeJsonText(std::string_view type_name, std::string_view text) {
  const auto& registry = TypeRegistry();
  const auto it = registry.find(std::string(type_name));
  if (it == registry.end()) {
    std::string names;
    for (const auto& [name, entry] : registry) names += (names.empty() ? "" : ", ") + name;
    throw SpecError("", "unknown spec type \"" + std::string(type_name) + "\" (known: " + names +
                            ")");
  }
  return it->second.normalize(text);
}

#define BINPICK_INSTANTIATE(T)                              \
  template nlohmann::ordered_json ToJson<T>(const T&);      \
  template T FromJson<T>(const nlohmann::ordered_json&);    \
  template T FromJsonText<T>(std::string_view);             \
  template std::string ToJsonText<T>(const T&);
BINPICK_SPEC_STRUCT_TYPES(BINPICK_INSTANTIATE)
BINPICK_INSTANTIATE(HumanObstacleInfo)
#define BINPICK_INSTANTIATE_ENUM(T, NAME) BINPICK_INSTANTIATE(T)
BINPICK_SPEC_ENUM_TYPES(BINPICK_INSTANTIATE_ENUM)
#undef BINPICK_INSTANTIATE_ENUM
#undef BINPICK_INSTANTIATE

}  // namespace binpick::spec
