#include "binpick/module/spec/mapping.h"

#include <sstream>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/enums.h"
#include "binpick/module/spec/internal/fields.h"
#include "binpick/module/spec/subsystem_id.h"

namespace binpick::spec {
namespace {

using internal::FieldInfo;
using internal::IsOptional;
using internal::IsVector;
using internal::Reflect;

// How a member looks in JSON, for the "JSON value" column.
template <class M>
std::string JsonValue() {
  if constexpr (IsOptional<M>::value) {
    return JsonValue<typename M::value_type>();
  } else if constexpr (IsVector<M>::value) {
    return "array of " + JsonValue<typename M::value_type>();
  } else if constexpr (std::is_same_v<M, bool>) {
    return "boolean";
  } else if constexpr (std::is_same_v<M, double>) {
    return "number";
  } else if constexpr (std::is_same_v<M, Natural>) {
    return "natural number";
  } else if constexpr (std::is_same_v<M, std::string>) {
    return "string";
  } else if constexpr (std::is_same_v<M, AreaCategory>) {
    return "`AreaCategory` string";
  } else if constexpr (std::is_same_v<M, HumanObstacleInfo>) {
    return "`{\"point_info\": …}` or `{\"human_obstacle_presence\": …}`";
  } else {
    return std::string("`") + Reflect<M>::info.cpp + "` object";
  }
}

template <class T>
void TypeTable(std::ostringstream& out) {
  const auto& info = Reflect<T>::info;
  out << "### " << info.section << " " << info.ja << " (" << info.en << ")\n\n";
  out << "C++ `binpick::spec::" << info.cpp << "`; `--type " << info.name << "`\n\n";
  out << "| spec name | English | C++ member | JSON key | JSON value | M/O | multiplicity |\n";
  out << "|---|---|---|---|---|---|---|\n";
  const T value{};
  Reflect<T>::Fields(value, [&](const FieldInfo& field, const auto& member) {
    using M = std::decay_t<decltype(member)>;
    out << "| " << field.ja << " | " << field.en << " | `" << info.cpp << "::" << field.key
        << "` | `" << field.key << "` | " << JsonValue<M>() << " | "
        << (field.presence == internal::kM ? "M" : "O") << " | " << field.multiplicity << " |\n";
  });
  out << "\n";
}

template <class E>
void EnumTable(std::ostringstream& out, const char* section, const char* ja, const char* cpp,
               const char* name) {
  out << "### " << section << " " << ja << " (" << cpp << ")\n\n";
  out << "C++ `binpick::spec::" << cpp << "`; `--type " << name << "`\n\n";
  out << "| spec name | JSON string |\n|---|---|\n";
  for (const auto& entry : EnumEntries<E>()) {
    out << "| " << entry.ja << " | `\"" << entry.name << "\"` |\n";
  }
  out << "\n";
}

}  // namespace

std::string SpecMappingMarkdown() {
  std::ostringstream out;
  out << "## Types\n\n";
#define BINPICK_TABLE(T) TypeTable<T>(out);
  BINPICK_SPEC_STRUCT_TYPES(BINPICK_TABLE)
#undef BINPICK_TABLE
  out << "### 3.2.2.2 人・障害物情報 (Human/obstacle information)\n\n"
      << "C++ `binpick::spec::HumanObstacleInfo` = `std::variant<PointInfo, "
         "HumanObstaclePresence>`; `--type human_obstacle_info`. JSON: an object with exactly one "
         "key naming the concrete type: `{\"point_info\": {…}}` or "
         "`{\"human_obstacle_presence\": {…}}`.\n\n";
  out << "## Enumerations\n\n";
  EnumTable<AreaCategory>(out, "3.2.1.21", "エリア区分", "AreaCategory", "area_category");
  EnumTable<WorkCommandResponse>(out, "3.2.3.2", "作業指令応答", "WorkCommandResponse",
                                 "work_command_response");
  EnumTable<SettingResult>(out, "3.2.3.10", "設定結果", "SettingResult", "setting_result");
  out << "## crsId registry\n\n";
  out << "| crsId | name | position numbers | orientation numbers | for | description |\n";
  out << "|---|---|---|---|---|---|\n";
  for (const auto& layout : CrsRegistry()) {
    std::string use;
    if (layout.for_positions) use = "positions";
    if (layout.for_poses) use += use.empty() ? "poses" : ", poses";
    out << "| " << layout.id << " | `" << layout.name << "` | " << layout.position_size << " | "
        << layout.orientation_size << " | " << use << " | " << layout.description << " |\n";
  }
  out << "\nWithout a crsId a position uses " << crs::kDefaultPosition << " and a pose uses "
      << crs::kDefaultPose << ".\n\n";
  out << "## Subsystem ids (ErrorInfo::subsystem_id)\n\n";
  out << "| id | name | spec name |\n|---|---|---|\n";
  for (const auto& entry : SubsystemTable()) {
    out << "| " << ToValue(entry.id) << " | `" << entry.name << "` | " << entry.ja << " |\n";
  }
  return out.str();
}

}  // namespace binpick::spec
