#include "binpick/perception/pose_estimation/detection_run.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>
#include <numeric>

#include "binpick/geometry/parallel.h"

namespace binpick::perception::internal {

DetectionRun::DetectionRun(const PoseEstimator::Impl& model, const DepthFrame& frame, int top_k,
                           const spec::StopCondition& stop)
    : m_(model),
      frame_(frame),
      top_k_(top_k),
      stop_(stop),
      diameter_(static_cast<float>(model.diameter)),
      start_(std::chrono::steady_clock::now()) {}

double DetectionRun::Ms() const {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
}

std::size_t DetectionRun::Missing() const {
  return static_cast<std::size_t>(top_k_) - std::min(found_, static_cast<std::size_t>(top_k_));
}

void DetectionRun::Add(Verified&& v) {
  all_detections_.push_back(v.det);
  all_explained_.push_back(std::move(v.explained));
  all_renderings_.push_back(std::move(v.rendering));
}

bool DetectionRun::PrepareScene() {
  // Scene: oriented points, fine for ICP and verification, voxelised for voting.
  // Sampled about as densely as the finest use below needs (the ICP and verification cloud).
  const std::vector<OrientedPoint> raw = m_.ScenePoints(frame_);
  if (raw.size() < 10) return false;
  // The fine cloud and its index, on a second thread (when there are two) while this one
  // prepares the voting cloud and the outline (the future waits on every way out).
  std::future<void> fine_ready = std::async(ThreadCount() > 1 ? std::launch::async : std::launch::deferred, [&] {
    fine_ = VoxelDownsample(raw, m_.FineVoxel());
    fine_hash_.emplace(m_.FineIndex(fine_));
  });
  // Voting runs on the scene without its dominant plane, when one plane holds most of it (a
  // floor or table around few parts): coplanar pairs never vote, but every floor point would
  // still be paired with its neighbours. A large remaining scene (a full bin) then votes on
  // points sampled scene_sampling_factor coarser: the feature bins stay the model's, and a
  // true pose still gets hundreds of votes, at less than half the pairs.
  // The plane is found once, at the finer voting voxel.
  float vote_voxel = m_.voxel;
  scene_ = VoxelDownsample(raw, vote_voxel);
  const std::optional<OrientedPoint> plane = DominantPlane(scene_, m_.voxel);
  if (plane) scene_ = WithoutPlane(std::move(scene_), *plane, m_.voxel);
  if (scene_.size() > 4000) {
    vote_voxel = static_cast<float>(m_.params.scene_sampling_factor) * m_.voxel;
    scene_ = VoxelDownsample(raw, vote_voxel);
    if (plane) scene_ = WithoutPlane(std::move(scene_), *plane, m_.voxel);
  }
  stats_.scene_points = scene_.size();
  if (scene_.size() < 3) return false;
  // The outline, for surface-to-boundary votes, sampled like the voting cloud.
  if (!m_.edge_offsets.empty() && m_.params.boundary_jump_ratio > 0) {
    boundary_ = SceneBoundary(frame_, PixelStep(frame_, m_.FineVoxel()),
                              static_cast<float>(m_.params.boundary_jump_ratio) * diameter_, vote_voxel);
  }
  stats_.boundary_points = boundary_.size();
  scene_hash_.emplace(Positions(scene_), diameter_ / 2);
  boundary_hash_.emplace(Positions(boundary_), diameter_ / 2);
  fine_ready.get();
  view_ = SceneView{&frame_, &fine_, &*fine_hash_, m_.Band(), Nearest(frame_)};
  stats_.prepare_ms = Ms();
  // A feature that more model pairs share than there are model points (two perpendicular faces
  // of a box, seen from anywhere on them) says little about where on the model a reference
  // lies, and its votes bury the rarer features' (in a full bin of obj_25 nearly half the votes
  // would be such).
  common_ = m_.params.common_feature_ratio > 0
                ? static_cast<std::uint32_t>(m_.params.common_feature_ratio * static_cast<double>(m_.model.size()))
                : std::numeric_limits<std::uint32_t>::max();
  // Every n-th point votes, but at least ~300 do: a small scene needs all the votes it has.
  stride_ = std::clamp<std::size_t>(scene_.size() / 300, 1, static_cast<std::size_t>(m_.params.reference_stride));
  return true;
}

void DetectionRun::FirstPass() {
  std::vector<std::size_t> references;
  for (std::size_t i = 0; i < scene_.size(); i += stride_) references.push_back(i);
  // More results asked, more clusters refined: each found part costs about two (one lost to a
  // wrong pose at the same place).
  VotingPass(references,
             static_cast<std::size_t>(std::max(m_.params.clusters_to_refine, m_.params.clusters_per_result * top_k_)));
  Suppress();
}

// ---- Non-maximum suppression, best first: by instance position (the same part found twice,
// whatever the rotation, so symmetric twins too), and by measured surface (a pixel shows one
// surface, so a pose whose confirmed pixels are mostly a better detection's is that part
// misplaced, or a phantom straddling parts).
void DetectionRun::Suppress() {
  const geometry::PinholeIntrinsics& K = frame_.K;
  std::vector<std::size_t> order(all_detections_.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (all_detections_[a].confidence != all_detections_[b].confidence) {
      return all_detections_[a].confidence > all_detections_[b].confidence;
    }
    return all_detections_[a].votes > all_detections_[b].votes;
  });
  kept_.clear();
  kept_index_.clear();
  std::vector<bool> claimed(static_cast<std::size_t>(K.width) * K.height, false);
  found_claimed_.assign(claimed.size(), false);
  found_ = 0;
  const double nms = m_.params.nms_ratio * m_.diameter;
  for (std::size_t i : order) {
    const Detection& d = all_detections_[i];
    if (d.confidence <= 0) continue;
    const bool duplicate = std::any_of(kept_.begin(), kept_.end(), [&](const Detection& k) {
      return (k.X_SO.translation() - d.X_SO.translation()).norm() < nms;
    });
    if (duplicate) continue;
    const auto taken = std::count_if(all_explained_[i].begin(), all_explained_[i].end(),
                                     [&](std::int32_t px) { return claimed[static_cast<std::size_t>(px)]; });
    if (static_cast<double>(taken) > m_.params.max_shared_surface * static_cast<double>(all_explained_[i].size())) continue;
    for (std::int32_t px : all_explained_[i]) claimed[static_cast<std::size_t>(px)] = true;
    // Found: a part is there (surface x outline; the twin test's doubt is about which way
    // round it lies, not whether it is there).
    if (d.surface * d.outline >= m_.params.found_confidence) {
      ++found_;
      for (std::int32_t px : all_explained_[i]) found_claimed_[static_cast<std::size_t>(px)] = true;
    }
    kept_.push_back(d);
    kept_index_.push_back(i);
    if (static_cast<int>(kept_.size()) >= top_k_) break;
  }
}

