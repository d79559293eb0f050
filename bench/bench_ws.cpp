// WS recognition (issue 6), on rendered bins of 30 T-LESS obj_19 parts seen from 1 m (sensor
// artefacts on, seeds of this file only), 5 mm voxels, 2 m range:
// - BM_OctoMapInsert/<camera>: one frame into an empty map with perception::InsertPoints,
//   against BM_OctoMapInsert_Baseline/<camera>: octomap::OcTree::insertPointCloud(cloud, origin,
//   range, lazy_eval = false, discretize = true) on the same points (world frame), origin and
//   range. camera 0 = VGA (640x480), 1 = 1280x1024.
//   Counters: points, endpoint voxels, and (fast pair only) agreement with the stock tree on the
//   voxels either tree holds occupied (occ_agree) and free (free_agree), checked once.
// Surroundings recognition: a person walking through the collaborative cell of the accuracy test
// (VGA ceiling camera 4 m up, 30 frames along the walk):
// - BM_IntrusionDetect: subsystems::IntrusionDetector::ProcessFrame (background learned), against
//   BM_IntrusionDetect_Baseline: the same steps with OpenCV (cv::compare against the background
//   less the margin, cv::connectedComponentsWithStats, then the components' points per area).
//   Counter: frames with an intruded area (both should agree).
// Discharge detection: a tray half full of obj_19 (VGA 0.7 m above):
// - BM_DischargeDetect: subsystems::HeightMapDischargeDetector (5 candidates), against
//   BM_DischargeDetect_Baseline: the same height map, free cells eroded by the grown footprint
//   with cv::erode (both orientations) and the first free cell in fill order (one candidate,
//   unseen cells occupied). Counter: candidates.
#include <benchmark/benchmark.h>

#include <map>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/datasets/generate.h"
#include "binpick/datasets/scenes.h"
#include "binpick/perception/internal/octree.h"
#include "binpick/subsystems/discharge_detection.h"
#include "binpick/perception/occupancy_map.h"
#include "binpick/subsystems/surroundings_recognition.h"
#include "tests/subsystems/discharge_trays.h"
#include "tests/subsystems/surroundings_cell.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace {

using namespace binpick;

struct Frame {
  std::vector<Eigen::Vector3f> points_W;
  Eigen::Vector3d origin_W;
};

const Frame& FrameFor(int camera) {
  static std::map<int, Frame> cache;
  auto it = cache.find(camera);
  if (it != cache.end()) return it->second;
  datasets::GenerateOptions options;
  options.part_path = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_19.stl";
  options.camera = camera == 0 ? "vga" : "industrial_sxga";
  options.camera_height_m = 1.0;
  options.seed = 616000 + static_cast<std::uint64_t>(camera);
  const geometry::TriangleMesh mesh = geometry::LoadMesh(options.part_path, options.unit);
  const datasets::PartCollisionModel model = datasets::MakeCollisionModel(mesh);
  const datasets::SyntheticScene scene = datasets::MakeScene(mesh, model, options, 0);
  // The bin stands on a table that fills the rest of the view.
  std::vector<datasets::SceneObject> objects = scene.objects;
  datasets::SceneObject table;
  table.mesh = std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({3.0, 3.0, 0.05}));
  table.X_WO.translation() = Eigen::Vector3d(0, 0, -0.0251);
  table.label = -4;
  objects.push_back(table);
  const datasets::DepthSensor sensor(objects);
  const datasets::SensorFrame rendered = sensor.Render(scene.camera, datasets::SensorArtefacts::Typical(options.seed));
  Frame f;
  f.origin_W = scene.camera.X_WS.translation();
  const geometry::DepthImage& d = rendered.depth;
  for (int v = 0; v < d.height; ++v) {
    for (int u = 0; u < d.width; ++u) {
      const float z = d.at(u, v);
      if (z <= 0) continue;
      f.points_W.push_back((scene.camera.X_WS * scene.camera.K.Unproject(u, v, z)).cast<float>());
    }
  }
  return cache.emplace(camera, std::move(f)).first->second;
}

perception::OccupancyMapOptions MapOptions() {
  perception::OccupancyMapOptions o;
  o.resolution_m = 0.005;
  o.max_range_m = 2.0;
  return o;
}

void Stock(octomap::OcTree& tree, const Frame& f) {
  octomap::Pointcloud cloud;
  cloud.reserve(f.points_W.size());
  for (const auto& p : f.points_W) cloud.push_back(p.x(), p.y(), p.z());
  tree.insertPointCloud(cloud, octomap::point3d(static_cast<float>(f.origin_W.x()), static_cast<float>(f.origin_W.y()),
                                                static_cast<float>(f.origin_W.z())),
                        MapOptions().max_range_m, false, true);
}

