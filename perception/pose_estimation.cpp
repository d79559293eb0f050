#include "perception/pose_estimation.h"

#include <unistd.h>
#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <future>
#include <mutex>
#include <numeric>
#include <optional>
#include <unordered_map>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "perception/geometry/errors.h"
#include "perception/internal/spatial_hash.h"
#include "perception/symmetry.h"

#include "perception/geometry/parallel.h"
#include "perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

Detection PoseEstimator::Evaluate(const DepthFrame& frame, const Eigen::Isometry3d& X_SO, bool refine) const {
  const Impl& m = *impl_;
  CheckFrame(frame);
  if (!X_SO.matrix().allFinite()) throw GeometryError("pose estimation: the pose to evaluate is not finite");
  const std::vector<OrientedPoint> fine = VoxelDownsample(m.ScenePoints(frame), m.FineVoxel());
  const SpatialHash fine_hash = m.FineIndex(fine);
  const SceneView view{&frame, &fine, &fine_hash, m.Band(), Nearest(frame)};
  const Eigen::Isometry3f X = X_SO.cast<float>();
  if (!refine) return m.Verify(view, X, 0).det;
  Verified v = m.RefineAndVerify(view, X, 0);
  if (v.det.surface * v.det.outline < m.params.turn_test_confidence) {
    std::vector<Verified> tried;
    const Impl::Place place = m.PlaceOf(view, v.det.X_SO.cast<float>());
    for (const Eigen::Isometry3f& X0 : m.TurnStarts(view, place)) tried.push_back(m.Try(view, X0, place));
    (void)m.Contest(view, v, tried);
  }
  m.Polish(view, v.det, v.rendering);
  return v.det;
}