// Fewer parts than asked for found (from found_confidence up): another pass votes from the
// scene points that no such detection explains, five times as densely, and refines for the
// parts still missing. In a full bin the first pass's references are spread over every part;
// the next puts them where parts were missed.
void DetectionRun::ExtraPasses() {
  const geometry::PinholeIntrinsics& K = frame_.K;
  for (int pass = 1; pass <= m_.params.extra_passes && !Stopped(); ++pass) {
    const std::size_t missing = Missing();
    if (missing == 0) break;
    std::vector<std::size_t> unexplained;
    for (std::size_t i = 0; i < scene_.size(); ++i) {
      const Eigen::Vector2d uv = K.Project(scene_[i].p.cast<double>());
      const long u = std::lround(uv.x()), v = std::lround(uv.y());
      if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
      if (!found_claimed_[static_cast<std::size_t>(v) * K.width + static_cast<std::size_t>(u)]) unexplained.push_back(i);
    }
    const std::size_t dense = std::max<std::size_t>(1, stride_ / 5);
    std::vector<std::size_t> again;
    // Each pass starts at another offset, so that it does not repeat the last one's points.
    for (std::size_t k = static_cast<std::size_t>(pass - 1) % dense; k < unexplained.size(); k += dense) {
      again.push_back(unexplained[k]);
    }
    if (again.size() < 10) break;
    VotingPass(again, std::max<std::size_t>(20, static_cast<std::size_t>(m_.params.clusters_per_result) * missing));
    Suppress();
  }
}

// The reported poses, aligned to the measured outline.
void DetectionRun::AlignOutlines() {
  if (m_.params.outline_iterations == 0 || Stopped()) return;
  ParallelFor(
      kept_.size(), [&](std::size_t k) { m_.Polish(*view_, kept_[k], all_renderings_[kept_index_[k]]); },
      [&] { return Stopped(); });
  // Aligned, a detection is confirmed at least as well as before, perhaps better than one
  // ranked above it: best first again.
  std::stable_sort(kept_.begin(), kept_.end(), [](const Detection& a, const Detection& b) { return a.confidence > b.confidence; });
}

}  // namespace binpick::perception::internal
