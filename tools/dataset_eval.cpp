// `binpick dataset eval`: work detection on every image of a BOP dataset, scored.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include "binpick/datasets/bop.h"
#include "binpick/evaluation/evaluation.h"
#include "binpick/datasets/generate.h"
#include "binpick/evaluation/grasp_evaluation.h"
#include "binpick/module/spec/types.h"
#include "binpick/subsystems/work_detector.h"
#include "binpick/module/spec/error.h"
#include "binpick/geometry/errors.h"
#include "binpick/perception/pose_estimation.h"
#include "binpick/subsystems/work_types.h"
#include "tools/bop_input.h"
#include "tools/commands.h"
#include "tools/progress.h"
#include "tools/verbosity.h"

namespace binpick::tools {
namespace {

namespace fs = std::filesystem;

struct EvalArgs {
  std::string dataset;
  std::string split = "test";
  std::vector<int> parts;
  std::string results;
  int top = 0;
  int max_scenes = 0;
  std::string cache = subsystems::DefaultCacheDir();
  bool no_cache = false;
  std::string gripper;  ///< Non-empty: grasps are chosen and judged too.
  std::string cell;     ///< Where the gripper is defined (else the built-in ones).
  std::string detection;  ///< JSON object of detection parameters (a cell file's "detection" keys).
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 == 1 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void PrintGraspRow(const char* name, const evaluation::GraspSummary& s, const std::vector<double>& times_ms,
                   const std::vector<double>& grasp_ms) {
  std::printf("%-8s %6d %6d (%5.1f%%) %7.1f%% (%d/%d) %7.1f%% (%d/%d) %8.0f %8.0f\n", name, s.images, s.offered,
              s.images > 0 ? 100.0 * s.offered / s.images : 0.0, 100 * s.top1(), s.top1_ok, s.offered, 100 * s.top5(),
              s.top5_ok, s.top5_slots, Median(times_ms), Median(grasp_ms));
}

void PrintRow(const char* name, const evaluation::EvaluationSummary& s, const std::vector<double>& times_ms) {
  std::printf("%-8s %6d %7.1f%% %7.1f%% %7.1f%% (%d/%d) %7.3f %7.3f %7.3f %8.0f %8.0f\n", name, s.images,
              100 * s.top1(), 100 * s.top5(), 100 * s.recall(), s.found, s.instances, s.ar_mssd, s.ar_mspd, s.ar(),
              Median(times_ms), times_ms.empty() ? 0.0 : *std::max_element(times_ms.begin(), times_ms.end()));
}

int RunEval(const EvalArgs& args) {
  const char* me = "binpick dataset eval";
  if (args.top < 0) {
    std::cerr << me << ": --top must be 0 (as many as ground-truth instances) or positive\n";
    return kExitBadInput;
  }
  return ReportingErrors(me, [&] {
    const perception::PoseEstimationParams params =
        args.detection.empty() ? perception::PoseEstimationParams{} : cell::DetectionParamsFromJsonText(args.detection, "--detection");
    const std::vector<datasets::BopModelInfo> infos = datasets::ReadBopModelsInfo(args.dataset);
    std::vector<datasets::BopModelInfo> chosen;
    for (const auto& info : infos) {
      if (args.parts.empty() || std::count(args.parts.begin(), args.parts.end(), info.obj_id) > 0) chosen.push_back(info);
    }
    for (int id : args.parts) {
      if (std::none_of(infos.begin(), infos.end(), [&](const auto& i) { return i.obj_id == id; })) {
        std::cerr << me << ": the dataset has no object " << id << " (see " << args.dataset << "/models/models_info.json)\n";
        return kExitBadInput;
      }
    }
    std::vector<int> scene_ids = datasets::ListBopScenes(args.dataset, args.split);
    if (scene_ids.empty()) {
      std::cerr << me << ": no scenes under " << args.dataset << "/" << args.split << "\n";
      return kExitBadInput;
    }
    if (args.max_scenes > 0 && static_cast<int>(scene_ids.size()) > args.max_scenes) scene_ids.resize(static_cast<std::size_t>(args.max_scenes));
    subsystems::WorkTypeDatabase db(args.no_cache ? std::string() : args.cache);
    std::map<int, std::unique_ptr<evaluation::PoseEvaluator>> evaluators;
    std::map<int, std::vector<double>> times_ms;
    std::map<int, std::vector<double>> grasp_ms;  // Of times_ms, the map and the grasp checks.
    // With a gripper: the module's way (ModelBasedWorkDetector, cropped to the bin's interior,
    // the bin an obstacle) and each image's grasps judged at the true poses.
    const bool with_grasps = !args.gripper.empty();
    grasp::Gripper gripper;
    BopSurroundings surroundings;
    std::map<int, std::shared_ptr<const geometry::TriangleMesh>> meshes;  // Every object's, for the truth.
    std::map<int, std::unique_ptr<evaluation::GraspScorer>> scorers;
    sensor::FixedDepthSource image_source;  // Pointed at each image in turn.
    std::map<int, subsystems::WorkDetectorOptions> detector_options;
    std::map<std::pair<int, int>, std::unique_ptr<subsystems::ModelBasedWorkDetector>> detectors;
    if (with_grasps) {
      const std::optional<cell::CellFile> file = ReadCellFileIfGiven(args.cell);
      gripper = ChooseGripper(file ? &*file : nullptr, args.gripper);
      const std::optional<BopSurroundings> read = ReadBopSurroundings(args.dataset);
      if (!read) {
        std::cerr << me << ": " << args.dataset << " has no scenery.json (the bin the parts lie in), so grasps "
                  << "cannot be judged; regenerate it with this binpick (binpick dataset generate)\n";
        return kExitBadInput;
      }
      surroundings = *read;
      for (const auto& info : infos) {
        char name[32];
        std::snprintf(name, sizeof name, "obj_%06d.ply", info.obj_id);
        meshes[info.obj_id] = std::make_shared<const geometry::TriangleMesh>(
            geometry::LoadMesh((fs::path(args.dataset) / "models" / name).string(), geometry::LengthUnit::kMillimetre));
      }
    }
    for (const auto& info : chosen) {
      char name[32];
      std::snprintf(name, sizeof name, "obj_%06d.ply", info.obj_id);
      const std::string model_path = (fs::path(args.dataset) / "models" / name).string();
      // The metrics take the symmetries from models_info.json, detection needs none.
      subsystems::WorkType type = subsystems::MakeWorkType(static_cast<spec::WorkTypeId>(info.obj_id), name, model_path,
                                                           geometry::LengthUnit::kMillimetre, params, false);
      evaluators[info.obj_id] = std::make_unique<evaluation::PoseEvaluator>(type.mesh, info);
      if (info.symmetries_discrete.empty() && info.symmetries_continuous.empty()) {
        std::fprintf(stderr, "note: object %d has no symmetries in models_info.json; scored as asymmetric\n", info.obj_id);
      }
      db.Add(std::move(type));
      if (with_grasps) {
        subsystems::WorkDetectorOptions options;
        options.max_results = 1 << 20;  // Set per image below through the request's top.
        options.min_confidence = 0;
        options.gripper = gripper;
        options.obstacles = surroundings.obstacles;
        scorers[info.obj_id] = std::make_unique<evaluation::GraspScorer>(meshes[info.obj_id]);
        detector_options[info.obj_id] = options;
      }
      (void)db.Estimator(static_cast<spec::WorkTypeId>(info.obj_id));
      const auto source = db.model_source(static_cast<spec::WorkTypeId>(info.obj_id));
      if (!Quiet()) {
        std::fprintf(stderr, "object %d: pose model %s in %.2f s (not counted in the detection times)\n", info.obj_id,
                     source.from_cache ? "read from the cache" : "built", source.seconds);
      }
    }
    std::vector<datasets::BopResult> results;
    ProgressBar bar("scenes");
    for (std::size_t s = 0; s < scene_ids.size(); ++s) {
      const datasets::BopScene scene = datasets::ReadBopScene(args.dataset, args.split, scene_ids[s]);
      for (const auto& image : scene.images) {
        for (const auto& info : chosen) {
          int instances = 0;
          for (const auto& g : image.gt) instances += g.obj_id == info.obj_id;
          const int top = args.top > 0 ? args.top : std::max(instances, 5);
          std::vector<evaluation::PoseEstimate> estimates;
          if (with_grasps) {
            // One detector per object and result count: it keeps the object's grasps.
            auto& slot = detectors[{info.obj_id, top}];
            if (!slot) {
              subsystems::WorkDetectorOptions options = detector_options[info.obj_id];
              options.max_results = top;
              slot = std::make_unique<subsystems::ModelBasedWorkDetector>(db, image_source, options);
            }
            subsystems::ModelBasedWorkDetector& detector = *slot;
            image_source.set_frame(FrameOf(image));
            const Eigen::Isometry3d X_WS = image_source.frame().X_WS;
            spec::WorkRecognitionRequest request;
            request.work_command_id = 1;
            request.work_type_id = static_cast<spec::WorkTypeId>(info.obj_id);
            request.area = spec::AreaOfBox(surroundings.bin_inside.value_or(
                Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-1e3), Eigen::Vector3d::Constant(1e3))));
            const auto t0 = std::chrono::steady_clock::now();
            const spec::WorkRecognitionResultList list = detector.Recognize(request, {});
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            times_ms[info.obj_id].push_back(1000 * seconds);
            grasp_ms[info.obj_id].push_back(detector.last_grasp_ms());
            std::vector<evaluation::OfferedGrasp> offered;
            for (std::size_t k = 0; k < list.works.size(); ++k) {
              const Eigen::Isometry3d X_SO = spec::ToIsometry(list.works[k].pose);
              estimates.push_back({*list.works[k].confidence, X_SO});
              results.push_back({scene.scene_id, image.im_id, info.obj_id, *list.works[k].confidence, X_SO, seconds});
              if (const auto& grasp_of = detector.last_grasps()[k]) {
                offered.push_back({X_WS * X_SO, X_WS * grasp_of->X_SG, grasp_of->opening_m});
              }
            }
            // The pose metrics rank by confidence, as without a gripper.
            std::stable_sort(estimates.begin(), estimates.end(),
                             [](const auto& a, const auto& b) { return a.score > b.score; });
            std::vector<datasets::SceneObject> truth;
            for (std::size_t g = 0; g < image.gt.size(); ++g) {
              truth.push_back({meshes.at(image.gt[g].obj_id), X_WS * image.gt[g].X_CO, static_cast<std::int32_t>(g)});
            }
            truth.insert(truth.end(), surroundings.objects.begin(), surroundings.objects.end());
            scorers[info.obj_id]->AddImage(truth, offered, gripper);
          } else {
            perception::DepthFrame frame;
            frame.depth = image.depth;
            frame.K = image.K;
            frame.projector_S = image.p_CProjector;
            const auto t0 = std::chrono::steady_clock::now();
            const auto detections = db.Estimator(static_cast<spec::WorkTypeId>(info.obj_id)).Detect(frame, top);
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            times_ms[info.obj_id].push_back(1000 * seconds);
            for (const auto& d : detections) {
              estimates.push_back({d.confidence, d.X_SO});
              results.push_back({scene.scene_id, image.im_id, info.obj_id, d.confidence, d.X_SO, seconds});
            }
          }
          evaluators[info.obj_id]->AddImage(image, estimates);
        }
      }
      bar.Update(static_cast<int>(s + 1), static_cast<int>(scene_ids.size()));
    }
    if (!args.results.empty()) datasets::WriteBopResults(args.results, results);
    std::printf("%s: %zu scenes, top %s per image; pick grade = MSSD < 3 mm, recall = instances >= 50%% "
                "visible found within MSSD 0.1 diameter, AR on the same instances\n",
                args.dataset.c_str(), scene_ids.size(), args.top > 0 ? std::to_string(args.top).c_str() : "n_gt (>= 5)");
    std::printf("%-8s %6s %8s %8s %18s %7s %7s %7s %8s %8s\n", "object", "images", "top-1", "top-5", "recall",
                "AR_MSSD", "AR_MSPD", "AR", "med ms", "max ms");
    evaluation::EvaluationSummary all;
    std::vector<double> all_times;
    double mssd_weighted = 0, mspd_weighted = 0;
    for (const auto& [id, evaluator] : evaluators) {
      const evaluation::EvaluationSummary s = evaluator->Summary();
      PrintRow(("obj " + std::to_string(id)).c_str(), s, times_ms[id]);
      all.images += s.images;
      all.top1_hits += s.top1_hits;
      all.top5_hits += s.top5_hits;
      all.top5_slots += s.top5_slots;
      all.instances += s.instances;
      all.found += s.found;
      mssd_weighted += s.ar_mssd * s.instances;
      mspd_weighted += s.ar_mspd * s.instances;
      all_times.insert(all_times.end(), times_ms[id].begin(), times_ms[id].end());
    }
    if (evaluators.size() > 1) {
      all.ar_mssd = all.instances > 0 ? mssd_weighted / all.instances : 0;
      all.ar_mspd = all.instances > 0 ? mspd_weighted / all.instances : 0;
      PrintRow("all", all, all_times);
    }
    if (with_grasps) {
      std::printf("\ngrasps (%s, %s): the chosen grasp of the best-graspable part (top-1) and of the five best "
                  "(top-5), judged at the TRUE poses: contacts inside the friction cones (mu 0.5), the open "
                  "gripper clear of every other part and the bin%s\n",
                  gripper.name.c_str(), gripper.kind == grasp::GripperKind::kParallel ? "parallel" : "suction",
                  surroundings.bin_inside ? "; detection cropped to the bin's inside" : "");
      std::printf("%-8s %6s %15s %18s %18s %8s %8s\n", "object", "images", "with a grasp", "top-1 success",
                  "top-5 success", "med ms", "grasp ms");
      evaluation::GraspSummary all_grasps;
      std::vector<double> all_grasp_ms;
      for (const auto& [id, scorer] : scorers) {
        PrintGraspRow(("obj " + std::to_string(id)).c_str(), scorer->summary(), times_ms[id], grasp_ms[id]);
        all_grasps.Add(scorer->summary());
        all_grasp_ms.insert(all_grasp_ms.end(), grasp_ms[id].begin(), grasp_ms[id].end());
      }
      if (scorers.size() > 1) PrintGraspRow("all", all_grasps, all_times, all_grasp_ms);
      if (!all_grasps.failures.empty()) {
        std::printf("failed grasps among the five best:");
        for (const auto& [reason, n] : all_grasps.failures) std::printf("  %s: %d;", reason.c_str(), n);
        std::printf("\n");
      }
      std::printf("(med ms: per image, detection and grasps; grasp ms: of that, the graspability map and the grasp "
                  "checks)\n");
    }
    if (!args.results.empty()) std::printf("results: %s (BOP19 CSV, %zu estimates)\n", args.results.c_str(), results.size());
    return kExitOk;
  });
}

}  // namespace

