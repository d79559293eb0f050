// Graspability on depth maps (issue 5), on rendered VGA bins of 30 T-LESS parts (sensor
// artefacts on, seeds of this file only):
// - BM_GraspabilityMap/<part>: the parallel-gripper map at 16 orientations (Domae et al. 2014,
//   each template window's minimum by one erosion per orientation), against
//   BM_GraspabilityMap_Baseline/<part>: the same map the straightforward way, Domae's binarised
//   layers each convolved with each template (cv::filter2D). The two maps are equal (tested).
// - BM_GraspabilitySuction/<part>: the suction map (bin interior as the region).
// - BM_GraspabilityMapBin/<part>: the parallel map with the bin's interior as the region of
//   interest (its floor projected into the image): candidates from the pile, not the rim.
// - BM_GraspabilityCheck/<part>: the model-based check of the ten most visible parts per frame (their
//   true poses standing in for detections; the part's generated grasps, 200; the bin as a known
//   obstacle), the scene index built per frame, against
//   BM_GraspabilityCheck_Baseline/<part>: the same check testing every scene point against every box.
// Counters: candidates per frame (maps), grasps kept per part and parts with a grasp (checks),
// frames with a grasp and top1_success (the frame's best grasp judged on the true meshes by
// evaluation::GraspEvaluator), the median ms per frame.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>

#include "binpick/datasets/generate.h"
#include "binpick/evaluation/grasp_evaluation.h"
#include "binpick/datasets/scenes.h"
#include "binpick/grasp/grasp_check.h"
#include "binpick/grasp/graspability.h"

