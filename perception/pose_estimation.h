#pragma once
/// @file
/// Model-based 6D pose estimation of many instances of one part in clutter, on depth images:
/// point pair features (Drost et al., CVPR 2010) with improvements after Vidal et al. (2018):
/// voxel sampling with normals from the organised depth image, vote spreading over the
/// rotation angle, pose clustering; point-to-plane ICP refinement; verification by projecting
/// the model into the measured depth image (penalising depth seen through the model); and
/// non-maximum suppression by instance position.
///
/// Note: point pair feature matching is covered by an MVTec patent (US 8830229) in some
/// jurisdictions.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/module/spec/stop_condition.h"
#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/mesh.h"
#include "binpick/geometry/point_cloud.h"

namespace binpick::perception {

/// Parameters with their units; `Validate()` names a bad field.
struct PoseEstimationParams {
  double sampling_ratio = 0.05;    ///< Voxel size for model and scene, x diameter.
  double angle_step_deg = 12.0;    ///< Quantisation of the feature angles and the vote angle.
  double scene_sampling_factor = 1.5;  ///< Voting voxel in scenes of > 4000 points, x the model's.
  int reference_stride = 20;       ///< At most every n-th scene point votes (>= ~300 do).
  int max_peaks_per_reference = 5; ///< Pose candidates taken from one reference's votes.
  double cluster_translation_ratio = 0.1;  ///< Pose clustering: translation, x diameter.
  double cluster_rotation_deg = 30.0;      ///< Pose clustering: rotation.
  int clusters_to_refine = 30;     ///< Best clusters refined and verified, at least...
  int clusters_per_result = 3;     ///< ...and this many per result asked (top_k)...
  int clusters_per_place = 2;      ///< ...at most this many within nms_ratio x diameter.
  int icp_iterations = 8;
  double inlier_ratio = 0.03;      ///< Verification inlier band (depth), x diameter...
  double inlier_min_m = 0.002;     ///< ...but at least this, m (sensor noise).
  double nms_ratio = 0.3;          ///< Detections closer than this x diameter are one instance.
  /// A detection whose confirmed pixels are more than this share a better detection's is dropped.
  double max_shared_surface = 0.3;
  /// While fewer parts than asked were found, vote again (up to this many times) from the
  /// scene points no detection explains.
  int extra_passes = 1;
  /// For the extra passes a detection counts as a part found, and its pixels as explained, from
  /// this surface x outline up (the confidence without the twin test's doubt). 0: every kept
  /// detection counts; then, with every part asked for, weak detections (wrong poses, phantoms)
  /// fill the list and keep the passes from running.
  double found_confidence = 0.5;
  /// Surface-to-boundary votes (Choi et al. 2012): the scene's outline is where the depth jumps
  /// by more than this x diameter towards the background. 0: no boundary votes.
  double boundary_jump_ratio = 0.06;
  /// A feature that more model pairs share than this x the model's points does not vote (too
  /// common to say where on the model a reference lies). 0: every feature votes.
  double common_feature_ratio = 1.0;
  /// The place search: a kept detection whose surface x outline is below this is also tried,
  /// refined, in every turn of the model's principal box (half turns about its axes; quarter
  /// turns where two extents are equal) and from the place_candidates best-looking pose
  /// hypotheses at its place; it takes the pose that the pixels where the poses differ side
  /// with. 0: no place search. Not much above 0.95: true poses whose grazing faces the sensor
  /// drops score a few hundredths below 1, and the search would run for nearly every part.
  double turn_test_confidence = 0.95;
  int place_candidates = 16;       ///< Hypotheses tried per searched place, one per pose cluster (0: turns only).
  /// Face starts, while fewer parts than asked were found: the model laid by each face onto
  /// each measured planar region of that face's size (a box-like part standing on end shows
  /// one face, whose pairs never vote). At most this many are refined per result asked (0:
  /// none).
  int face_starts_per_result = 3;
  /// Outline alignment of each reported pose: steps of point-to-plane together with the
  /// rendered outline matched to the measured one (0: none).
  int outline_iterations = 3;
  /// ICP steps more, at the final radius and with every 4th dense sample, for the poses the
  /// twin test and the place search decide between (0: none).
  int settle_iterations = 3;
  int model_samples = 12000;       ///< Surface samples for verification (1 in 16, then 1 in 8, for ICP).
  void Validate() const;
};

/// One detected instance.
struct Detection {
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();  ///< Part in the sensor frame, m.
  /// In [0, 1]: (surface) the fraction of the model's rendered silhouette interior (at this
  /// pose) that the measured depth confirms within the inlier band, less the fraction it
  /// contradicts (measured behind the model: seen through it); unmeasured pixels confirm
  /// nothing. Times (outline) the fraction of the silhouette's edge where the scene beyond lies
  /// behind the model rather than flush with it (where fewer than 20 edge pixels can be judged,
  /// occluded or unmeasured beyond, the missing ones count one half). A fully visible,
  /// well-aligned part scores near 1; a half-buried one about 0.5; a model face laid into a
  /// plane near 0. For a part with a near-symmetric twin, times the twin test's certainty
  /// (docs/work-detection.md).
  double confidence = 0.0;
  double surface = 0.0;  ///< The surface term of the confidence.
  double outline = 0.0;  ///< The outline term of the confidence.
  int votes = 0;  ///< Votes of its pose cluster.
};

/// A depth frame as the estimator needs it.
struct DepthFrame {
  geometry::DepthImage depth;  ///< m, 0 = no measurement.
  geometry::PinholeIntrinsics K;
  /// Optional region of interest, a box in frame R: scene points p_S with X_RS * p_S outside
  /// it are ignored (R is the world when the region is a work command's area).
  std::optional<Eigen::AlignedBox3d> roi_R;
  Eigen::Isometry3d X_RS = Eigen::Isometry3d::Identity();
  /// The sensor's structured-light projector (or ToF illuminator) in the sensor frame, m, when
  /// known. A surface is measured only where the projector lights it, so with it a pose that
  /// claims a lit surface where nothing was measured is contradicted there (the twin test's
  /// and the place search's evidence); without it an unmeasured pixel says nothing.
  std::optional<Eigen::Vector3d> projector_S;
};

/// Where the time of one Detect call went (for reports and benchmarks).
struct DetectStats {
  std::size_t scene_points = 0;  ///< Oriented scene points after voxel sampling.
  std::size_t boundary_points = 0;  ///< Outline samples for surface-to-boundary votes.
  std::size_t references = 0;    ///< Voting references.
  std::size_t hypotheses = 0;    ///< Pose candidates from the votes.
  std::size_t clusters = 0;      ///< Clusters refined and verified.
  std::size_t turn_tests = 0;    ///< Kept detections searched at their place (the place search)...
  std::size_t turned = 0;        ///< ...and of those, given another pose.
  std::size_t face_starts = 0;   ///< Face starts refined and verified.
  double prepare_ms = 0;         ///< Normals, cropping, sampling, the outline.
  double vote_ms = 0;
  double refine_ms = 0;          ///< ICP and verification.
};

/// The per-model preprocessing (the point pair feature table), built once per mesh and
/// parameters.
class PoseEstimator {
 public:
  /// Builds the model from a mesh. Throws geometry::GeometryError for an empty mesh or bad
  /// parameters.
  PoseEstimator(const geometry::TriangleMesh& model, const PoseEstimationParams& params = {});
  /// Builds the model from a cloud with normals (a scanned part, in its own frame). Throws
  /// geometry::GeometryError for fewer than 10 points, missing or non-finite normals, or bad
  /// parameters.
  PoseEstimator(const geometry::PointCloud& model, const PoseEstimationParams& params = {});

