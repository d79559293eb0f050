#include "binpick/module/spec/validation.h"

#include <cmath>
#include <map>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/internal/fields.h"
#include "binpick/module/spec/subsystem_id.h"

namespace binpick::spec {
namespace {

using internal::FieldInfo;
using internal::Index;
using internal::IsOptional;
using internal::IsVector;
using internal::Join;
using internal::Num;
using internal::Reflect;
using Issues = std::vector<Issue>;

// Type-specific rules, run after the fields of a value were checked. Positions and poses of
// every frame are checked against their crsId; the types below add their own rules.
template <class T>
void CheckRules(const T& value, const std::string& path, Issues& issues) {
  if constexpr (std::is_base_of_v<Position, T>) {
    CheckPosition(value, path, issues);
  } else if constexpr (std::is_base_of_v<Pose, T>) {
    CheckPose(value, path, issues);
  }
}

template <>
void CheckRules(const Area3D& area, const std::string& path, Issues& issues) {
  Eigen::Vector3d start;
  Eigen::Vector3d end;
  try {
    start = ToVector3(area.start);
    end = ToVector3(area.end);
  } catch (const SpecError&) {
    return;  // The corner itself was reported by its own check.
  }
  const char* axes = "xyz";
  for (int i = 0; i < 3; ++i) {
    const std::string axis(1, axes[i]);
    if (start[i] == end[i]) {
      issues.push_back({path, "zero-volume box: start." + axis + " == end." + axis + " == " +
                                  Num(start[i]) + " m"});
    } else if (start[i] > end[i]) {
      issues.push_back({path, "inverted box: start." + axis + " (" + Num(start[i]) +
                                  " m) > end." + axis + " (" + Num(end[i]) + " m)"});
    }
  }
}

template <>
void CheckRules(const Property& property, const std::string& path, Issues& issues) {
  if (property.name.empty()) issues.push_back({Join(path, "name"), "must not be empty"});
}

template <>
void CheckRules(const DischargeDetectionRequest& request, const std::string& path, Issues& issues) {
  const auto& e = request.part_extent_m;
  if (!e.empty() && e.size() != 3) {
    issues.push_back({Join(path, "part_extent_m"), "needs 3 numbers (x, y, z, m) or none, got " + std::to_string(e.size())});
    return;
  }
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (!(std::isfinite(e[i]) && e[i] > 0)) issues.push_back({Index(Join(path, "part_extent_m"), i), "must be a positive length (m), got " + Num(e[i])});
  }
}

template <>
void CheckRules(const WorkCommand& command, const std::string& path, Issues& issues) {
  if (command.pick_count == 0) {
    issues.push_back({Join(path, "pick_count"), "must be at least 1, got 0"});
  }
}

template <>
void CheckRules(const WorkCommandList& list, const std::string& path, Issues& issues) {
  if (list.commands.empty()) {
    issues.push_back({Join(path, "commands"), "must hold at least one work command (1..N)"});
  }
  std::map<WorkCommandId, std::size_t> first_index;
  for (std::size_t i = 0; i < list.commands.size(); ++i) {
    const WorkCommandId id = list.commands[i].work_command_id;
    const auto [it, inserted] = first_index.emplace(id, i);
    if (!inserted) {
      issues.push_back({Join(Index(Join(path, "commands"), i), "work_command_id"),
                        "duplicate work command id " + std::to_string(id) + " (also commands[" +
                            std::to_string(it->second) + "])"});
    }
  }
}

template <>
void CheckRules(const ErrorInfo& info, const std::string& path, Issues& issues) {
  if (!FindSubsystem(info.subsystem_id)) {
    std::string known;
    for (const auto& entry : SubsystemTable()) {
      known += (known.empty() ? "" : ", ") + std::to_string(ToValue(entry.id)) + " (" +
               std::string(entry.name) + ")";
    }
    issues.push_back({Join(path, "subsystem_id"), "unknown subsystem id " +
                                                      std::to_string(info.subsystem_id) +
                                                      " (known: " + known + ")"});
  }
  if (info.message.empty()) issues.push_back({Join(path, "message"), "must not be empty"});
}

template <>
void CheckRules(const WorkResult& result, const std::string& path, Issues& issues) {
  if (result.pickup_number == 0) {
    issues.push_back({Join(path, "pickup_number"), "must be at least 1 (picks count from 1), got 0"});
  }
  if (result.cycle_time && std::isfinite(*result.cycle_time) && *result.cycle_time < 0) {
    issues.push_back({Join(path, "cycle_time"), "must be >= 0 s, got " + Num(*result.cycle_time)});
  }
}

template <>
void CheckRules(const SurroundingRecognitionResult& result, const std::string& path,
                Issues& issues) {
  if (result.intrusions.empty()) {
    issues.push_back({Join(path, "intrusions"),
                      "must hold at least one intrusion info (1..N: the subsystem's alive signal)"});
  }
}

template <class T>
void Check(const T& value, const std::string& path, Issues& issues) {
  if constexpr (std::is_same_v<T, double>) {
    if (!std::isfinite(value)) {
      issues.push_back({path, "must be a finite number, got " + Num(value)});
    }
  } else if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, Natural> ||
                       std::is_same_v<T, std::string> || std::is_enum_v<T>) {
    // Nothing beyond the type.
  } else if constexpr (IsOptional<T>::value) {
    if (value) Check(*value, path, issues);
  } else if constexpr (IsVector<T>::value) {
    for (std::size_t i = 0; i < value.size(); ++i) Check(value[i], Index(path, i), issues);
  } else if constexpr (std::is_same_v<T, HumanObstacleInfo>) {
    std::visit(
        [&](const auto& concrete) {
          using C = std::decay_t<decltype(concrete)>;
          Check(concrete, Join(path, Reflect<C>::info.name), issues);
        },
        value);
  } else {
    Reflect<T>::Fields(value, [&](const FieldInfo& field, const auto& member) {
      Check(member, Join(path, field.key), issues);
    });
    CheckRules(value, path, issues);
  }
}

}  // namespace

template <class T>
std::vector<Issue> Validate(const T& value) {
  Issues issues;
  Check(value, "", issues);
  return issues;
}

#define BINPICK_INSTANTIATE(T) template std::vector<Issue> Validate<T>(const T&);
BINPICK_SPEC_STRUCT_TYPES(BINPICK_INSTANTIATE)
BINPICK_INSTANTIATE(HumanObstacleInfo)
#define BINPICK_INSTANTIATE_ENUM(T, NAME) BINPICK_INSTANTIATE(T)
BINPICK_SPEC_ENUM_TYPES(BINPICK_INSTANTIATE_ENUM)
#undef BINPICK_INSTANTIATE_ENUM
#undef BINPICK_INSTANTIATE

}  // namespace binpick::spec
