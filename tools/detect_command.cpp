// `binpick detect`: work detection alone, on a cloud file or one image of a BOP dataset.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "binpick/datasets/bop.h"
#include "binpick/datasets/generate.h"
#include "binpick/datasets/visualize.h"
#include "binpick/module/spec/error.h"
#include "binpick/module/spec/json.h"
#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/point_cloud.h"
#include "binpick/grasp/gripper.h"
#include "binpick/subsystems/work_detector.h"
#include "binpick/subsystems/work_types.h"
#include "tools/bop_input.h"
#include "tools/commands.h"
#include "tools/verbosity.h"

namespace binpick::tools {
namespace {

namespace fs = std::filesystem;

struct DetectArgs {
  std::string model;
  std::string unit = "mm";
  std::string cell;
  spec::WorkTypeId work_type = 1;
  std::string cloud;
  std::string cloud_unit = "m";
  std::string bop;
  std::string split = "test";
  int scene = -1;
  int image = -1;
  std::vector<double> area;
  std::vector<double> projector;
  int top = 10;
  double min_confidence = 0.15;
  bool json = false;
  std::string overlay;
  double timeout = 0;
  std::string cache = subsystems::DefaultCacheDir();
  bool no_cache = false;
  bool grasps = false;
  std::string gripper;
};

// What the command works on, whatever the input.
struct Input {
  sensor::StampedDepthFrame frame;
  std::string description;
  /// A BOP dataset's scenery (the bin), world frame, when it has DIR/scenery.json.
  std::vector<subsystems::WorkDetectorOptions::Obstacle> obstacles;
  /// And the bin's inside, up to the rim: the area when none is given.
  std::optional<Eigen::AlignedBox3d> bin_inside;
};

Input ReadInput(const DetectArgs& args) {
  Input in;
  if (!args.cloud.empty()) {
    // In the sensor's frame (a PCD file's VIEWPOINT says where the sensor was).
    const geometry::PointCloud cloud = geometry::InSensorFrame(
        geometry::InMetres(geometry::ReadCloud(args.cloud), geometry::ParseLengthUnit(args.cloud_unit)));
    const geometry::DepthView view = geometry::DepthViewOfCloud(cloud);
    in.frame.depth = view.depth;
    in.frame.K = view.K;
    in.frame.stamp = std::chrono::system_clock::now();
    std::ostringstream d;
    d << args.cloud << ": " << (cloud.organised() ? "organised " : "unorganised ") << cloud.width << "x"
      << cloud.height << ", " << (cloud.organised() ? "fitted" : "virtual") << " camera fx " << view.K.fx;
    in.description = d.str();
    return in;
  }
  const datasets::BopScene scene = datasets::ReadBopScene(args.bop, args.split, args.scene);
  for (const auto& image : scene.images) {
    if (image.im_id != args.image) continue;
    in.frame = FrameOf(image);
    in.description = args.bop + " scene " + std::to_string(args.scene) + " image " + std::to_string(args.image);
    if (const auto surroundings = ReadBopSurroundings(args.bop)) {
      in.obstacles = surroundings->obstacles;
      in.bin_inside = surroundings->bin_inside;
    }
    return in;
  }
  throw geometry::GeometryError(args.bop, "scene " + std::to_string(args.scene) + " has no image " +
                                              std::to_string(args.image));
}

subsystems::WorkTypeDatabase MakeDatabase(const DetectArgs& args, const cell::CellFile* file) {
  const std::string cache = args.no_cache ? std::string() : args.cache;
  if (file != nullptr) return subsystems::WorkTypeDatabase::FromCell(*file, cache);
  subsystems::WorkTypeDatabase db(cache);
  const geometry::LengthUnit unit = geometry::ParseLengthUnit(args.unit);
  const std::string ext = fs::path(args.model).extension().string();
  if (ext == ".pcd") {
    db.Add(subsystems::MakeWorkTypeFromCloud(args.work_type, fs::path(args.model).stem().string(), args.model, unit));
  } else {
    // Detection does not use the symmetries (the pose model holds what it needs): skip finding them.
    db.Add(subsystems::MakeWorkType(args.work_type, fs::path(args.model).stem().string(), args.model, unit, {}, false));
  }
  return db;
}

spec::Area3D AreaOf(const std::vector<double>& a) {
  // No area given: everything the sensor sees.
  if (a.empty()) return spec::AreaOfBox({Eigen::Vector3d::Constant(-1e3), Eigen::Vector3d::Constant(1e3)});
  return spec::AreaOfBox({Eigen::Vector3d(a[0], a[1], a[2]), Eigen::Vector3d(a[3], a[4], a[5])});
}

// "out/det.png" -> "out/det_graspability.png".
std::string HeatMapPath(const std::string& overlay) {
  const fs::path p(overlay);
  return (p.parent_path() / (p.stem().string() + "_graspability" + (p.has_extension() ? p.extension().string() : ".png"))).string();
}

int RunDetect(const DetectArgs& args) {
  const char* me = "binpick detect";
  if (args.model.empty() == args.cell.empty()) {
    std::cerr << me << ": give the part as --model MESH or as --cell FILE --work-type ID (one of them)\n";
    return kExitBadInput;
  }
  if (args.cloud.empty() == args.bop.empty()) {
    std::cerr << me << ": give the input as --cloud FILE or as --bop DIR --scene S --image I (one of them)\n";
    return kExitBadInput;
  }
  if (!args.bop.empty() && (args.scene < 0 || args.image < 0)) {
    std::cerr << me << ": --bop needs --scene and --image\n";
    return kExitBadInput;
  }
  if (!args.area.empty() && args.area.size() != 6) {
    std::cerr << me << ": --area takes six numbers x0,y0,z0,x1,y1,z1 (m), got " << args.area.size() << "\n";
    return kExitBadInput;
  }
  if (args.top < 1) {
    std::cerr << me << ": --top must be at least 1\n";
    return kExitBadInput;
  }
  if (!args.projector.empty() &&
      (args.projector.size() != 3 || !std::all_of(args.projector.begin(), args.projector.end(),
                                                  [](double x) { return std::isfinite(x); }))) {
    std::cerr << me << ": --projector takes three finite numbers x,y,z (m, sensor frame)\n";
    return kExitBadInput;
  }
  return ReportingErrors(me, [&] {
    const std::optional<cell::CellFile> file = ReadCellFileIfGiven(args.cell);
    const cell::CellFile* cell_file = file ? &*file : nullptr;
    const subsystems::WorkTypeDatabase db = MakeDatabase(args, cell_file);
    const subsystems::WorkType& type = db.Get(args.work_type);
    Input input = ReadInput(args);
    if (!args.projector.empty()) {
      input.frame.projector_S = Eigen::Vector3d(args.projector[0], args.projector[1], args.projector[2]);
    }
    const auto t_model = std::chrono::steady_clock::now();
    (void)db.Estimator(type.id);
    const auto source_info = db.model_source(type.id);
    const double model_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_model).count();
    sensor::FixedDepthSource source(input.frame);
    subsystems::WorkDetectorOptions options;
    options.max_results = args.top;
    options.min_confidence = args.min_confidence;
    if (args.grasps || !args.gripper.empty()) {
      options.gripper = ChooseGripper(cell_file, args.gripper);
      options.obstacles = input.obstacles;
      // A cloud or a BOP image without the camera's pose: its frame is the world, and the
      // camera looks into the bin along its optical axis.
      if (input.frame.X_WS.isApprox(Eigen::Isometry3d::Identity())) options.into_bin_W = Eigen::Vector3d::UnitZ();
    }
    subsystems::ModelBasedWorkDetector detector(db, source, options);
    spec::WorkRecognitionRequest request;
    request.work_command_id = 1;
    request.work_type_id = type.id;
    std::vector<double> area = args.area;
    if (area.empty() && input.bin_inside) {
      const Eigen::AlignedBox3d& b = *input.bin_inside;
      area = {b.min().x(), b.min().y(), b.min().z(), b.max().x(), b.max().y(), b.max().z()};
      if (!args.json) std::printf("area: the bin's inside (the dataset's scenery.json)\n");
    }
    request.area = AreaOf(area);
    const spec::StopCondition stop = args.timeout > 0
        ? spec::StopCondition::After(std::chrono::duration_cast<spec::StopCondition::Clock::duration>(
              std::chrono::duration<double>(args.timeout)))
        : spec::StopCondition();
    const auto t0 = std::chrono::steady_clock::now();
    const spec::WorkRecognitionResultList results = detector.Recognize(request, stop);
    const double detect_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (args.json) {
      std::cout << spec::ToJsonText(results) << "\n";
    } else {
      const auto& st = detector.last_stats();
      if (!Quiet()) {
        std::printf("%s\n", input.description.c_str());
        std::printf("work type %llu (%s), model %s in %.2f s; detection %.0f ms (prepare %.0f, vote %.0f, "
                    "refine %.0f; %zu scene points, %zu outline points, %zu clusters; %zu of %zu searched places given another pose)\n",
                    static_cast<unsigned long long>(type.id), type.name.c_str(),
                    source_info.from_cache ? "read from the cache" : "built", model_s, detect_ms, st.prepare_ms,
                    st.vote_ms, st.refine_ms, st.scene_points, st.boundary_points, st.clusters, st.turned, st.turn_tests);
      }
      if (Verbose()) {
        std::printf("  %zu voting references, %zu pose hypotheses, %zu face starts; pose model %s\n", st.references,
                    st.hypotheses, st.face_starts, source_info.path.empty() ? "not cached" : source_info.path.c_str());
      }
      if (results.works.empty()) std::printf("no part found\n");
      for (std::size_t k = 0; k < results.works.size(); ++k) {
        const auto& w = results.works[k];
        const Eigen::Isometry3d X = spec::ToIsometry(w.pose);
        const Eigen::Quaterniond q(X.linear());
        std::printf("%2zu  confidence %.3f  position (%.4f, %.4f, %.4f) m  quaternion xyzw (%.4f, %.4f, %.4f, %.4f)",
                    k + 1, w.confidence.value_or(0), X.translation().x(), X.translation().y(),
                    X.translation().z(), q.x(), q.y(), q.z(), q.w());
        if (w.graspability) std::printf("  graspability %.3f%s", *w.graspability, w.grasp_pose ? "" : " (no free grasp)");
        std::printf("\n");
      }
    }
    if (!args.overlay.empty()) {
      std::vector<datasets::OverlayItem> items;
      for (std::size_t k = 0; k < results.works.size(); ++k) {
        char label[32];
        std::snprintf(label, sizeof label, "%zu: %.2f", k + 1,
                      options.gripper ? results.works[k].graspability.value_or(0) : results.works[k].confidence.value_or(0));
        datasets::OverlayItem item{spec::ToIsometry(results.works[k].pose), label, {}};
        if (options.gripper && k < detector.last_grasps().size() && detector.last_grasps()[k]) {
          const grasp::CheckedGrasp& c = *detector.last_grasps()[k];
          if (options.gripper->kind == grasp::GripperKind::kParallel) {
            const auto boxes = grasp::OpenGripperBoxes(options.gripper->parallel, c.X_SG, c.opening_m);
            item.grasp_boxes_C = {boxes[0], boxes[1]};
          } else {
            item.grasp_boxes_C = {grasp::SuctionCupBox(options.gripper->suction, c.X_SG)};
          }
        }
        items.push_back(std::move(item));
      }
      geometry::TriangleMesh shape = type.mesh;
      if (shape.triangles.empty()) {
        for (const auto& p : type.model_cloud.points) shape.vertices.push_back(p.cast<double>());
      }
      datasets::WriteDetectionOverlay(args.overlay, input.frame.depth, input.frame.K, shape, items);
      if (!args.json) std::printf("overlay: %s%s\n", args.overlay.c_str(), options.gripper ? " (labels: rank and graspability; white: the chosen grasp)" : "");
      if (options.gripper && !detector.last_map().score.empty()) {
        const std::string heat = HeatMapPath(args.overlay);
        const grasp::GraspabilityMap& map = detector.last_map();
        std::vector<datasets::ImageMark> marks;
        for (const auto& c : map.candidates) marks.push_back({c.u, c.v, c.angle_rad});
        datasets::WriteScoreHeatMap(heat, input.frame.depth, {map.width, map.height, map.scale, map.score}, marks);
        if (!args.json) std::printf("graspability map: %s\n", heat.c_str());
      }
    }
    return kExitOk;
  });
}

}  // namespace

