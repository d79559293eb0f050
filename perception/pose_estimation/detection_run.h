#pragma once
// One run of PoseEstimator::Detect on one frame: the scene prepared once, and what every stage
// adds to and reads from (the refined detections of every pass, the pixels each explains, the
// kept list). Each stage is a method defined in the file of its concept:
//   detection_run.cpp   the scene, the suppression, the extra passes, the outline alignment;
//   voting.cpp          a voting pass (votes, clusters, the quick look, refinement);
//   face_starts.cpp     the face starts;
//   place_search.cpp    the place search.
// Internal to the estimator.

#include <chrono>
#include <cstdint>
#include <optional>
#include <vector>

#include "binpick/module/spec/stop_condition.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception::internal {

// The voting cloud with its outline and their indices (cells of half a diameter).
struct VotingScene {
  const std::vector<OrientedPoint>* points;
  const SpatialHash* points_hash;
  const std::vector<OrientedPoint>* boundary;
  const SpatialHash* boundary_hash;
};

// The pose hypotheses of the scene points `references` index: each votes with its neighbours
// within the diameter (surface pairs and surface-to-boundary pairs) into a (model point,
// rotation angle) accumulator, and its max_peaks_per_reference strongest peaks (at least 3
// votes) become hypotheses. Features shared by more than `common` model pairs do not vote. In
// the references' order, whichever thread voted; no reference is taken once `stop` says so.
std::vector<Hypothesis> CastVotes(const PoseEstimator::Impl& m, const VotingScene& scene,
                                  const std::vector<std::size_t>& references, std::uint32_t common,
                                  const spec::StopCondition& stop);

// A cluster of hypotheses: the pose of its strongest, the votes of all.
struct PoseCluster {
  Eigen::Isometry3f X;
  int votes;
};

// Greedy pose clustering, strongest hypothesis first (ties by position, then order): a
// hypothesis joins the first cluster within cluster_translation_ratio x diameter and
// cluster_rotation_deg of it. At most 2001 clusters, strongest first.
std::vector<PoseCluster> ClusterPoses(const PoseEstimator::Impl& m, std::vector<Hypothesis> hypotheses);

// The clusters to refine: the strongest 6 x to_refine by votes, ranked by votes x their quick
// look (Look, to max(0.1 x diameter, 2 voxels)), then the best at most clusters_per_place to
// a place (within nms_ratio x diameter), to_refine in all.
std::vector<PoseCluster> ClustersToRefine(const PoseEstimator::Impl& m, const DepthFrame& frame,
                                          std::vector<PoseCluster> clusters, std::size_t to_refine);

class DetectionRun {
 public:
  DetectionRun(const PoseEstimator::Impl& model, const DepthFrame& frame, int top_k, const spec::StopCondition& stop);

  /// Scene points, the fine cloud and its index, the voting cloud (without a dominant plane)
  /// and the outline. False when the scene has too few points to vote.
  bool PrepareScene();
  /// A voting pass from these references, refining at most `to_refine` clusters; its
  /// detections are added to the run's.
  void VotingPass(const std::vector<std::size_t>& references, std::size_t to_refine);
  /// Non-maximum suppression over every detection so far, best first: the kept list.
  void Suppress();
  /// The first pass: every stride-th voting point, clusters for every result asked.
  void FirstPass();
  /// Passes over the voting points no found part explains, while fewer parts than asked are
  /// found (extra_passes at most).
  void ExtraPasses();
  /// The model laid face down onto the scene's planar regions no sure detection explains.
  void FaceStarts();
  /// Every kept detection that is not near certain, tried in every turn of the box and from
  /// the best-looking hypotheses at its place.
  void PlaceSearch();
  /// The kept poses aligned to the measured outline, best first again.
  void AlignOutlines();

  [[nodiscard]] const std::vector<Detection>& kept() const { return kept_; }
  [[nodiscard]] const DetectStats& stats() const { return stats_; }

 private:
  // Milliseconds since the run began.
  [[nodiscard]] double Ms() const;
  // Kept detections from found_confidence up still missing to top_k.
  [[nodiscard]] std::size_t Missing() const;
  [[nodiscard]] bool Stopped() const { return stop_.ShouldStop(); }
  void Add(Verified&& v);

  const PoseEstimator::Impl& m_;
  const DepthFrame& frame_;
  const int top_k_;
  const spec::StopCondition& stop_;
  const float diameter_;
  const std::chrono::steady_clock::time_point start_;

  // The scene.
  std::vector<OrientedPoint> fine_;
  std::optional<SpatialHash> fine_hash_;
  std::vector<OrientedPoint> scene_;     // The voting cloud.
  std::vector<OrientedPoint> boundary_;  // Its outline samples.
  std::optional<SpatialHash> scene_hash_, boundary_hash_;
  std::optional<SceneView> view_;
  std::uint32_t common_ = 0;  // Table entries above which a feature is too common to vote.
  std::size_t stride_ = 1;    // The first pass's reference stride.

  // Every pass's refined detections, the pixels each explains and its rendering (for the
  // place search's contest and the polish); the hypotheses of every pass.
  std::vector<Detection> all_detections_;
  std::vector<std::vector<std::int32_t>> all_explained_;
  std::vector<Rendering> all_renderings_;
  std::vector<Hypothesis> all_hypotheses_;

  // The suppression's result.
  std::vector<Detection> kept_;
  std::vector<std::size_t> kept_index_;  // Of all_detections_.
  std::vector<bool> found_claimed_;      // The pixels of the detections from found_confidence up.
  std::size_t found_ = 0;

  DetectStats stats_;
};

}  // namespace binpick::perception::internal
