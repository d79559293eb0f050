// The place search: ambiguity resolution at each kept detection's place.
//
// A part can be kept at the right place in a wrong pose that explains nearly as much as the
// right one: a box-like part in a wrong turn of its box, or a pose whose cluster took in the
// right hypotheses and kept its own (the greedy clustering joins poses 30 degrees apart). Each
// kept detection that is not near certain is tried, refined, in every turn of the box (each
// moved to where the turned model overlays the model, where a detection of the wrong turn
// converged) and from the place_candidates hypotheses at its place that look best (Look, to
// 0.05 x diameter), one per cluster; Impl::Contest decides among them by the pixels where they
// differ. Then the suppression runs again: another pose explains other pixels.
#include <algorithm>
#include <cmath>

#include "binpick/geometry/parallel.h"
#include "binpick/perception/pose_estimation/detection_run.h"

namespace binpick::perception::internal {

void DetectionRun::PlaceSearch() {
  if (!(m_.params.turn_test_confidence > 0) || Stopped()) return;
  const SceneView& view = *view_;
  const double place = m_.params.nms_ratio * m_.diameter;
  const float t_thr = static_cast<float>(m_.params.cluster_translation_ratio * m_.diameter);
  const double r_thr = m_.params.cluster_rotation_deg * M_PI / 180.0;
  const float tol = m_.PlaceTolerance(view);
  struct Start {
    std::size_t place;  // Of `searched`.
    Eigen::Isometry3f X;
  };
  std::vector<Start> starts;
  std::vector<std::size_t> searched;
  std::vector<PoseEstimator::Impl::Place> places;  // Of `searched`.
  for (std::size_t i : kept_index_) {
    const Detection& d = all_detections_[i];
    if (!(d.surface * d.outline < m_.params.turn_test_confidence)) continue;
    searched.push_back(i);
    const Eigen::Isometry3f X = d.X_SO.cast<float>();
    places.push_back(m_.PlaceOf(view, X));
    for (const Eigen::Isometry3f& X0 : m_.TurnStarts(view, places.back())) starts.push_back({searched.size() - 1, X0});
    if (m_.params.place_candidates == 0) continue;
    std::vector<std::pair<double, std::size_t>> at_place;  // (look, hypothesis)
    for (std::size_t h = 0; h < all_hypotheses_.size(); ++h) {
      if ((all_hypotheses_[h].X_SO.translation() - X.translation()).norm() < place) at_place.push_back({0.0, h});
    }
    for (auto& [look, h] : at_place) look = m_.Look(frame_, all_hypotheses_[h].X_SO, tol);
    std::stable_sort(at_place.begin(), at_place.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<Eigen::Isometry3f> chosen{X};  // The kept pose's cluster is refined already.
    for (const auto& [look, h] : at_place) {
      // Best first: once one is not Promising, none after it is.
      if (static_cast<int>(chosen.size()) > m_.params.place_candidates ||
          !PoseEstimator::Impl::Promising(look, places.back())) {
        break;
      }
      const Eigen::Isometry3f& Y = all_hypotheses_[h].X_SO;
      const bool seen =
          std::any_of(chosen.begin(), chosen.end(), [&](const Eigen::Isometry3f& C) { return SamePose(C, Y, t_thr, r_thr); });
      if (seen) continue;
      chosen.push_back(Y);
      starts.push_back({searched.size() - 1, Y});
    }
  }
  std::vector<Verified> tried(starts.size());
  ParallelFor(
      starts.size(), [&](std::size_t t) { tried[t] = m_.Try(view, starts[t].X, places[starts[t].place]); },
      [&] { return Stopped(); });
  std::size_t changed = 0;
  std::vector<Eigen::Isometry3f> losers;  // The poses Contest replaced...
  std::vector<std::size_t> replaced;      // ...at these detections.
  if (!Stopped()) {
    std::size_t t = 0;
    for (std::size_t k = 0; k < searched.size(); ++k) {
      const std::size_t i = searched[k];
      std::vector<Verified> here;
      for (; t < starts.size() && starts[t].place == k; ++t) here.push_back(std::move(tried[t]));
      Verified v{all_detections_[i], std::move(all_explained_[i]), std::move(all_renderings_[i])};
      const Eigen::Isometry3f lost = all_detections_[i].X_SO.cast<float>();
      if (m_.Contest(view, v, here)) {
        ++changed;
        losers.push_back(lost);
        replaced.push_back(i);
      }
      all_detections_[i] = v.det;
      all_explained_[i] = std::move(v.explained);
      all_renderings_[i] = std::move(v.rendering);
    }
  }
  // A pose that lost the contest at its place loses it wherever else it was found: another
  // cluster refined to the same pose (within the clustering's thresholds) would otherwise
  // outrank the winner at the next suppression and push it out as a duplicate.
  for (std::size_t j = 0; j < all_detections_.size(); ++j) {
    if (std::find(replaced.begin(), replaced.end(), j) != replaced.end()) continue;
    Detection& d = all_detections_[j];
    const Eigen::Isometry3f X = d.X_SO.cast<float>();
    const bool lost_already =
        std::any_of(losers.begin(), losers.end(), [&](const Eigen::Isometry3f& L) { return SamePose(X, L, t_thr, r_thr); });
    if (lost_already) d.confidence = 0;
  }
  stats_.turn_tests = searched.size();
  stats_.turned = changed;
  if (changed > 0) Suppress();
}

}  // namespace binpick::perception::internal