void BM_OctoMapInsert(benchmark::State& state) {
  const Frame& f = FrameFor(static_cast<int>(state.range(0)));
  perception::InsertStats stats;
  for (auto _ : state) {
    perception::OccupancyMap map(MapOptions());
    stats = perception::InsertPoints(map, f.points_W, f.origin_W);
    benchmark::DoNotOptimize(map.size());
  }
  perception::OccupancyMap map(MapOptions());
  perception::InsertPoints(map, f.points_W, f.origin_W);
  perception::internal::Octree stock(MapOptions().resolution_m);
  perception::internal::Configure(stock, MapOptions());
  Stock(stock, f);
  const perception::internal::TreeAgreement agreement = perception::internal::CompareTrees(map.impl().tree, stock);
  state.counters["points"] = static_cast<double>(f.points_W.size());
  state.counters["endpoints"] = static_cast<double>(stats.endpoints);
  state.counters["occ_agree"] = agreement.occupied_share();
  state.counters["free_agree"] = agreement.free_share();
  state.counters["nodes"] = static_cast<double>(map.size());
  state.counters["stock_nodes"] = static_cast<double>(stock.size());
}

void BM_OctoMapInsert_Baseline(benchmark::State& state) {
  const Frame& f = FrameFor(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    perception::internal::Octree tree(MapOptions().resolution_m);
    perception::internal::Configure(tree, MapOptions());
    Stock(tree, f);
    benchmark::DoNotOptimize(tree.size());
  }
  state.counters["points"] = static_cast<double>(f.points_W.size());
}

// --- surroundings -------------------------------------------------------------------------

struct WalkFrames {
  testing::SurroundingsCell cell;
  std::vector<geometry::DepthImage> background, walk;
};

const WalkFrames& Walk() {
  static const WalkFrames frames = [] {
    WalkFrames f;
    for (std::uint64_t i = 0; i < 30; ++i) f.background.push_back(f.cell.Render(8100 + i));
    const datasets::WalkingPerson person({{2.2, 0.1}, {-0.5, 0.1}, {-0.5, 2.2}});
    for (int k = 0; k < 30; ++k) {
      const double t = person.duration() * k / 30.0;
      f.walk.push_back(f.cell.Render(8200 + static_cast<std::uint64_t>(k), datasets::BodyObjects(person.BodyAt(t))));
    }
    return f;
  }();
  return frames;
}

void BM_IntrusionDetect(benchmark::State& state) {
  const WalkFrames& f = Walk();
  subsystems::IntrusionDetector detector(f.cell.Sensor());
  (void)detector.SetMonitoringAreas(f.cell.Areas());
  for (const auto& d : f.background) (void)detector.ProcessFrame(d);
  std::size_t k = 0;
  int intruded = 0, frames = 0;
  for (auto _ : state) {
    (void)detector.ProcessFrame(f.walk[k++ % f.walk.size()]);
    const auto report = detector.last_report();
    intruded += std::count(report.area_intruded.begin(), report.area_intruded.end(), true) > 0;
    ++frames;
  }
  state.counters["intruded_share"] = static_cast<double>(intruded) / frames;
}

void BM_IntrusionDetect_Baseline(benchmark::State& state) {
  const WalkFrames& f = Walk();
  const sensor::FixedSensor sensor = f.cell.Sensor();
  const subsystems::SurroundingsOptions o;
  const int w = sensor.K.width, h = sensor.K.height;
  // The same background: nearest depth and spread per pixel.
  cv::Mat nearest(h, w, CV_32F, cv::Scalar(0)), farthest(h, w, CV_32F, cv::Scalar(0));
  for (const auto& d : f.background) {
    const cv::Mat z(h, w, CV_32F, const_cast<float*>(d.depth.data()));
    cv::Mat valid = z > 0, unset = nearest == 0;
    z.copyTo(nearest, unset & valid);
    cv::Mat smaller;
    cv::min(nearest, z, smaller);
    smaller.copyTo(nearest, valid);
    cv::max(farthest, z, farthest);
  }
  cv::Mat threshold = nearest - (o.min_depth_difference_m + o.noise_spread_factor * (farthest - nearest));
  const Eigen::AlignedBox3d areas[2] = {f.cell.collaborative, f.cell.non_collaborative};
  std::size_t k = 0;
  int intruded = 0, frames = 0;
  cv::Mat labels, stats, centroids;
  for (auto _ : state) {
    const auto& d = f.walk[k++ % f.walk.size()];
    const cv::Mat z(h, w, CV_32F, const_cast<float*>(d.depth.data()));
    cv::Mat foreground = (z > 0) & ((z < threshold) | (nearest == 0));
    const int n = cv::connectedComponentsWithStats(foreground, labels, stats, centroids, 4, CV_32S);
    std::vector<std::array<int, 2>> in_area(static_cast<std::size_t>(n), {0, 0});
    for (int v = 0; v < h; ++v) {
      const int* row = labels.ptr<int>(v);
      for (int u = 0; u < w; ++u) {
        if (row[u] == 0) continue;
        const Eigen::Vector3d p = sensor.X_WS * sensor.K.Unproject(u, v, d.depth[static_cast<std::size_t>(v) * w + u]);
        for (int a = 0; a < 2; ++a) in_area[static_cast<std::size_t>(row[u])][static_cast<std::size_t>(a)] += areas[a].contains(p);
      }
    }
    bool any = false;
    for (int c = 1; c < n; ++c) {
      if (stats.at<int>(c, cv::CC_STAT_AREA) < o.min_cluster_pixels) continue;
      for (int a = 0; a < 2; ++a) any = any || in_area[static_cast<std::size_t>(c)][static_cast<std::size_t>(a)] >= o.min_pixels_in_area;
    }
    intruded += any;
    ++frames;
  }
  state.counters["intruded_share"] = static_cast<double>(intruded) / frames;
}