namespace {

using namespace binpick;

constexpr int kScenes = 3;
const char* const kParts[] = {"obj_04", "obj_19", "obj_25"};

struct Frame {
  datasets::BopImage image;
  grasp::GraspabilityParams bin;  // Defaults, with the bin's interior as the region.
  std::vector<datasets::SceneObject> objects;  // True meshes in the world frame (parts first).
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
};

const std::vector<Frame>& Frames(int part) {
  static std::map<int, std::vector<Frame>> cache;
  auto it = cache.find(part);
  if (it != cache.end()) return it->second;
  datasets::GenerateOptions options;
  options.part_path = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/" + kParts[part] + ".stl";
  options.camera = "vga";
  options.seed = 515100 + static_cast<std::uint64_t>(part);
  const geometry::TriangleMesh mesh = geometry::LoadMesh(options.part_path, options.unit);
  const datasets::PartCollisionModel model = datasets::MakeCollisionModel(mesh);
  const Eigen::AlignedBox3d inner = datasets::BinSpec::ForParts(mesh, options.parts_per_scene).Inner();
  std::vector<Frame> frames;
  for (int s = 0; s < kScenes; ++s) {
    const datasets::SyntheticScene scene = datasets::MakeScene(mesh, model, options, s);
    Frame f{scene.image, {}, scene.objects, scene.camera.X_WS};
    // The bin floor's corners in the image, four pixels in: the pile lies over it, the walls' inner
    // faces (high, near the rim) around it.
    Eigen::AlignedBox2d roi;
    for (double x : {inner.min().x(), inner.max().x()}) {
      for (double y : {inner.min().y(), inner.max().y()}) {
        const Eigen::Vector3d p_S = scene.camera.X_WS.inverse() * Eigen::Vector3d(x, y, inner.min().z());
        roi.extend(scene.camera.K.Project(p_S));
      }
    }
    f.bin.roi_u0 = std::max(0, static_cast<int>(roi.min().x()) + 4);
    f.bin.roi_v0 = std::max(0, static_cast<int>(roi.min().y()) + 4);
    f.bin.roi_u1 = std::min(scene.camera.K.width, static_cast<int>(roi.max().x()) - 4);
    f.bin.roi_v1 = std::min(scene.camera.K.height, static_cast<int>(roi.max().y()) - 4);
    frames.push_back(std::move(f));
  }
  return cache.emplace(part, std::move(frames)).first->second;
}

template <class Fn>
void Run(benchmark::State& state, Fn&& evaluate) {
  const auto& frames = Frames(static_cast<int>(state.range(0)));
  std::vector<double> ms;
  std::size_t candidates = 0;
  for (auto _ : state) {
    for (const Frame& f : frames) {
      const auto t0 = std::chrono::steady_clock::now();
      const grasp::GraspabilityMap map = evaluate(f);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      candidates += map.candidates.size();
      benchmark::DoNotOptimize(map.score.data());
    }
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["candidates"] = static_cast<double>(candidates) / static_cast<double>(ms.size());
}

void BM_GraspabilityMap(benchmark::State& state) {
  Run(state, [](const Frame& f) { return grasp::EvaluateGraspability(f.image.depth, f.image.K, grasp::ParallelGripper{}); });
}
void BM_GraspabilityMapBin(benchmark::State& state) {
  Run(state, [](const Frame& f) { return grasp::EvaluateGraspability(f.image.depth, f.image.K, grasp::ParallelGripper{}, f.bin); });
}
void BM_GraspabilityMap_Baseline(benchmark::State& state) {
  Run(state, [](const Frame& f) {
    return grasp::EvaluateGraspabilityBaseline(f.image.depth, f.image.K, grasp::ParallelGripper{});
  });
}
void BM_GraspabilitySuction(benchmark::State& state) {
  Run(state, [](const Frame& f) { return grasp::EvaluateGraspability(f.image.depth, f.image.K, grasp::SuctionGripper{}, f.bin); });
}

struct CheckData {
  geometry::TriangleMesh mesh;
  std::vector<grasp::RegisteredGrasp> grasps;
  std::optional<grasp::PartSurface> surface;
};

const CheckData& Checks(int part) {
  static std::map<int, CheckData> cache;
  auto it = cache.find(part);
  if (it != cache.end()) return it->second;
  CheckData d;
  d.mesh = geometry::LoadMesh(std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/" + kParts[part] + ".stl",
                              geometry::LengthUnit::kMillimetre);
  d.grasps = grasp::GenerateGrasps(d.mesh, grasp::ParallelGripper{});
  d.surface.emplace(d.mesh, grasp::GraspCheckParams{}.own_surface_m);
  return cache.emplace(part, std::move(d)).first->second;
}

template <bool kBaseline>
void CheckTop10(benchmark::State& state) {
  const int part = static_cast<int>(state.range(0));
  const auto& frames = Frames(part);
  const CheckData& data = Checks(part);
  std::vector<double> ms;
  double with_grasp = 0, parts = 0, frames_with_grasp = 0, top1_held = 0;
  for (auto _ : state) {
    for (const Frame& f : frames) {
      // The ten most visible parts.
      std::vector<std::size_t> order(f.image.gt.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return f.image.gt_info[a].visib_fract > f.image.gt_info[b].visib_fract;
      });
      order.resize(std::min<std::size_t>(10, order.size()));
      const auto t0 = std::chrono::steady_clock::now();
      // As work detection builds it: from the depth image (thinned, and knowing what is unseen).
      grasp::GraspCheckParams params;
      params.max_grasps = 1;  // As work detection asks: each part's best grasp.
      grasp::GraspChecker checker(f.image.depth, f.image.K, Eigen::Vector3d::UnitZ(), params);
      // The bin from the cell (its true mesh: a cell file knows its bins).
      for (const auto& o : f.objects) {
        if (o.label < 0) checker.AddObstacle(*o.mesh, f.X_WS.inverse() * o.X_WO);
      }
      grasp::CheckedGrasp best;
      std::size_t best_part = 0;
      for (std::size_t i : order) {
        const grasp::PartSurface* surface = &*data.surface;
        const auto checked = kBaseline ? checker.CheckBaseline(data.mesh, f.image.gt[i].X_CO, 1.0, data.grasps, grasp::ParallelGripper{}, surface)
                                       : checker.Check(data.mesh, f.image.gt[i].X_CO, 1.0, data.grasps, grasp::ParallelGripper{}, surface);
        with_grasp += checked.empty() ? 0 : 1;
        parts += 1;
        if (!checked.empty() && checked.front().graspability > best.graspability) {
          best = checked.front();
          best_part = i;
        }
      }
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      // The frame's best grasp, judged on the true meshes (part i of the GT is object i).
      if (best.graspability > 0) {
        frames_with_grasp += 1;
        const evaluation::GraspEvaluator truth(f.objects);
        top1_held += truth.Parallel(best_part, f.X_WS * best.X_SG, best.opening_m, {}).success ? 1 : 0;
      }
    }
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["parts_with_grasp"] = with_grasp / parts;
  state.counters["frames_with_grasp"] = frames_with_grasp / static_cast<double>(ms.size());
  state.counters["top1_success"] = frames_with_grasp > 0 ? top1_held / frames_with_grasp : 0.0;
}

void BM_GraspabilityCheck(benchmark::State& state) { CheckTop10<false>(state); }
void BM_GraspabilityCheck_Baseline(benchmark::State& state) { CheckTop10<true>(state); }

BENCHMARK(BM_GraspabilityMap)->DenseRange(0, 2)->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GraspabilityMap_Baseline)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GraspabilityMapBin)->DenseRange(0, 2)->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GraspabilitySuction)->DenseRange(0, 2)->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK(BM_GraspabilityCheck)->DenseRange(0, 2)->Iterations(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GraspabilityCheck_Baseline)->DenseRange(0, 2)->Iterations(1)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
