// WS recognition (issue 6), on rendered bins of 30 T-LESS obj_19 parts seen from 1 m (sensor
// artefacts on, seeds of this file only), 5 mm voxels, 2 m range:
// - BM_OctoMapInsert/<camera>: one frame into an empty map with perception::InsertPoints,
//   against BM_OctoMapInsert_Baseline/<camera>: octomap::OcTree::insertPointCloud(cloud, origin,
//   range, lazy_eval = false, discretize = true) on the same points (world frame), origin and
//   range. camera 0 = VGA (640x480), 1 = 1280x1024.
//   Counters: points, endpoint voxels, and (fast pair only) agreement with the stock tree on the
//   voxels either tree holds occupied (occ_agree) and free (free_agree), checked once.
#include <benchmark/benchmark.h>

#include <map>

#include "datasets/depth_sensor.h"
#include "datasets/generate.h"
#include "datasets/scenes.h"
#include "perception/internal/octree.h"
#include "perception/occupancy_map.h"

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

// Agreement of two trees over every voxel either holds: occupied in either, free in either.
std::pair<double, double> Agreement(const octomap::OcTree& a, const octomap::OcTree& b) {
  std::size_t occ = 0, occ_same = 0, fre = 0, fre_same = 0;
  auto visit = [&](const octomap::OcTree& x, const octomap::OcTree& y) {
    for (auto it = x.begin_leafs(), end = x.end_leafs(); it != end; ++it) {
      // Every finest voxel of the leaf.
      const int n = 1 << (16 - it.getDepth());
      const octomap::OcTreeKey k0 = it.getIndexKey();
      const bool occupied = x.isNodeOccupied(*it);
      for (int dz = 0; dz < n; ++dz) {
        for (int dy = 0; dy < n; ++dy) {
          for (int dx = 0; dx < n; ++dx) {
            const octomap::OcTreeKey k(static_cast<octomap::key_type>(k0[0] + dx), static_cast<octomap::key_type>(k0[1] + dy),
                                       static_cast<octomap::key_type>(k0[2] + dz));
            const octomap::OcTreeNode* other = y.search(k);
            const bool same = other != nullptr && y.isNodeOccupied(other) == occupied;
            (occupied ? occ : fre) += 1;
            (occupied ? occ_same : fre_same) += same;
          }
        }
      }
    }
  };
  visit(a, b);
  visit(b, a);
  return {occ == 0 ? 1.0 : static_cast<double>(occ_same) / occ, fre == 0 ? 1.0 : static_cast<double>(fre_same) / fre};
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
  const auto [occ, fre] = Agreement(map.impl().tree, stock);
  state.counters["points"] = static_cast<double>(f.points_W.size());
  state.counters["endpoints"] = static_cast<double>(stats.endpoints);
  state.counters["occ_agree"] = occ;
  state.counters["free_agree"] = fre;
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

BENCHMARK(BM_OctoMapInsert)->DenseRange(0, 1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OctoMapInsert_Baseline)->DenseRange(0, 1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
