// Work detection (issue 4) beside its peer, on the same rendered bins of 30 T-LESS parts
// (1280x1024 camera, sensor artefacts on, seeds of this file only):
// - BM_DetectPile/<part>: binpick's PoseEstimator, as many estimates per image as there are
//   parts (BOP's rule), against
//   BM_DetectPile_Baseline/<part>: OpenCV contrib's cv::ppf_match_3d::PPF3DDetector (Drost et
//   al. 2010, as Debian's libopencv-contrib-dev ships it) at the best of the settings below,
//   refined by its own ICP, on the same frames turned into the cloud with normals it takes.
// - BM_DetectTop10/<part>: binpick with the ten best per frame (the speed goal's setting).
// - BM_PeerPpfSettings/<setting>: the peer's settings on obj_19, to find its best.
// - BM_PoseModelBuild/<part> vs BM_PoseModelBuild_Baseline/<part>: model preprocessing.
// Quality is in user counters: top1 and top5 (pick grade: MSSD < 3 mm), recall (instances at
// least 50% visible, MSSD < 0.1 diameter), ar (mean of BOP's MSSD and MSPD average recall),
// median_ms per frame. Each benchmark runs once (Iterations(1)): one pass over the frames is
// the measurement.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>

#include <opencv2/core.hpp>
#include <opencv2/surface_matching.hpp>

#include "binpick/evaluation/evaluation.h"
#include "binpick/datasets/generate.h"
#include "binpick/perception/pose_estimation.h"
#include "binpick/perception/symmetry.h"

namespace {

using namespace binpick;

constexpr int kScenes = 4;
const char* const kParts[] = {"obj_04", "obj_19", "obj_25"};

struct PartData {
  geometry::TriangleMesh mesh;
  datasets::BopModelInfo info;
  std::vector<datasets::BopImage> images;
};

const PartData& Data(int part) {
  static std::map<int, PartData> cache;
  auto it = cache.find(part);
  if (it != cache.end()) return it->second;
  PartData d;
  datasets::GenerateOptions options;
  options.part_path = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/" + kParts[part] + ".stl";
  options.seed = 424200 + static_cast<std::uint64_t>(part);
  d.mesh = geometry::LoadMesh(options.part_path, options.unit);
  d.info = datasets::ModelInfoOf(d.mesh, 1);
  const perception::SymmetryReport sym = perception::DetectSymmetries(d.mesh);
  d.info.symmetries_discrete = sym.discrete;
  for (const auto& c : sym.continuous) d.info.symmetries_continuous.push_back({c.axis, c.offset_m});
  const datasets::PartCollisionModel model = datasets::MakeCollisionModel(d.mesh);
  for (int s = 0; s < kScenes; ++s) d.images.push_back(datasets::MakeScene(d.mesh, model, options, s).image);
  return cache.emplace(part, std::move(d)).first->second;
}

int Instances(const datasets::BopImage& image) { return static_cast<int>(image.gt.size()); }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

void Report(benchmark::State& state, const evaluation::EvaluationSummary& s, const std::vector<double>& ms) {
  state.counters["top1"] = s.top1();
  state.counters["top5"] = s.top5();
  state.counters["recall"] = s.recall();
  state.counters["ar"] = s.ar();
  state.counters["median_ms"] = Median(ms);
  state.counters["frames"] = static_cast<double>(ms.size());
}

const perception::PoseEstimator& Ours(int part) {
  static std::map<int, std::unique_ptr<perception::PoseEstimator>> cache;
  auto& e = cache[part];
  if (!e) e = std::make_unique<perception::PoseEstimator>(Data(part).mesh);
  return *e;
}

void RunOurs(benchmark::State& state, int part, int top) {
  const PartData& d = Data(part);
  const perception::PoseEstimator& estimator = Ours(part);
  evaluation::PoseEvaluator evaluator(d.mesh, d.info);
  std::vector<double> ms;
  for (auto _ : state) {
    for (const auto& image : d.images) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto detections = estimator.Detect({image.depth, image.K, {}, Eigen::Isometry3d::Identity(), image.p_CProjector},
                                               top > 0 ? top : Instances(image));
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      std::vector<evaluation::PoseEstimate> estimates;
      for (const auto& det : detections) estimates.push_back({det.confidence, det.X_SO});
      evaluator.AddImage(image, estimates);
    }
  }
  Report(state, evaluator.Summary(), ms);
}

void BM_DetectPile(benchmark::State& state) { RunOurs(state, static_cast<int>(state.range(0)), 0); }
void BM_DetectTop10(benchmark::State& state) { RunOurs(state, static_cast<int>(state.range(0)), 10); }

// ---- The peer.

struct PeerSetting {
  double model_step;   // relativeSamplingStep: model sampling, x the model's diameter
  double scene_ratio;  // relativeSceneSampleStep: share of the sampled scene points that vote
  // relativeSceneDistance: scene sampling. OpenCV's match() quantises the scene on a grid of
  // 1 / this cells per axis of the SCENE's bounding box (not the model's diameter, whatever its
  // documentation says): 0.03 of a 0.6 m bin is an 18 mm cell. Finer grids cost minutes per
  // frame (0.012: 60 s, 0.0075: 300 s on a two-part frame), so the sweep stays at 0.03.
  double scene_step;
  int icp_iterations;  // Its own ICP on the kept poses; 0: none.
};
// Setting 0 is OpenCV's default; the others spend time on recall.
const PeerSetting kPeerSettings[] = {
    {0.05, 1.0 / 5, 0.03, 0},
    {0.05, 1.0 / 5, 0.03, 100},
    {0.05, 1.0 / 2, 0.03, 100},
    {0.025, 1.0 / 5, 0.03, 100},
};
constexpr int kBestPeerSetting = 0;  // Best of BM_PeerPpfSettings: recall 0 at every setting, highest AR (docs/benchmarks.md).