std::vector<Detection> PoseEstimator::Detect(const DepthFrame& frame, int top_k,
                                             const spec::StopCondition& stop,
                                             DetectStats* stats) const {
  const Impl& m = *impl_;
  CheckFrame(frame);
  if (top_k <= 0 || m.model.empty()) return {};
  const float diameter = static_cast<float>(m.diameter);
  const auto t_start = std::chrono::steady_clock::now();
  const auto ms = [&] { return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count(); };
  // Scene: oriented points, fine for ICP and verification, voxelised for voting.
  // Sampled about as densely as the finest use below needs (the ICP and verification cloud).
  const std::vector<OrientedPoint> raw = m.ScenePoints(frame);
  if (raw.size() < 10) return {};
  // The fine cloud and its index, on a second thread (when there are two) while this one
  // prepares the voting cloud and the outline (the future waits on every way out).
  std::vector<OrientedPoint> fine;
  std::optional<SpatialHash> fine_hash;
  std::future<void> fine_ready = std::async(ThreadCount() > 1 ? std::launch::async : std::launch::deferred, [&] {
    fine = VoxelDownsample(raw, m.FineVoxel());
    fine_hash.emplace(m.FineIndex(fine));
  });
  // Voting runs on the scene without its dominant plane, when one plane holds most of it (a
  // floor or table around few parts): coplanar pairs never vote, but every floor point would
  // still be paired with its neighbours. A large remaining scene (a full bin) then votes on
  // points sampled scene_sampling_factor coarser: the feature bins stay the model's, and a
  // true pose still gets hundreds of votes, at less than half the pairs.
  // The plane is found once, at the finer voting voxel.
  float vote_voxel = m.voxel;
  std::vector<OrientedPoint> scene = VoxelDownsample(raw, vote_voxel);
  const std::optional<OrientedPoint> plane = DominantPlane(scene, m.voxel);
  if (plane) scene = WithoutPlane(std::move(scene), *plane, m.voxel);
  if (scene.size() > 4000) {
    vote_voxel = static_cast<float>(m.params.scene_sampling_factor) * m.voxel;
    scene = VoxelDownsample(raw, vote_voxel);
    if (plane) scene = WithoutPlane(std::move(scene), *plane, m.voxel);
  }
  DetectStats local_stats;
  local_stats.scene_points = scene.size();
  if (scene.size() < 3) return {};
  // The outline, for surface-to-boundary votes, sampled like the voting cloud.
  std::vector<OrientedPoint> boundary;
  if (!m.edge_offsets.empty() && m.params.boundary_jump_ratio > 0) {
    boundary = SceneBoundary(frame, PixelStep(frame, m.FineVoxel()),
                             static_cast<float>(m.params.boundary_jump_ratio) * diameter, vote_voxel);
  }
  local_stats.boundary_points = boundary.size();
  const SpatialHash scene_hash(Positions(scene), diameter / 2);
  const SpatialHash boundary_hash(Positions(boundary), diameter / 2);
  fine_ready.get();
  const SceneView view{&frame, &fine, &*fine_hash, m.Band(), Nearest(frame)};
  local_stats.prepare_ms = ms();
  // A feature that more model pairs share than there are model points (two perpendicular faces
  // of a box, seen from anywhere on them) says little about where on the model a reference
  // lies, and its votes bury the rarer features' (on 30 obj_25 bins they would cast 47% of the
  // votes; skipping them took recall from 76% to 79%).
  const std::uint32_t common = m.params.common_feature_ratio > 0
                                   ? static_cast<std::uint32_t>(m.params.common_feature_ratio * static_cast<double>(m.model.size()))
                                   : std::numeric_limits<std::uint32_t>::max();
  // ---- Voting.
  std::vector<std::size_t> first_references;
  // Every n-th point votes, but at least ~300 do: a small scene needs all the votes it has.
  const std::size_t stride = std::clamp<std::size_t>(scene.size() / 300, 1,
                                                     static_cast<std::size_t>(m.params.reference_stride));
  for (std::size_t i = 0; i < scene.size(); i += stride) {
    first_references.push_back(i);
  }
  const auto& K = frame.K;
  // Every pass appends its refined detections and the pixels each explains.
  std::vector<Detection> all_detections;
  std::vector<Hypothesis> all_hypotheses;  // Of every pass, for the place search.
  std::vector<std::vector<std::int32_t>> all_explained;
  std::vector<Rendering> all_renderings;  // For the place search's contest and the polish.
  const auto add = [&](Verified&& v) {
    all_detections.push_back(v.det);
    all_explained.push_back(std::move(v.explained));
    all_renderings.push_back(std::move(v.rendering));
  };
  const auto run_pass = [&](const std::vector<std::size_t>& references, std::size_t to_refine) {
    const double t_pass = ms();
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
        const OrientedPoint& sr = scene[references[r]];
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
        scene_hash.ForEachWithin(sr.p, diameter, [&](int i) {
          const OrientedPoint& si = scene[static_cast<std::size_t>(i)];
          bool ok = false;
          const std::uint32_t key = m.Key(sr, si, ok);
          if (ok) cast(m.offsets, m.entries, key, si);
        });
        boundary_hash.ForEachWithin(sr.p, diameter, [&](int i) {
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
    // The workers took the references in whatever order they came: put the hypotheses back
    // in the references' order, so that ties (in the clustering, in the place search's looks)
    // fall the same way in every run.
    std::sort(hypotheses.begin(), hypotheses.end(),
              [](const Hypothesis& a, const Hypothesis& b) { return a.order < b.order; });
    local_stats.references += references.size();
    local_stats.hypotheses += hypotheses.size();
    all_hypotheses.insert(all_hypotheses.end(), hypotheses.begin(), hypotheses.end());
    local_stats.vote_ms += ms() - t_pass;
    const double t_refine = ms();
    // ---- Pose clustering (greedy, strongest first).
    std::sort(hypotheses.begin(), hypotheses.end(), [](const Hypothesis& a, const Hypothesis& b) {
      if (a.votes != b.votes) return a.votes > b.votes;
      if (a.X_SO.translation().x() != b.X_SO.translation().x()) return a.X_SO.translation().x() < b.X_SO.translation().x();
      return a.order < b.order;
    });
    struct Cluster {
      Eigen::Isometry3f X;
      int votes;
    };
    std::vector<Cluster> clusters;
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
    std::sort(clusters.begin(), clusters.end(), [](const Cluster& a, const Cluster& b) { return a.votes > b.votes; });
    // Votes rank clusters poorly in a full bin (a large face collects votes for every pose that
    // puts a model face on it). So the strongest clusters by votes get a quick look first: the
    // share of (every 16th, camera-facing) model points that land near the measured depth, less
    // those the sensor sees through; the refined ones are the best by that look.
    {
      const std::size_t looked = std::min(clusters.size(), to_refine * 6);
      clusters.resize(looked);
      const float tol = std::max(0.1f * diameter, 2.0f * m.voxel);
      std::vector<double> look(clusters.size(), 0.0);
      ParallelFor(clusters.size(), [&](std::size_t c) { look[c] = m.Look(frame, clusters[c].X, tol); });
      std::vector<std::size_t> by_look(clusters.size());
      std::iota(by_look.begin(), by_look.end(), 0);
      std::stable_sort(by_look.begin(), by_look.end(), [&](std::size_t a, std::size_t b) {
        return std::max(look[a], 0.0) * clusters[a].votes > std::max(look[b], 0.0) * clusters[b].votes;
      });
      std::vector<Cluster> sorted;
      for (std::size_t i : by_look) sorted.push_back(clusters[i]);
      clusters = std::move(sorted);
    }
    // The best clusters, but at most clusters_per_place of them at one place (within the NMS
    // radius): in a full bin the best few hundred clusters are mostly rotations of the same few
    // parts, and refining all of them finds the same parts again.
    {
      const float place = static_cast<float>(m.params.nms_ratio * m.diameter);
      std::vector<Cluster> chosen;
      for (const Cluster& c : clusters) {
        if (chosen.size() >= to_refine) break;
        const auto crowd = std::count_if(chosen.begin(), chosen.end(), [&](const Cluster& k) {
          return (k.X.translation() - c.X.translation()).norm() < place;
        });
        if (crowd < m.params.clusters_per_place) chosen.push_back(c);
      }
      clusters = std::move(chosen);
    }

    // ---- Refinement (point-to-plane ICP) and verification, per cluster.
    // Per cluster, the detection and the pixels (v * width + u) its rendering explains:
    // measured within the band.
    std::vector<Verified> refined(clusters.size());
    ParallelFor(clusters.size(), [&](std::size_t c) {
      refined[c] = m.RefineAndVerify(view, clusters[c].X, clusters[c].votes);
    }, [&] { return stop.ShouldStop(); });
    local_stats.clusters += clusters.size();
    local_stats.refine_ms += ms() - t_refine;
    for (Verified& v : refined) add(std::move(v));
  };
  // ---- Non-maximum suppression, best first: by instance position (the same part found twice,
  // whatever the rotation, so symmetric twins too), and by measured surface (a pixel shows one
  // surface, so a pose whose confirmed pixels are mostly a better detection's is that part
  // misplaced, or a phantom straddling parts).
  std::vector<Detection> kept;
  std::vector<std::size_t> kept_index;  // Of all_detections.
  std::vector<bool> claimed;
  std::vector<bool> found_claimed;  // The pixels of the detections from found_confidence up.
  std::size_t found = 0;
  const auto suppress = [&] {
    std::vector<std::size_t> order(all_detections.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      if (all_detections[a].confidence != all_detections[b].confidence) return all_detections[a].confidence > all_detections[b].confidence;
      return all_detections[a].votes > all_detections[b].votes;
    });
    kept.clear();
    kept_index.clear();
    claimed.assign(static_cast<std::size_t>(K.width) * K.height, false);
    found_claimed.assign(claimed.size(), false);
    found = 0;
    const double nms = m.params.nms_ratio * m.diameter;
    for (std::size_t i : order) {
      const Detection& d = all_detections[i];
      if (d.confidence <= 0) continue;
      const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const Detection& k) {
        return (k.X_SO.translation() - d.X_SO.translation()).norm() < nms;
      });
      if (duplicate) continue;
      const auto taken = std::count_if(all_explained[i].begin(), all_explained[i].end(),
                                       [&](std::int32_t px) { return claimed[static_cast<std::size_t>(px)]; });
      if (static_cast<double>(taken) > m.params.max_shared_surface * static_cast<double>(all_explained[i].size())) continue;
      for (std::int32_t px : all_explained[i]) claimed[static_cast<std::size_t>(px)] = true;
      // Found: a part is there (surface x outline; the twin test's doubt is about which way
      // round it lies, not whether it is there).
      if (d.surface * d.outline >= m.params.found_confidence) {
        ++found;
        for (std::int32_t px : all_explained[i]) found_claimed[static_cast<std::size_t>(px)] = true;
      }
      kept.push_back(d);
      kept_index.push_back(i);
      if (static_cast<int>(kept.size()) >= top_k) break;
    }
  };
  // More results asked, more clusters refined: each found part costs about two (one lost to a
  // wrong pose at the same place).
  run_pass(first_references, static_cast<std::size_t>(std::max(m.params.clusters_to_refine, m.params.clusters_per_result * top_k)));
  suppress();
  // Fewer parts than asked for found (from found_confidence up): a second pass votes from the
  // scene points that no such detection explains, five times as densely, and refines for the
  // parts still missing. In a full bin the first pass's references are spread over every part;
  // the second puts them where parts were missed.
  for (int pass = 1; pass <= m.params.extra_passes && !stop.ShouldStop(); ++pass) {
    const std::size_t missing = static_cast<std::size_t>(top_k) - std::min(found, static_cast<std::size_t>(top_k));
    if (missing == 0) break;
    std::vector<std::size_t> unexplained;
    for (std::size_t i = 0; i < scene.size(); ++i) {
      const Eigen::Vector2d uv = K.Project(scene[i].p.cast<double>());
      const long u = std::lround(uv.x()), v = std::lround(uv.y());
      if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
      if (!found_claimed[static_cast<std::size_t>(v) * K.width + static_cast<std::size_t>(u)]) unexplained.push_back(i);
    }
    const std::size_t dense = std::max<std::size_t>(1, stride / 5);
    std::vector<std::size_t> again;
    // Each pass starts at another offset, so that it does not repeat the last one's points.
    for (std::size_t k = static_cast<std::size_t>(pass - 1) % dense; k < unexplained.size(); k += dense) again.push_back(unexplained[k]);
    if (again.size() < 10) break;
    run_pass(again, std::max<std::size_t>(20, static_cast<std::size_t>(m.params.clusters_per_result) * missing));
    suppress();
  }
  // ---- Face starts. A box-like part standing on end shows the camera one planar face: its
  // pairs never vote (Key), and its outline, a rectangle, votes as much for a lying part's face.
  // On 30 obj_25 development bins (seed 6025), every part asked, 27 of the 61 parts missed stood
  // on end (their long axis within 25 degrees of the line of sight): of the 90 that did, 27
  // were missed; of the other 409, 34. So while fewer parts than asked are found, every planar
  // region of the scene that no near-certain detection (from turn_test_confidence) mostly
  // explains gets the model laid onto it by each face of its size (FaceStarts). Each start
  // takes four ICP steps and the quick look at the band; the two best of each region, and at
  // most face_starts_per_result per part asked, best first, are refined and verified as new
  // detections, and the suppression runs again.
  const std::size_t still_missing = static_cast<std::size_t>(top_k) - std::min(found, static_cast<std::size_t>(top_k));
  if (m.params.face_starts_per_result > 0 && still_missing > 0 && !m.faces.empty() && !stop.ShouldStop()) {
    std::vector<bool> sure(static_cast<std::size_t>(K.width) * K.height, false);
    for (std::size_t k = 0; k < kept.size(); ++k) {
      if (kept[k].surface * kept[k].outline < m.params.turn_test_confidence) continue;
      for (std::int32_t px : all_explained[kept_index[k]]) sure[static_cast<std::size_t>(px)] = true;
    }
    // Normals at the voting voxel: the fine cloud's, a pixel or two apart, are too noisy to grow
    // planes over.
    const int step = PixelStep(frame, m.voxel);
    const std::vector<OrientedPoint> coarse = SceneFromDepth(frame, 0.25f * m.voxel + 0.002f, step);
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
      return m.FaceStarts(FitRegion(points, n.normalized()));
    };
    constexpr std::size_t kLeast = 10;
    for (const CoplanarGroup& group : PlanarRegions(coarse, K, step, view.band, kLeast)) {
      // Merged and as grown: merging mends a face that growing split, but can also join a face
      // to a neighbour's coplanar one (d6025 scene 20 part 29: 39.4 x 37.6 mm, which fits
      // another face of obj_25 instead; as grown, 37.0 x 31.9, the end face it is). Each is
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
    ParallelFor(face_starts.size(), [&](std::size_t k) {
      face_starts[k].X = m.Icp(view, face_starts[k].X, 4);
      face_starts[k].look = m.Look(frame, face_starts[k].X, view.band);
    }, [&] { return stop.ShouldStop(); });
    std::stable_sort(face_starts.begin(), face_starts.end(),
                     [](const FaceStart& a, const FaceStart& b) { return a.look > b.look; });
    std::vector<int> per_region(regions, 0);
    std::vector<Eigen::Isometry3f> chosen;
    const std::size_t most =
        static_cast<std::size_t>(m.params.face_starts_per_result) * static_cast<std::size_t>(top_k);
    for (const FaceStart& f : face_starts) {
      if (chosen.size() >= most) break;
      if (per_region[f.region]++ < 2) chosen.push_back(f.X);
    }
    std::vector<Verified> refined(chosen.size());
    ParallelFor(chosen.size(), [&](std::size_t k) { refined[k] = m.RefineAndVerify(view, chosen[k], 0); }, [&] { return stop.ShouldStop(); });
    for (Verified& v : refined) add(std::move(v));
    local_stats.face_starts = chosen.size();
    if (!chosen.empty()) suppress();
  }
  // ---- The place search. A part can be kept at the right place in a wrong pose that explains
  // nearly as much as the right one: a box-like part in a wrong turn of its box (on 30 obj_25
  // bins, most misses were such), or a pose whose cluster took in the right hypotheses and kept
  // its own (the greedy clustering joins poses 30 degrees apart). Each kept detection that is
  // not near certain is tried, refined, in every turn of the box (each moved to where the
  // turned model overlays the model, where a detection of the wrong turn converged) and from
  // the place_candidates hypotheses at its place that look best (Look, to 0.05 x diameter),
  // one per cluster; Contest decides among them by the pixels where they differ. Then the
  // suppression runs again: another pose explains other pixels.
  if (m.params.turn_test_confidence > 0 && !stop.ShouldStop()) {
    const double place = m.params.nms_ratio * m.diameter;
    const float t_thr = static_cast<float>(m.params.cluster_translation_ratio * m.diameter);
    const double r_thr = m.params.cluster_rotation_deg * M_PI / 180.0;
    const float tol = m.PlaceTolerance(view);
    struct Start {
      std::size_t place;  // Of `searched`.
      Eigen::Isometry3f X;
    };
    std::vector<Start> starts;
    std::vector<std::size_t> searched;
    std::vector<Impl::Place> places;  // Of `searched`.
    for (std::size_t i : kept_index) {
      const Detection& d = all_detections[i];
      if (!(d.surface * d.outline < m.params.turn_test_confidence)) continue;
      searched.push_back(i);
      const Eigen::Isometry3f X = d.X_SO.cast<float>();
      places.push_back(m.PlaceOf(view, X));
      for (const Eigen::Isometry3f& X0 : m.TurnStarts(view, places.back())) starts.push_back({searched.size() - 1, X0});
      if (m.params.place_candidates == 0) continue;
      std::vector<std::pair<double, std::size_t>> at_place;  // (look, hypothesis)
      for (std::size_t h = 0; h < all_hypotheses.size(); ++h) {
        if ((all_hypotheses[h].X_SO.translation() - X.translation()).norm() < place) at_place.push_back({0.0, h});
      }
      for (auto& [look, h] : at_place) look = m.Look(frame, all_hypotheses[h].X_SO, tol);
      std::stable_sort(at_place.begin(), at_place.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      std::vector<Eigen::Isometry3f> chosen{X};  // The kept pose's cluster is refined already.
      for (const auto& [look, h] : at_place) {
        // Best first: once one is not Promising, none after it is.
        if (static_cast<int>(chosen.size()) > m.params.place_candidates || !Impl::Promising(look, places.back())) break;
        const Eigen::Isometry3f& Y = all_hypotheses[h].X_SO;
        const bool seen = std::any_of(chosen.begin(), chosen.end(),
                                      [&](const Eigen::Isometry3f& C) { return SamePose(C, Y, t_thr, r_thr); });
        if (seen) continue;
        chosen.push_back(Y);
        starts.push_back({searched.size() - 1, Y});
      }
    }
    std::vector<Verified> tried(starts.size());
    ParallelFor(starts.size(), [&](std::size_t t) { tried[t] = m.Try(view, starts[t].X, places[starts[t].place]); }, [&] { return stop.ShouldStop(); });
    std::size_t changed = 0;
    std::vector<Eigen::Isometry3f> losers;  // The poses Contest replaced...
    std::vector<std::size_t> replaced;      // ...at these detections.
    if (!stop.ShouldStop()) {
      std::size_t t = 0;
      for (std::size_t k = 0; k < searched.size(); ++k) {
        const std::size_t i = searched[k];
        std::vector<Verified> here;
        for (; t < starts.size() && starts[t].place == k; ++t) here.push_back(std::move(tried[t]));
        Verified v{all_detections[i], std::move(all_explained[i]), std::move(all_renderings[i])};
        const Eigen::Isometry3f lost = all_detections[i].X_SO.cast<float>();
        if (m.Contest(view, v, here)) {
          ++changed;
          losers.push_back(lost);
          replaced.push_back(i);
        }
        all_detections[i] = v.det;
        all_explained[i] = std::move(v.explained);
        all_renderings[i] = std::move(v.rendering);
      }
    }
    // A pose that lost the contest at its place loses it wherever else it was found: another
    // cluster refined to the same pose (within the clustering's thresholds) would otherwise
    // outrank the winner at the next suppression and push it out as a duplicate.
    for (std::size_t j = 0; j < all_detections.size(); ++j) {
      if (std::find(replaced.begin(), replaced.end(), j) != replaced.end()) continue;
      Detection& d = all_detections[j];
      const Eigen::Isometry3f X = d.X_SO.cast<float>();
      const bool lost_already = std::any_of(losers.begin(), losers.end(),
                                            [&](const Eigen::Isometry3f& L) { return SamePose(X, L, t_thr, r_thr); });
      if (lost_already) d.confidence = 0;
    }
    local_stats.turn_tests = searched.size();
    local_stats.turned = changed;
    if (changed > 0) suppress();
  }
  // The reported poses, aligned to the measured outline.
  if (m.params.outline_iterations > 0 && !stop.ShouldStop()) {
    ParallelFor(kept.size(), [&](std::size_t k) { m.Polish(view, kept[k], all_renderings[kept_index[k]]); }, [&] { return stop.ShouldStop(); });
    // Aligned, a detection is confirmed at least as well as before, perhaps better than one
    // ranked above it: best first again.
    std::stable_sort(kept.begin(), kept.end(),
                     [](const Detection& a, const Detection& b) { return a.confidence > b.confidence; });
  }
  if (stats != nullptr) *stats = local_stats;
  return kept;
}

}  // namespace binpick::perception

