// `binpick dataset eval`: work detection on every image of a BOP dataset, scored.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>

#include "datasets/bop.h"
#include "datasets/evaluation.h"
#include "module/spec/error.h"
#include "perception/geometry/errors.h"
#include "perception/pose_estimation.h"
#include "perception/work_types.h"
#include "tools/commands.h"
#include "tools/progress.h"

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
  std::string cache = perception::DefaultCacheDir();
  bool no_cache = false;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 == 1 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void PrintRow(const char* name, const datasets::EvaluationSummary& s, const std::vector<double>& times_ms) {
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
    perception::WorkTypeDatabase db(args.no_cache ? std::string() : args.cache);
    std::map<int, std::unique_ptr<datasets::PoseEvaluator>> evaluators;
    std::map<int, std::vector<double>> times_ms;
    for (const auto& info : chosen) {
      char name[32];
      std::snprintf(name, sizeof name, "obj_%06d.ply", info.obj_id);
      const std::string model_path = (fs::path(args.dataset) / "models" / name).string();
      // The metrics take the symmetries from models_info.json, detection needs none.
      perception::WorkType type = perception::MakeWorkType(static_cast<spec::WorkTypeId>(info.obj_id), name, model_path,
                                                           geometry::LengthUnit::kMillimetre, {}, false);
      evaluators[info.obj_id] = std::make_unique<datasets::PoseEvaluator>(type.mesh, info);
      if (info.symmetries_discrete.empty() && info.symmetries_continuous.empty()) {
        std::fprintf(stderr, "note: object %d has no symmetries in models_info.json; scored as asymmetric\n", info.obj_id);
      }
      db.Add(std::move(type));
      (void)db.Estimator(static_cast<spec::WorkTypeId>(info.obj_id));
      const auto source = db.model_source(static_cast<spec::WorkTypeId>(info.obj_id));
      std::fprintf(stderr, "object %d: pose model %s in %.2f s (not counted in the detection times)\n", info.obj_id,
                   source.from_cache ? "read from the cache" : "built", source.seconds);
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
          perception::DepthFrame frame;
          frame.depth = image.depth;
          frame.K = image.K;
          const auto t0 = std::chrono::steady_clock::now();
          const auto detections = db.Estimator(static_cast<spec::WorkTypeId>(info.obj_id)).Detect(frame, top);
          const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          times_ms[info.obj_id].push_back(1000 * seconds);
          std::vector<datasets::PoseEstimate> estimates;
          for (const auto& d : detections) {
            estimates.push_back({d.confidence, d.X_SO});
            results.push_back({scene.scene_id, image.im_id, info.obj_id, d.confidence, d.X_SO, seconds});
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
    datasets::EvaluationSummary all;
    std::vector<double> all_times;
    double mssd_weighted = 0, mspd_weighted = 0;
    for (const auto& [id, evaluator] : evaluators) {
      const datasets::EvaluationSummary s = evaluator->Summary();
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
  AddModelCacheOptions(cmd, args->cache, args->no_cache);
  cmd->callback([args] {
    const int code = RunEval(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace binpick::tools