void AddDetectCommand(CLI::App& app) {
  auto args = std::make_shared<DetectArgs>();
  CLI::App* cmd = app.add_subcommand(
      "detect",
      "Work detection alone: find the parts of one type in a depth frame (model-based 6D pose "
      "estimation: point pair features, ICP, verification against the depth image) and print "
      "the spec's work recognition result list, best first.\n"
      "Examples:\n"
      "  binpick detect --model data/parts/tless/obj_19.stl --unit mm --bop /tmp/bin --scene 0 --image 0 --overlay det.png\n"
      "  binpick detect --model milk.pcd --unit m --cloud scene.pcd --top 3 --json\n"
      "Poses are the part (mesh frame) in the sensor's optical frame, m. The first run for a model "
      "builds its pose model (seconds) and caches it on disk; later runs read it back.");
  cmd->add_option("--model", args->model, "part model: a mesh (STL, PLY, OBJ, ...) or a scanned cloud (.pcd)");
  cmd->add_option("--unit", args->unit, "unit of the model file: mm or m (default mm)")->check(CLI::IsMember({"mm", "m"}));
  cmd->add_option("--cell", args->cell, "instead of --model: a cell file with work types");
  cmd->add_option("--work-type", args->work_type, "work type id (with --cell; default 1)");
  cmd->add_option("--cloud", args->cloud,
                  "input cloud (.pcd or .ply) in the sensor's optical frame (a PCD file's VIEWPOINT, when it "
                  "has one, says where the sensor was); organised clouds (depth cameras) are used as depth images");
  cmd->add_option("--cloud-unit", args->cloud_unit, "length unit of the --cloud file: m or mm (default m)")
      ->check(CLI::IsMember({"mm", "m"}));
  cmd->add_option("--bop", args->bop, "input: a BOP dataset root");
  cmd->add_option("--split", args->split, "BOP split (default test)");
  cmd->add_option("--scene", args->scene, "BOP scene id");
  cmd->add_option("--image", args->image, "BOP image id");
  cmd->add_option("--area", args->area,
                  "the work command's area: x0,y0,z0,x1,y1,z1 in m, in the world frame (BOP: the "
                  "scene's world; a cloud: its own frame); default the bin's inside for a BOP dataset with "
                  "scenery.json, else everything")
      ->delimiter(',')
      ->expected(6);
  cmd->add_option("--projector", args->projector,
                  "the sensor's structured-light projector (or ToF illuminator): x,y,z in m in the sensor "
                  "frame; with it, pixels the sensor would have measured but did not count against a pose "
                  "(default: a BOP image's projector_t, else none)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--top", args->top, "at most this many parts (default 10)");
  cmd->add_option("--min-confidence", args->min_confidence, "report parts at least this confident (default 0.15)");
  cmd->add_flag("--json", args->json, "print the work recognition result list as JSON (spec 3.2.1.16)");
  cmd->add_flag("--grasps", args->grasps,
                "also give each part its best collision-free grasp and graspability, best first (the cell's first "
                "gripper with --cell, else a Robotiq 2F-85-class gripper; the work type's registered grasps for that "
                "gripper, else grasps generated from the mesh). A BOP dataset's bin (DIR/scenery.json) is an obstacle");
  cmd->add_option("--gripper", args->gripper,
                  "with grasps: the gripper by name, one of the cell file's (--cell), else parallel or suction "
                  "(built-in); implies --grasps");
  cmd->add_option("--overlay", args->overlay,
                  "write the depth image with each part's outline and rank (PNG); with grasps also each chosen "
                  "grasp, and the graspability map as a heat map beside it (OUT_graspability.png)");
  cmd->add_option("--timeout", args->timeout, "stop the search after this many seconds (0: none)");
  AddModelCacheOptions(cmd, args->cache, args->no_cache);
  cmd->callback([args] {
    const int code = RunDetect(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace binpick::tools
