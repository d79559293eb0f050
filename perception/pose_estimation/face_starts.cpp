// Face starts: the model laid face down onto the scene's planar regions.
//
// A box-like part standing on end shows the camera one planar face: its pairs never vote
// (Impl::Key), and its outline, a rectangle, votes as much for a lying part's face. So while
// fewer parts than asked are found, every planar region of the scene that no near-certain
// detection (from turn_test_confidence) mostly explains gets the model laid onto it by each
// face of its size (Impl::FaceStarts). Each start takes four ICP steps and the quick look at
// the band; the two best of each region, and at most face_starts_per_result per part asked,
// best first, are refined and verified as new detections, and the suppression runs again.
#include <algorithm>
#include <cmath>

#include "binpick/geometry/parallel.h"
#include "binpick/perception/pose_estimation/detection_run.h"

namespace binpick::perception::internal {

void DetectionRun::FaceStarts() {
  if (m_.params.face_starts_per_result <= 0 || Missing() == 0 || m_.faces.empty() || Stopped()) return;
  const geometry::PinholeIntrinsics& K = frame_.K;
  const SceneView& view = *view_;
  std::vector<bool> sure(static_cast<std::size_t>(K.width) * K.height, false);
  for (std::size_t k = 0; k < kept_.size(); ++k) {
    if (kept_[k].surface * kept_[k].outline < m_.params.turn_test_confidence) continue;
    for (std::int32_t px : all_explained_[kept_index_[k]]) sure[static_cast<std::size_t>(px)] = true;
  }
  // Normals at the voting voxel: the fine cloud's, a pixel or two apart, are too noisy to grow
  // planes over.
  const int step = PixelStep(frame_, m_.voxel);
  const std::vector<OrientedPoint> coarse = SceneFromDepth(frame_, 0.25f * m_.voxel + 0.002f, step);
  struct FaceStart {
    Eigen::Isometry3f X;
    std::size_t region;
    double look = 0;
  };
  std::vector<FaceStart> face_starts;
  std::size_t regions = 0;
  // The starts on one region (none when it fits no face, or when it is mostly sure).
  const auto lay = [&](const std::vector<std::size_t>& members) {
    std::vector<Eigen::Vector3f> points;
    Eigen::Vector3f n = Eigen::Vector3f::Zero();
    std::size_t on_sure = 0;
    for (std::size_t i : members) {
      points.push_back(coarse[i].p);
      n += coarse[i].n;
      const Eigen::Vector2d uv = K.Project(coarse[i].p.cast<double>());
      const std::size_t px =
          static_cast<std::size_t>(std::lround(uv.y())) * K.width + static_cast<std::size_t>(std::lround(uv.x()));
      on_sure += sure[px];
    }
    if (2 * on_sure > members.size()) return std::vector<Eigen::Isometry3f>{};
    return m_.FaceStarts(FitRegion(points, n.normalized()));
  };
  constexpr std::size_t kLeast = 10;
  for (const CoplanarGroup& group : PlanarRegions(coarse, K, step, view.band, kLeast)) {
    // Merged and as grown: merging mends a face that growing split, but can also join a face
    // to a neighbour's coplanar one, a region that then fits another face of the part. Each is
    // its own region.
    std::vector<std::vector<Eigen::Isometry3f>> laid{lay(group.points)};
    for (const std::vector<std::size_t>& part : group.parts) {
      if (part.size() >= kLeast) laid.push_back(lay(part));
    }
    for (const std::vector<Eigen::Isometry3f>& starts : laid) {
      if (starts.empty()) continue;
      for (const Eigen::Isometry3f& X : starts) face_starts.push_back({X, regions});
      ++regions;
    }
  }
  ParallelFor(
      face_starts.size(),
      [&](std::size_t k) {
        face_starts[k].X = m_.Icp(view, face_starts[k].X, 4);
        face_starts[k].look = m_.Look(frame_, face_starts[k].X, view.band);
      },
      [&] { return Stopped(); });
  std::stable_sort(face_starts.begin(), face_starts.end(), [](const FaceStart& a, const FaceStart& b) { return a.look > b.look; });
  std::vector<int> per_region(regions, 0);
  std::vector<Eigen::Isometry3f> chosen;
  const std::size_t most = static_cast<std::size_t>(m_.params.face_starts_per_result) * static_cast<std::size_t>(top_k_);
  for (const FaceStart& f : face_starts) {
    if (chosen.size() >= most) break;
    if (per_region[f.region]++ < 2) chosen.push_back(f.X);
  }
  std::vector<Verified> refined(chosen.size());
  ParallelFor(
      chosen.size(), [&](std::size_t k) { refined[k] = m_.RefineAndVerify(view, chosen[k], 0); }, [&] { return Stopped(); });
  for (Verified& v : refined) Add(std::move(v));
  stats_.face_starts = chosen.size();
  if (!chosen.empty()) Suppress();
}

}  // namespace binpick::perception::internal
