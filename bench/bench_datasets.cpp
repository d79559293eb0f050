// The synthetic cell's costs (issue 3), each beside its baseline in the same process:
// - BM_RenderFrame/shadow/normals: one 1280x1024 frame (depth and labels) of a settled bin of
//   30 T-LESS parts with the sensor artefacts (shadow 0: without the projector shadow, 1: with
//   it; normals 1: also the per-pixel normal image), against
//   BM_RenderFrame_Baseline: the same rays through bare rtcIntersect16 packets and nothing else.
// - BM_SceneBuild: building the sensor's BVH for that scene, against bare Embree (new scene,
//   copy the same triangles, commit).
// - BM_SettlePile: settling a 30-part pile on the HACD decomposition, against the same pile on
//   a single convex hull per part (Bullet's plain convex shape: no interlocking).
#include <benchmark/benchmark.h>

#include <embree3/rtcore.h>

#include "binpick/datasets/generate.h"
#include "binpick/datasets/scenes.h"

namespace {

using namespace binpick;
using namespace binpick::datasets;

const std::string kPart = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_04.stl";

struct BinScene {
  geometry::TriangleMesh part;
  PartCollisionModel model;
  std::vector<SceneObject> objects;
  Camera camera;
};

const BinScene& Scene() {
  static const BinScene scene = [] {
    BinScene s;
    s.part = geometry::LoadMesh(kPart, geometry::LengthUnit::kMillimetre);
    s.model = MakeCollisionModel(s.part);
    const BinSpec bin = BinSpec::ForParts(s.part, 30);
    PileOptions options;
    options.seed = 1;
    const PileResult pile = SettlePile(s.part, s.model, bin, options);
    auto mesh = std::make_shared<geometry::TriangleMesh>(s.part);
    for (std::size_t i = 0; i < pile.X_WO.size(); ++i) {
      s.objects.push_back({mesh, pile.X_WO[i], static_cast<std::int32_t>(i)});
    }
    for (const auto& o : BinObjects(bin)) s.objects.push_back(o);
    s.camera = CameraAbove(CameraPreset("industrial_sxga"), 1.0);
    return s;
  }();
  return scene;
}

void SetRays(benchmark::State& state) {
  const auto& K = Scene().camera.K;
  const double rays = static_cast<double>(K.width) * K.height;
  state.counters["Mrays_per_s"] =
      benchmark::Counter(rays * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_RenderFrame(benchmark::State& state) {
  const DepthSensor sensor(Scene().objects);
  SensorArtefacts artefacts = SensorArtefacts::Typical(3);
  artefacts.projector_shadow = state.range(0) != 0;
  // One frame buffer reused frame after frame, as the baseline reuses its depth buffer.
  SensorFrame frame;
  for (auto _ : state) {
    sensor.Render(Scene().camera, artefacts, frame, RenderOutputs{state.range(1) != 0, true});
    benchmark::DoNotOptimize(frame.depth.depth.data());
  }
  SetRays(state);
  state.counters["valid_px"] = static_cast<double>(frame.depth.CountValid());
}

void BM_RenderFrame_Baseline(benchmark::State& state) {
  const DepthSensor sensor(Scene().objects);
  std::vector<float> depth;
  for (auto _ : state) {
    sensor.TraceBare(Scene().camera, depth);
    benchmark::DoNotOptimize(depth.data());
  }
  SetRays(state);
}

void BM_SceneBuild(benchmark::State& state) {
  for (auto _ : state) {
    DepthSensor sensor(Scene().objects);
    benchmark::DoNotOptimize(&sensor);
  }
}

void BM_SceneBuild_Baseline(benchmark::State& state) {
  RTCDevice device = rtcNewDevice(nullptr);
  for (auto _ : state) {
    RTCScene scene = rtcNewScene(device);
    for (std::size_t i = 0; i < Scene().objects.size(); ++i) {
      const auto& o = Scene().objects[i];
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                            3 * sizeof(float), o.mesh->vertices.size()));
      for (std::size_t k = 0; k < o.mesh->vertices.size(); ++k) {
        const Eigen::Vector3d p = o.X_WO * o.mesh->vertices[k];
        v[3 * k] = static_cast<float>(p.x());
        v[3 * k + 1] = static_cast<float>(p.y());
        v[3 * k + 2] = static_cast<float>(p.z());
      }
      auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), o.mesh->triangles.size()));
      for (std::size_t t = 0; t < o.mesh->triangles.size(); ++t) {
        for (int c = 0; c < 3; ++c) idx[3 * t + c] = static_cast<unsigned>(o.mesh->triangles[t][c]);
      }
      rtcCommitGeometry(g);
      rtcAttachGeometry(scene, g);
      rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene);
    rtcReleaseScene(scene);
  }
  rtcReleaseDevice(device);
}

void Settle(benchmark::State& state, const PartCollisionModel& model) {
  const auto& s = Scene();
  const BinSpec bin = BinSpec::ForParts(s.part, 30);
  int at_rest = 0, runs = 0;
  double layers = 0;
  std::uint64_t seed = 100;
  for (auto _ : state) {
    PileOptions options;
    options.seed = seed++;
    const PileResult pile = SettlePile(s.part, model, bin, options);
    at_rest += pile.at_rest;
    layers += MeanLayerCount(s.part, pile.X_WO);
    ++runs;
  }
  state.counters["at_rest_rate"] = static_cast<double>(at_rest) / runs;
  state.counters["mean_layers"] = layers / runs;
}

void BM_SettlePile(benchmark::State& state) { Settle(state, Scene().model); }

void BM_SettlePile_Baseline(benchmark::State& state) {
  PartCollisionModel hull = Scene().model;
  hull.hulls = {Scene().part.vertices};
  Settle(state, hull);
}

// Args: {projector shadow, normals}. Depth and labels are always produced.
BENCHMARK(BM_RenderFrame)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderFrame_Baseline)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SceneBuild)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SceneBuild_Baseline)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SettlePile)->Iterations(3)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_SettlePile_Baseline)->Iterations(3)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
