#include <string>

#include <nlohmann/json.hpp>

#include "binpick/cell/cell_file.h"
#include "binpick/cell/internal/fields.h"
#include "binpick/cell/internal/sections.h"
#include "binpick/geometry/errors.h"
#include "binpick/module/spec/error.h"

namespace binpick::cell {

using nlohmann::json;

namespace internal {

void ReadDetection(const json& j, const std::string& file, const std::string& path, perception::PoseEstimationParams& p) {
  CheckKeys(j, file, path, {"sampling_ratio", "angle_step_deg", "scene_sampling_factor", "reference_stride",
                            "max_peaks_per_reference", "cluster_translation_ratio", "cluster_rotation_deg",
                            "clusters_to_refine", "clusters_per_result", "clusters_per_place", "icp_iterations", "inlier_ratio", "inlier_min_m", "nms_ratio", "max_shared_surface", "extra_passes", "found_confidence",
                            "boundary_jump_ratio", "common_feature_ratio", "turn_test_confidence", "place_candidates", "face_starts_per_result", "outline_iterations", "settle_iterations", "model_samples"});
  const auto real = [&](const char* key, double& field) {
    if (j.contains(key)) field = Number(j[key], file, path + "." + key);
  };
  const auto integer = [&](const char* key, int& field) {
    if (j.contains(key)) field = Integer(j[key], file, path + "." + key);
  };
  real("sampling_ratio", p.sampling_ratio);
  real("angle_step_deg", p.angle_step_deg);
  real("scene_sampling_factor", p.scene_sampling_factor);
  integer("reference_stride", p.reference_stride);
  integer("max_peaks_per_reference", p.max_peaks_per_reference);
  real("cluster_translation_ratio", p.cluster_translation_ratio);
  real("cluster_rotation_deg", p.cluster_rotation_deg);
  integer("clusters_to_refine", p.clusters_to_refine);
  integer("clusters_per_result", p.clusters_per_result);
  integer("clusters_per_place", p.clusters_per_place);
  integer("icp_iterations", p.icp_iterations);
  real("inlier_ratio", p.inlier_ratio);
  real("inlier_min_m", p.inlier_min_m);
  real("nms_ratio", p.nms_ratio);
  real("max_shared_surface", p.max_shared_surface);
  integer("model_samples", p.model_samples);
  integer("extra_passes", p.extra_passes);
  real("found_confidence", p.found_confidence);
  real("boundary_jump_ratio", p.boundary_jump_ratio);
  real("common_feature_ratio", p.common_feature_ratio);
  real("turn_test_confidence", p.turn_test_confidence);
  integer("place_candidates", p.place_candidates);
  integer("face_starts_per_result", p.face_starts_per_result);
  integer("outline_iterations", p.outline_iterations);
  integer("settle_iterations", p.settle_iterations);
  try {
    p.Validate();
  } catch (const geometry::GeometryError& e) {
    Fail(file, path, e.what());
  }
}

}  // namespace internal

perception::PoseEstimationParams DetectionParamsFromJsonText(const std::string& text, const std::string& what,
                                                 const perception::PoseEstimationParams& base) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw spec::SpecError(what, std::string("not valid JSON: ") + e.what());
  }
  perception::PoseEstimationParams p = base;
  internal::ReadDetection(j, what, "detection", p);
  return p;
}

}  // namespace binpick::cell
