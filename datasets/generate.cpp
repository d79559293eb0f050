#include "binpick/datasets/generate.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <cstdio>
#include <filesystem>

#include "binpick/datasets/visualize.h"

#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"

namespace binpick::datasets {

using geometry::GeometryError;

Scenario ParseScenario(const std::string& text) {
  if (text == "bin") return Scenario::kBin;
  if (text == "pallet") return Scenario::kPallet;
  throw GeometryError("unknown scenario \"" + text + "\" (expected bin or pallet)");
}

Camera CameraAbove(Camera camera, double height_m) {
  camera.X_WS = Eigen::Isometry3d::Identity();
  // Optical z down the world's -z; x along world x; y along world -y.
  camera.X_WS.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  camera.X_WS.translation() = Eigen::Vector3d(0, 0, height_m);
  return camera;
}

namespace {

std::array<int, 4> BoundingBox(const std::vector<std::uint8_t>& mask, int w, int h) {
  int u0 = w, v0 = h, u1 = -1, v1 = -1;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (!mask[static_cast<std::size_t>(v) * w + u]) continue;
      u0 = std::min(u0, u);
      v0 = std::min(v0, v);
      u1 = std::max(u1, u);
      v1 = std::max(v1, v);
    }
  }
  if (u1 < 0) return {-1, -1, -1, -1};
  return {u0, v0, u1 - u0 + 1, v1 - v0 + 1};
}

}  // namespace

BopImage GroundTruth(const DepthSensor& sensor, const std::vector<SceneObject>& objects,
                     const Camera& camera, const SensorFrame& frame, int obj_id) {
  const int w = camera.K.width;
  const int h = camera.K.height;
  BopImage image;
  image.K = camera.K;
  image.depth_scale_mm = camera.depth_scale_mm;
  image.X_CW = camera.X_WS.inverse();
  image.depth = frame.depth;
  // Store depth as the PNG will hold it, so that what is in memory equals what is read back.
  for (float& d : image.depth.depth) {
    const double counts = std::round(d * 1000.0 / camera.depth_scale_mm);
    d = static_cast<float>(std::clamp(counts, 0.0, 65535.0) * camera.depth_scale_mm / 1000.0);
  }
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].label < 0) continue;
    BopGt gt;
    gt.obj_id = obj_id;
    gt.X_CO = image.X_CW * objects[i].X_WO;
    std::vector<std::uint8_t> all = sensor.RenderAlone(i, camera);
    std::vector<std::uint8_t> visib(all.size(), 0);
    BopGtInfo info;
    for (std::size_t p = 0; p < all.size(); ++p) {
      visib[p] = frame.labels[p] == objects[i].label;
      info.px_count_all += all[p];
      info.px_count_visib += visib[p];
      info.px_count_valid += all[p] && image.depth.depth[p] > 0.0f;
    }
    info.visib_fract = info.px_count_all > 0
                           ? static_cast<double>(info.px_count_visib) / info.px_count_all
                           : 0.0;
    info.bbox_obj = BoundingBox(all, w, h);
    info.bbox_visib = BoundingBox(visib, w, h);
    image.gt.push_back(gt);
    image.gt_info.push_back(info);
    image.masks.push_back(std::move(all));
    image.masks_visib.push_back(std::move(visib));
  }
  return image;
}

void GenerateOptions::Validate() const {
  if (part_path.empty()) throw GeometryError("dataset generate: no part mesh given");
  if (scenes < 1) throw GeometryError("dataset generate: scenes must be at least 1");
  if (parts_per_scene < 1) throw GeometryError("dataset generate: parts per scene must be at least 1");
  if (out.empty()) throw GeometryError("dataset generate: no output directory given");
  if (obj_id < 1) throw GeometryError("dataset generate: obj_id must be at least 1");
  CameraPreset(camera);  // Throws for an unknown preset.
}

BopScenery SceneryFor(const geometry::TriangleMesh& part, const GenerateOptions& options) {
  BopScenery scenery;
  std::vector<SceneObject> objects;
  if (options.scenario == Scenario::kBin) {
    const BinSpec bin = BinSpec::ForParts(part, options.parts_per_scene);
    objects = BinObjects(bin);
    scenery.name = bin.Name();
    scenery.bin_interior_m = bin.Inner();
  } else {
    objects = PalletObjects({1.2, 0.8});
    scenery.name = "pallet";
  }
  for (const auto& o : objects) {
    const Eigen::AlignedBox3d box = o.mesh->Transformed(o.X_WO).BoundingBox();
    scenery.boxes.push_back({box.center(), box.sizes()});
  }
  return scenery;
}

std::vector<SceneObject> SceneryObjects(const BopScenery& scenery) {
  std::vector<SceneObject> objects;
  for (const auto& b : scenery.boxes) {
    SceneObject o;
    o.mesh = std::make_shared<geometry::TriangleMesh>(BoxMesh(b.size_m));
    o.X_WO.translation() = b.centre_m;
    o.label = -2;
    objects.push_back(o);
  }
  return objects;
}

