// Voting (Drost et al., CVPR 2010, with Vidal et al. 2018's improvements), pose clustering and
// the choice of the clusters to refine: one pass of PoseEstimator::Detect.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <numeric>

#include "binpick/geometry/parallel.h"
#include "binpick/perception/pose_estimation/detection_run.h"

namespace binpick::perception::internal {

std::vector<Hypothesis> CastVotes(const PoseEstimator::Impl& m, const VotingScene& scene,
                                  const std::vector<std::size_t>& references, std::uint32_t common,
                                  const spec::StopCondition& stop) {
  const std::vector<OrientedPoint>& points = *scene.points;
  const std::vector<OrientedPoint>& boundary = *scene.boundary;
  const float diameter = static_cast<float>(m.diameter);
  std::vector<Hypothesis> hypotheses;
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  const auto vote = [&] {
    const std::size_t n_alpha = static_cast<std::size_t>(m.alpha_bins);
    const std::size_t cells = m.model.size() * n_alpha;
    std::vector<std::int32_t> accumulator(cells, 0);
    const std::size_t max_peaks = static_cast<std::size_t>(m.params.max_peaks_per_reference);
    std::vector<std::pair<std::int32_t, std::size_t>> peaks;  // (support, cell), best first.
    const float inv_step = 1.0f / m.angle_step;
    const float pi = static_cast<float>(M_PI);
    std::vector<Hypothesis> local;
    for (std::size_t r = next++; r < references.size(); r = next++) {
      if (stop.ShouldStop()) break;
      const OrientedPoint& sr = points[references[r]];
      const Eigen::Isometry3f Ts = LocalFrame(sr);
      // The votes of the pair (sr, si) under `key` of a table: one per entry, to the entry's
      // model reference at the rotation angle that carries the model pair onto the scene's.
      // No branch per vote: the accumulator is scanned for its peaks afterwards, which costs
      // less than keeping a list of the cells voted for (a third of the votes are a cell's
      // first, an unpredictable branch).
      const auto cast = [&](const std::vector<std::uint32_t>& offsets, const std::vector<PairEntry>& entries,
                            std::uint32_t key, const OrientedPoint& si) {
        if (key + 1 >= offsets.size()) return;
        const std::uint32_t begin = offsets[key], end = offsets[key + 1];
        if (begin == end || end - begin > common) return;
        const Eigen::Vector3f q = Ts * si.p;
        const float alpha_s = std::atan2(q.z(), q.y());
        for (std::uint32_t k = begin; k < end; ++k) {
          const PairEntry& e = entries[k];
          float alpha = alpha_s - e.alpha;
          alpha += alpha < -pi ? 2 * pi : 0.0f;
          alpha -= alpha >= pi ? 2 * pi : 0.0f;
          const int bin = std::min(static_cast<int>((alpha + pi) * inv_step), m.alpha_bins - 1);
          ++accumulator[static_cast<std::size_t>(e.reference) * n_alpha + static_cast<std::size_t>(bin)];
        }
      };
      scene.points_hash->ForEachWithin(sr.p, diameter, [&](int i) {
        const OrientedPoint& si = points[static_cast<std::size_t>(i)];
        bool ok = false;
        const std::uint32_t key = m.Key(sr, si, ok);
        if (ok) cast(m.offsets, m.entries, key, si);
      });
      scene.boundary_hash->ForEachWithin(sr.p, diameter, [&](int i) {
        const OrientedPoint& bi = boundary[static_cast<std::size_t>(i)];
        bool ok = false;
        const std::uint32_t key = m.Key<true>(sr, bi, ok);
        if (ok) cast(m.edge_offsets, m.edge_entries, key, bi);
      });
      // The strongest peaks become pose candidates. Vote spreading, done at the peaks rather
      // than per vote (half the accumulator writes): a voted cell's support is its votes plus
      // its stronger neighbour's over the rotation angle. Ties go to the lower cell.
      // A row whose largest count is c holds no support above 2c: rows that cannot beat the
      // weakest peak kept are passed over after one (vectorised) maximum, and each row is
      // cleared for the next reference while it is in the cache.
      peaks.clear();
      for (std::size_t row = 0; row < cells; row += n_alpha) {
        std::int32_t* a = accumulator.data() + row;
        std::int32_t most = 0;
        for (std::size_t k = 0; k < n_alpha; ++k) most = std::max(most, a[k]);
        if (most == 0) continue;
        if (peaks.size() == max_peaks && 2 * most <= peaks.back().first) {
          std::fill(a, a + n_alpha, 0);
          continue;
        }
        for (std::size_t k = 0; k < n_alpha; ++k) {
          if (a[k] == 0) continue;
          const std::int32_t support = a[k] + std::max(a[k == 0 ? n_alpha - 1 : k - 1], a[k + 1 == n_alpha ? 0 : k + 1]);
          if (peaks.size() == max_peaks && support <= peaks.back().first) continue;
          auto at = std::upper_bound(peaks.begin(), peaks.end(), support,
                                     [](std::int32_t s, const auto& p) { return s > p.first; });
          peaks.insert(at, {support, row + k});
          if (peaks.size() > max_peaks) peaks.pop_back();
        }
        std::fill(a, a + n_alpha, 0);
      }
      std::uint32_t rank = 0;
      for (const auto& [votes, cell] : peaks) {
        if (votes < 3) break;
        const std::size_t mr = cell / n_alpha;
        const float alpha = (static_cast<float>(cell % n_alpha) + 0.5f) * m.angle_step - static_cast<float>(M_PI);
        const Eigen::Isometry3f X = Ts.inverse() * Eigen::AngleAxisf(alpha, Eigen::Vector3f::UnitX()) * m.model_frames[mr];
        local.push_back({X, votes, static_cast<std::uint32_t>(r * max_peaks) + rank++});
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    hypotheses.insert(hypotheses.end(), local.begin(), local.end());
  };
  RunWorkers(WorkersFor(references.size()), [&](int) { vote(); });
  // The workers took the references in whatever order they came: put the hypotheses back in
  // the references' order, so that ties (in the clustering, in the place search's looks) fall
  // the same way in every run.
  std::sort(hypotheses.begin(), hypotheses.end(), [](const Hypothesis& a, const Hypothesis& b) { return a.order < b.order; });
  return hypotheses;
}

std::vector<PoseCluster> ClusterPoses(const PoseEstimator::Impl& m, std::vector<Hypothesis> hypotheses) {
  std::sort(hypotheses.begin(), hypotheses.end(), [](const Hypothesis& a, const Hypothesis& b) {
    if (a.votes != b.votes) return a.votes > b.votes;
    if (a.X_SO.translation().x() != b.X_SO.translation().x()) return a.X_SO.translation().x() < b.X_SO.translation().x();
    return a.order < b.order;
  });
  std::vector<PoseCluster> clusters;
  const float t_thr = static_cast<float>(m.params.cluster_translation_ratio * m.diameter);
  const double r_thr = m.params.cluster_rotation_deg * M_PI / 180.0;
  for (const auto& h : hypotheses) {
    bool merged = false;
    for (auto& c : clusters) {
      if (SamePose(c.X, h.X_SO, t_thr, r_thr)) {
        c.votes += h.votes;
        merged = true;
        break;
      }
    }
    if (!merged) clusters.push_back({h.X_SO, h.votes});
    if (clusters.size() > 2000) break;
  }
  std::sort(clusters.begin(), clusters.end(), [](const PoseCluster& a, const PoseCluster& b) { return a.votes > b.votes; });
  return clusters;
}

std::vector<PoseCluster> ClustersToRefine(const PoseEstimator::Impl& m, const DepthFrame& frame,
                                          std::vector<PoseCluster> clusters, std::size_t to_refine) {
  // Votes rank clusters poorly in a full bin (a large face collects votes for every pose that
  // puts a model face on it). So the strongest clusters by votes get a quick look first: the
  // share of (every 16th, camera-facing) model points that land near the measured depth, less
  // those the sensor sees through; the refined ones are the best by that look.
  clusters.resize(std::min(clusters.size(), to_refine * 6));
  const float tol = std::max(0.1f * static_cast<float>(m.diameter), 2.0f * m.voxel);
  std::vector<double> look(clusters.size(), 0.0);
  ParallelFor(clusters.size(), [&](std::size_t c) { look[c] = m.Look(frame, clusters[c].X, tol); });
  std::vector<std::size_t> by_look(clusters.size());
  std::iota(by_look.begin(), by_look.end(), 0);
  std::stable_sort(by_look.begin(), by_look.end(), [&](std::size_t a, std::size_t b) {
    return std::max(look[a], 0.0) * clusters[a].votes > std::max(look[b], 0.0) * clusters[b].votes;
  });
  // The best clusters, but at most clusters_per_place of them at one place (within the NMS
  // radius): in a full bin the best few hundred clusters are mostly rotations of the same few
  // parts, and refining all of them finds the same parts again.
  const float place = static_cast<float>(m.params.nms_ratio * m.diameter);
  std::vector<PoseCluster> chosen;
  for (std::size_t i : by_look) {
    const PoseCluster& c = clusters[i];
    if (chosen.size() >= to_refine) break;
    const auto crowd = std::count_if(chosen.begin(), chosen.end(), [&](const PoseCluster& k) {
      return (k.X.translation() - c.X.translation()).norm() < place;
    });
    if (crowd < m.params.clusters_per_place) chosen.push_back(c);
  }
  return chosen;
}

void DetectionRun::VotingPass(const std::vector<std::size_t>& references, std::size_t to_refine) {
  const double t_pass = Ms();
  const std::vector<Hypothesis> hypotheses =
      CastVotes(m_, {&scene_, &*scene_hash_, &boundary_, &*boundary_hash_}, references, common_, stop_);
  stats_.references += references.size();
  stats_.hypotheses += hypotheses.size();
  all_hypotheses_.insert(all_hypotheses_.end(), hypotheses.begin(), hypotheses.end());
  stats_.vote_ms += Ms() - t_pass;
  const double t_refine = Ms();
  const std::vector<PoseCluster> clusters = ClustersToRefine(m_, frame_, ClusterPoses(m_, hypotheses), to_refine);
  // ---- Refinement (point-to-plane ICP) and verification, per cluster: the detection and the
  // pixels (v * width + u) its rendering explains, measured within the band.
  std::vector<Verified> refined(clusters.size());
  ParallelFor(
      clusters.size(), [&](std::size_t c) { refined[c] = m_.RefineAndVerify(*view_, clusters[c].X, clusters[c].votes); },
      [&] { return Stopped(); });
  stats_.clusters += clusters.size();
  stats_.refine_ms += Ms() - t_refine;
  for (Verified& v : refined) Add(std::move(v));
}

}  // namespace binpick::perception::internal