  /// What a saved model depends on: a hash of the mesh's vertices and triangles, the
  /// parameters and the file format version.
  static std::uint64_t CacheKey(const geometry::TriangleMesh& model, const PoseEstimationParams& params);
  /// The same for a model cloud (points and normals).
  static std::uint64_t CacheKey(const geometry::PointCloud& model, const PoseEstimationParams& params);
  /// Writes the preprocessed model (binary, little-endian host layout) tagged with `key`.
  /// Throws geometry::GeometryError when the file cannot be written.
  void Save(const std::string& path, std::uint64_t key) const;
  /// Reads a model written by Save. Returns null when the file is missing, is not a model
  /// file, is truncated or carries another key (the caller rebuilds); never throws for a bad
  /// file.
  static std::unique_ptr<PoseEstimator> Load(const std::string& path, std::uint64_t key);
  ~PoseEstimator();
  PoseEstimator(const PoseEstimator&) = delete;
  PoseEstimator& operator=(const PoseEstimator&) = delete;

  /// Up to `top_k` instances, best first. Returns what it has when `stop` says so. An empty
  /// frame or region yields no detections. Throws geometry::GeometryError for a depth image
  /// whose size disagrees with the intrinsics.
  [[nodiscard]] std::vector<Detection> Detect(const DepthFrame& frame, int top_k,
                                              const spec::StopCondition& stop = {},
                                              DetectStats* stats = nullptr) const;

  /// What Detect makes of a part at `X_SO`. With `refine`, what it does with a pose cluster:
  /// point-to-plane ICP from X_SO, verification, for a model with twins the twin decision, and
  /// the place search over the box's turns (see turn_test_confidence; there are no hypotheses
  /// here), and the outline alignment of the result (outline_iterations). Without, the
  /// verification of X_SO as given. For checking a pose from elsewhere: a
  /// tracker, the last frame, a ground truth in an evaluation. `votes` is 0.
  /// Throws geometry::GeometryError for a non-finite pose or a frame Detect would refuse.
  [[nodiscard]] Detection Evaluate(const DepthFrame& frame, const Eigen::Isometry3d& X_SO, bool refine = true) const;

  [[nodiscard]] double diameter() const;
  /// Model points and pair entries in the feature table (for reports).
  [[nodiscard]] std::size_t model_points() const;
  [[nodiscard]] std::size_t table_entries() const;
  /// The model's near-symmetric twins: rotations S (model frame) under which the surface nearly
  /// maps onto itself, so that a detection X may really be X * S (docs/work-detection.md).
  [[nodiscard]] std::vector<Eigen::Isometry3d> twins() const;
  /// The turns of the model's principal box the turn test tries (model frame), each at where
  /// the turned model best overlays the model; the model's exact symmetries left out.
  [[nodiscard]] std::vector<Eigen::Isometry3d> turns() const;

  /// The model, opaque here; its stages (and their tests) see it through
  /// perception/internal/pose_estimator.h.
  struct Impl;
  [[nodiscard]] const Impl& impl() const { return *impl_; }

 private:
  PoseEstimator();
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::perception