SyntheticScene MakeScene(const geometry::TriangleMesh& part, const PartCollisionModel& model,
                         const GenerateOptions& options, int index) {
  const std::uint64_t seed = options.seed * 1000003ull + static_cast<std::uint64_t>(index);
  SyntheticScene scene;
  auto mesh = std::make_shared<geometry::TriangleMesh>(part);
  std::vector<SceneObject> scenery;
  if (options.scenario == Scenario::kBin) {
    const BinSpec bin = BinSpec::ForParts(part, options.parts_per_scene);
    PileOptions pile;
    pile.parts = options.parts_per_scene;
    pile.seed = seed;
    scene.pile = SettlePile(part, model, bin, pile);
    scenery = BinObjects(bin);
  } else {
    PalletOptions pallet;
    pallet.cols = static_cast<int>(std::ceil(std::sqrt(options.parts_per_scene * 1.25)));
    pallet.rows = (options.parts_per_scene + pallet.cols - 1) / pallet.cols;
    pallet.seed = seed;
    scene.pile = MakePallet(part, model, pallet);
    scene.pile.X_WO.resize(static_cast<std::size_t>(options.parts_per_scene));
    scenery = PalletObjects({1.2, 0.8});
  }
  for (std::size_t i = 0; i < scene.pile.X_WO.size(); ++i) {
    scene.objects.push_back({mesh, scene.pile.X_WO[i], static_cast<std::int32_t>(i)});
  }
  scene.objects.insert(scene.objects.end(), scenery.begin(), scenery.end());
  Camera camera = CameraPreset(options.camera);
  double height = options.camera_height_m;
  if (height <= 0) {
    // Close enough that the scene fills about 60% of the image width, but far enough that
    // everything up to the rim (or the parts' top) is beyond the near limit.
    Eigen::AlignedBox3d extent;
    for (const auto& o : scenery) extent.extend(o.mesh->Transformed(o.X_WO).BoundingBox());
    for (const auto& X : scene.pile.X_WO) extent.extend(part.Transformed(X).BoundingBox());
    if (options.scenario == Scenario::kPallet) {
      extent = Eigen::AlignedBox3d();
      for (const auto& X : scene.pile.X_WO) extent.extend(part.Transformed(X).BoundingBox());
    }
    const double fill = extent.sizes().x() / (0.6 * camera.K.width / camera.K.fx);
    height = std::clamp(std::max(fill, camera.near_m + extent.max().z() + 0.05), camera.near_m,
                        camera.far_m - 0.05);
  }
  scene.camera = CameraAbove(camera, height);
  const DepthSensor sensor(scene.objects);
  const SensorArtefacts artefacts = options.artefacts ? SensorArtefacts::Typical(seed) : SensorArtefacts{};
  // Normals are not part of a BOP dataset: skip them.
  sensor.Render(scene.camera, artefacts, scene.frame, RenderOutputs{false, true});
  scene.image = GroundTruth(sensor, scene.objects, scene.camera, scene.frame, options.obj_id);
  if (artefacts.projector_shadow) scene.image.p_CProjector = scene.camera.p_SProjector;
  return scene;
}

GenerateSummary GenerateDataset(const GenerateOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  const geometry::TriangleMesh part = geometry::LoadMesh(options.part_path, options.unit);
  const PartCollisionModel model = MakeCollisionModel(part);
  const Camera camera = CameraPreset(options.camera);
  WriteBopCamera(options.out, camera.K, camera.depth_scale_mm);
  BopModelInfo model_info = ModelInfoOf(part, options.obj_id);
  model_info.symmetries_discrete = options.symmetries_discrete;
  model_info.symmetries_continuous = options.symmetries_continuous;
  WriteBopModel(options.out, part, model_info);
  WriteBopScenery(options.out, SceneryFor(part, options));
  GenerateSummary summary;
  if (options.scenario == Scenario::kBin) summary.bin = BinSpec::ForParts(part, options.parts_per_scene).Name();
  double visib_sum = 0;
  // Scenes are independent: one per thread keeps every core busy through the physics, which is
  // single-threaded (the renderer is not).
  std::mutex mutex;
  std::atomic<int> next{0};
  std::exception_ptr failure;
  const auto worker = [&] {
    for (int s = next++; s < options.scenes; s = next++) {
      try {
        SyntheticScene scene = MakeScene(part, model, options, s);
        BopScene bop;
        bop.scene_id = s;
        scene.image.im_id = 0;
        bop.images.push_back(scene.image);
        WriteBopScene(options.out, "test", bop);
        if (options.previews) {
          const std::string dir = options.out + "/preview";
          std::filesystem::create_directories(dir);
          char name[32];
          std::snprintf(name, sizeof(name), "/%06d", s);
          WriteFalseColourDepth(dir + name + "_depth.png", scene.frame.depth, 0, 0);
          WriteLabelImage(dir + name + "_labels.png", scene.frame.labels, scene.camera.K.width,
                          scene.camera.K.height);
        }
        const double penetration = MaxInterpenetration(part, scene.pile.X_WO, 1000);
        std::lock_guard<std::mutex> lock(mutex);
        ++summary.scenes;
        summary.parts += static_cast<int>(scene.image.gt.size());
        summary.not_at_rest += scene.pile.at_rest ? 0 : 1;
        for (const auto& info : scene.image.gt_info) visib_sum += info.visib_fract;
        summary.max_interpenetration_m = std::max(summary.max_interpenetration_m, penetration);
        if (options.progress) options.progress(summary.scenes, options.scenes);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = options.scenes;  // Stop handing out scenes.
      }
    }
  };
  RunWorkers(WorkersFor(static_cast<std::size_t>(std::max(options.scenes, 0))), [&](int) { worker(); });
  if (failure) std::rethrow_exception(failure);
  summary.mean_visib_fract = summary.parts > 0 ? visib_sum / summary.parts : 0.0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace binpick::datasets