// --- discharge -----------------------------------------------------------------------------

struct TrayFrame {
  geometry::TriangleMesh part;
  testing::Tray tray;
  sensor::StampedDepthFrame frame;
};

const TrayFrame& HalfFullTray() {
  static const TrayFrame t = [] {
    TrayFrame f;
    f.part = geometry::LoadMesh(std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_19.stl",
                                geometry::LengthUnit::kMillimetre);
    std::mt19937_64 rng(818181);
    f.tray.Fill(f.part, 7, rng);
    f.frame = f.tray.Render(f.part, 8300);
    return f;
  }();
  return t;
}

void BM_DischargeDetect(benchmark::State& state) {
  const TrayFrame& t = HalfFullTray();
  sensor::FixedDepthSource source(t.frame);
  subsystems::DischargeOptions options;
  options.projector_S = testing::Tray::Camera().p_SProjector;
  subsystems::HeightMapDischargeDetector detector(&source, subsystems::PartFootprint::OfMesh(t.part), options);
  spec::DischargeDetectionRequest request;
  request.areas = {t.tray.Area()};
  std::size_t candidates = 0;
  for (auto _ : state) candidates = detector.Detect(request, t.frame).candidates.size();
  state.counters["candidates"] = static_cast<double>(candidates);
}

void BM_DischargeDetect_Baseline(benchmark::State& state) {
  const TrayFrame& t = HalfFullTray();
  const subsystems::PartFootprint footprint = subsystems::PartFootprint::OfMesh(t.part);
  const subsystems::DischargeOptions o;
  const Eigen::AlignedBox3d box(spec::ToVector3(t.tray.Area().start), spec::ToVector3(t.tray.Area().end));
  const int nx = static_cast<int>(box.sizes().x() / o.cell_m), ny = static_cast<int>(box.sizes().y() / o.cell_m);
  const auto& K = t.frame.K;
  int found = 0;
  for (auto _ : state) {
    cv::Mat height(ny, nx, CV_32F, cv::Scalar(-1.0f));
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const float z = t.frame.depth.at(u, v);
        if (!(z > 0)) continue;
        const Eigen::Vector3d p = t.frame.X_WS * K.Unproject(u, v, z);
        if (p.x() < box.min().x() || p.y() < box.min().y() || p.x() >= box.max().x() || p.y() >= box.max().y() ||
            p.z() > box.max().z()) {
          continue;
        }
        float& h = height.at<float>(std::min(ny - 1, static_cast<int>((p.y() - box.min().y()) / o.cell_m)),
                                    std::min(nx - 1, static_cast<int>((p.x() - box.min().x()) / o.cell_m)));
        h = std::max(h, static_cast<float>(std::max(0.0, p.z() - box.min().z())));
      }
    }
    const cv::Mat free_cells = (height >= 0) & (height <= o.floor_tolerance_m);
    found = 0;
    for (int orientation = 0; orientation < 2 && !found; ++orientation) {
      const Eigen::Vector2d f = orientation == 0 ? footprint.size_m : Eigen::Vector2d(footprint.size_m.y(), footprint.size_m.x());
      const int kx = static_cast<int>(std::ceil((f.x() + 2 * o.clearance_m) / o.cell_m));
      const int ky = static_cast<int>(std::ceil((f.y() + 2 * o.clearance_m) / o.cell_m));
      cv::Mat fits;
      // Anchor (0, 0): a cell stays set when the whole footprint starting there is free.
      cv::erode(free_cells, fits, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(kx, ky)), cv::Point(0, 0), 1,
                cv::BORDER_CONSTANT, cv::Scalar(0));
      for (int j = 0; j < ny && !found; ++j) {
        const std::uint8_t* row = fits.ptr<std::uint8_t>(j);
        for (int i = 0; i < nx && !found; ++i) found = row[i] != 0;
      }
    }
  }
  state.counters["candidates"] = found;
}

BENCHMARK(BM_OctoMapInsert)->DenseRange(0, 1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OctoMapInsert_Baseline)->DenseRange(0, 1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_IntrusionDetect)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_IntrusionDetect_Baseline)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DischargeDetect)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DischargeDetect_Baseline)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
