#pragma once
/// @file
/// Semantic checks of spec values beyond what their C++ types say. Every check reports the field
/// path and the offending value; all issues are collected, not just the first.
///
/// What is checked (besides every number being finite):
/// - Position / Pose: the crsId is registered and fits the kind of value; lengths fit the
///   layout; orientations are rotations (crs.h).
/// - Area3D: both corners convert to Cartesian metres and start < end on every axis (a box with
///   an equal coordinate has zero volume; start > end is inverted).
/// - WorkCommandList: at least one command; no work command id twice.
/// - WorkCommand: pick count at least 1. Property: a non-empty name.
/// - WorkResult: pickup number at least 1, cycle time >= 0. ErrorInfo: a subsystem id from the
///   fixed table (subsystem_id.h), a non-empty message.
/// - SurroundingRecognitionResult: at least one intrusion info (the spec's alive signal).

#include <string>
#include <vector>

#include "binpick/module/spec/error.h"
#include "binpick/module/spec/types.h"

namespace binpick::spec {

/// Every issue of `value`, paths relative to `value` (empty when it is fine). Defined for every
/// type of types.h.
template <class T>
std::vector<Issue> Validate(const T& value);

/// Throws SpecError with every issue when `value` has any.
template <class T>
void ValidateOrThrow(const T& value) {
  auto issues = Validate(value);
  if (!issues.empty()) throw SpecError(std::move(issues));
}

}  // namespace binpick::spec