void AddDatasetEvalCommand(CLI::App& dataset) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = dataset.add_subcommand(
      "eval",
      "Run work detection on every image of a BOP dataset and score it: pick-grade top-1 and "
      "top-5 (MSSD < 3 mm), recall of the instances at least 50% visible (MSSD < 0.1 x "
      "diameter), BOP average recall of MSSD and MSPD (symmetry-aware, from models_info.json), "
      "per object and overall, and the detection time per image.\n"
      "Example: binpick dataset eval --dataset /tmp/bin_obj19 --part 1 --results /tmp/obj19.csv");
  cmd->add_option("--dataset", args->dataset, "BOP dataset root (camera.json, models/, test/)")->required();
  cmd->add_option("--split", args->split, "split to evaluate (default test)");
  cmd->add_option("--part", args->parts, "object id(s) to detect (default: every object of models_info.json)");
  cmd->add_option("--results", args->results, "write the estimates as a BOP19 results CSV");
  cmd->add_option("--top", args->top,
                  "estimates per image and object (default 0: as many as ground-truth instances, "
                  "BOP's rule, at least 5)");
  cmd->add_option("--max-scenes", args->max_scenes, "evaluate only the first N scenes");
  cmd->add_option("--gripper", args->gripper,
                  "also choose each part's grasp with this gripper (one of --cell's, else parallel or suction) and "
                  "judge the chosen grasps at the true poses (top-1 and top-5 grasp success); detection then runs "
                  "as the module runs it, cropped to the bin's inside with the bin as an obstacle (needs the "
                  "dataset's scenery.json)");
  cmd->add_option("--cell", args->cell, "cell file defining the grippers (with --gripper)");
  cmd->add_option("--detection", args->detection,
                  "detection parameters as a JSON object with the keys of a cell file's \"detection\" block, "
                  "e.g. '{\"extra_passes\": 2}' (the others keep their defaults)");
  AddModelCacheOptions(cmd, args->cache, args->no_cache);
  cmd->callback([args] {
    const int code = RunEval(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace binpick::tools