cv::Mat ModelCloud(const geometry::TriangleMesh& mesh) {
  const geometry::PointCloud samples = geometry::SampleSurface(mesh, 2000, 3);
  cv::Mat model(static_cast<int>(samples.size()), 6, CV_32F);
  for (int i = 0; i < model.rows; ++i) {
    for (int k = 0; k < 3; ++k) {
      model.at<float>(i, k) = samples.points[static_cast<std::size_t>(i)][k];
      model.at<float>(i, 3 + k) = samples.normals[static_cast<std::size_t>(i)][k];
    }
  }
  return model;
}

// The frame as the peer takes it: every 2nd pixel's point with a central-difference normal
// facing the camera (the same normals binpick computes), depth edges left out.
cv::Mat SceneCloud(const datasets::BopImage& image) {
  constexpr int step = 2;
  const auto& d = image.depth;
  const auto& K = image.K;
  std::vector<float> rows;
  const auto P = [&](int u, int v) -> Eigen::Vector3f { return K.Unproject(u, v, d.at(u, v)).cast<float>(); };
  for (int v = step; v + step < d.height; v += step) {
    for (int u = step; u + step < d.width; u += step) {
      const float z = d.at(u, v);
      bool ok = z > 0;
      for (const float n : {d.at(u - step, v), d.at(u + step, v), d.at(u, v - step), d.at(u, v + step)}) {
        ok = ok && n > 0 && std::abs(n - z) < 0.005f;
      }
      if (!ok) continue;
      const Eigen::Vector3f p = P(u, v);
      Eigen::Vector3f n = (P(u + step, v) - P(u - step, v)).cross(P(u, v + step) - P(u, v - step)).normalized();
      if (n.dot(p) > 0) n = -n;
      rows.insert(rows.end(), {p.x(), p.y(), p.z(), n.x(), n.y(), n.z()});
    }
  }
  return cv::Mat(static_cast<int>(rows.size() / 6), 6, CV_32F, rows.data()).clone();
}

struct Peer {
  cv::Mat model;
  std::unique_ptr<cv::ppf_match_3d::PPF3DDetector> detector;
  double train_s = 0;
};

const Peer& TrainedPeer(int part, int setting) {
  static std::map<std::pair<int, int>, Peer> cache;
  auto it = cache.find({part, setting});
  if (it != cache.end()) return it->second;
  Peer peer;
  peer.model = ModelCloud(Data(part).mesh);
  const PeerSetting& s = kPeerSettings[setting];
  const auto t0 = std::chrono::steady_clock::now();
  peer.detector = std::make_unique<cv::ppf_match_3d::PPF3DDetector>(s.model_step, 0.05);
  peer.detector->trainModel(peer.model);
  peer.train_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return cache.emplace(std::pair{part, setting}, std::move(peer)).first->second;
}

void RunPeer(benchmark::State& state, int part, int setting) {
  const PartData& d = Data(part);
  const Peer& peer = TrainedPeer(part, setting);
  const PeerSetting& s = kPeerSettings[setting];
  evaluation::PoseEvaluator evaluator(d.mesh, d.info);
  std::vector<double> ms;
  for (auto _ : state) {
    for (const auto& image : d.images) {
      const auto t0 = std::chrono::steady_clock::now();
      const cv::Mat scene = SceneCloud(image);
      std::vector<cv::ppf_match_3d::Pose3DPtr> results;
      peer.detector->match(scene, results, s.scene_ratio, s.scene_step);
      // Results come best (most votes) first.
      results.resize(std::min(results.size(), static_cast<std::size_t>(Instances(image))));
      if (s.icp_iterations > 0 && !results.empty()) {
        cv::ppf_match_3d::ICP icp(s.icp_iterations, 0.005f, 2.5f, 8);
        icp.registerModelToScene(peer.model, scene, results);
      }
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      std::vector<evaluation::PoseEstimate> estimates;
      for (const auto& r : results) {
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 4; ++b) X.matrix()(a, b) = r->pose(a, b);
        }
        estimates.push_back({static_cast<double>(r->numVotes), X});
      }
      evaluator.AddImage(image, estimates);
    }
  }
  Report(state, evaluator.Summary(), ms);
  state.counters["train_s"] = peer.train_s;
}

void BM_DetectPile_Baseline(benchmark::State& state) {
  RunPeer(state, static_cast<int>(state.range(0)), kBestPeerSetting);
}
void BM_PeerPpfSettings(benchmark::State& state) { RunPeer(state, 1, static_cast<int>(state.range(0))); }

void BM_PoseModelBuild(benchmark::State& state) {
  const PartData& d = Data(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(perception::PoseEstimator(d.mesh).table_entries());
}
void BM_PoseModelBuild_Baseline(benchmark::State& state) {
  const cv::Mat model = ModelCloud(Data(static_cast<int>(state.range(0))).mesh);
  for (auto _ : state) {
    cv::ppf_match_3d::PPF3DDetector detector(kPeerSettings[kBestPeerSetting].model_step, 0.05);
    detector.trainModel(model);
  }
}

BENCHMARK(BM_DetectPile)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectPile_Baseline)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectTop10)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PeerPpfSettings)->DenseRange(0, 3)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoseModelBuild)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoseModelBuild_Baseline)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
