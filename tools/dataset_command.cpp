// `binpick dataset generate`: synthetic BOP datasets of piled or palletised parts.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "binpick/datasets/generate.h"
#include "binpick/geometry/errors.h"
#include "binpick/perception/symmetry.h"
#include "tools/commands.h"
#include "tools/progress.h"
#include "tools/verbosity.h"

namespace binpick::tools {
namespace {

struct GenerateArgs {
  std::string part;
  std::string unit = "mm";
  std::string scenario = "bin";
  int scenes = 10;
  int parts = 30;
  std::string camera = "industrial_sxga";
  double camera_height = 0.0;
  std::uint64_t seed = 0;
  std::string out;
  bool ideal = false;
  bool previews = false;
  int obj_id = 1;
};

int RunGenerate(const GenerateArgs& args) {
  datasets::GenerateOptions options;
  try {
    options.part_path = args.part;
    options.unit = geometry::ParseLengthUnit(args.unit);
    options.scenario = datasets::ParseScenario(args.scenario);
    options.scenes = args.scenes;
    options.parts_per_scene = args.parts;
    options.camera = args.camera;
    options.camera_height_m = args.camera_height;
    options.artefacts = !args.ideal;
    options.seed = args.seed;
    options.out = args.out;
    options.obj_id = args.obj_id;
    options.previews = args.previews;
    options.Validate();
  } catch (const geometry::GeometryError& e) {
    std::cerr << "binpick dataset generate: " << e.what() << "\n";
    return kExitBadInput;
  }
  ProgressBar bar("scenes");
  options.progress = [&bar](int done, int total) { bar.Update(done, total); };
  try {
    // The part's symmetries go into models_info.json, for the pose metrics of `dataset eval`.
    const perception::SymmetryReport symmetries = perception::DetectSymmetries(geometry::LoadMesh(args.part, options.unit));
    options.symmetries_discrete = symmetries.discrete;
    for (const auto& c : symmetries.continuous) options.symmetries_continuous.push_back({c.axis, c.offset_m});
    if (!Quiet()) {
      for (const auto& line : symmetries.description) std::fprintf(stderr, "symmetry found: %s\n", line.c_str());
    }
    const datasets::GenerateSummary s = datasets::GenerateDataset(options);
    std::printf("wrote %s: %d scenes (%s), %d parts (obj_id %d), camera %s%s\n", args.out.c_str(),
                s.scenes, args.scenario == "bin" ? s.bin.c_str() : "pallet", s.parts, args.obj_id,
                args.camera.c_str(), args.ideal ? ", ideal sensor" : ", sensor artefacts on");
    std::printf("  mean visib_fract %.3f, deepest interpenetration %.2f mm, %d scene(s) hit the "
                "physics time limit, %.1f s\n",
                s.mean_visib_fract, s.max_interpenetration_m * 1000.0, s.not_at_rest, s.seconds);
    return kExitOk;
  } catch (const geometry::GeometryError& e) {
    std::cerr << "binpick dataset generate: " << e.what() << "\n";
    return e.kind() == geometry::GeometryError::Kind::kFile ? kExitIoError : kExitBadInput;
  }
}

}  // namespace

void AddDatasetCommand(CLI::App& app) {
  CLI::App* dataset = AddCommandGroup(app, "dataset", "Make and score BOP-format datasets.");
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* generate = dataset->add_subcommand(
      "generate",
      "Generate a synthetic BOP dataset: parts dropped into a bin and settled by physics (or laid "
      "on a pallet with clearance errors), seen by a simulated depth camera with realistic "
      "artefacts, with exact ground truth (poses, masks, visib_fract).\n"
      "Example: binpick dataset generate --part data/parts/tless/obj_04.stl --unit mm "
      "--scenes 10 --out /tmp/bin_obj04");
  generate->add_option("--part", args->part, "part mesh (STL, PLY, OBJ, DAE, ...)")->required();
  generate->add_option("--unit", args->unit, "unit of the mesh file: mm or m (default mm)")->check(CLI::IsMember({"mm", "m"}));
  generate->add_option("--scenario", args->scenario, "bin (piled, spec scenario 2) or pallet (grid, scenario 1)")
      ->check(CLI::IsMember({"bin", "pallet"}));
  generate->add_option("--scenes", args->scenes, "number of scenes (default 10)");
  generate->add_option("--parts-per-scene", args->parts, "parts in each scene (default 30)");
  generate->add_option("--camera", args->camera, "camera preset: industrial_sxga (1280x1024) or vga")
      ->check(CLI::IsMember(datasets::CameraPresetNames()));
  generate->add_option("--camera-height", args->camera_height,
                       "camera height over the floor in m (default: the scene fills ~60% of the image)");
  generate->add_option("--seed", args->seed, "random seed; the same seed makes the same dataset");
  generate->add_option("--out", args->out, "dataset root directory to write")->required();
  generate->add_option("--obj-id", args->obj_id, "BOP object id of the part (default 1)");
  generate->add_flag("--ideal", args->ideal, "turn the sensor artefacts off (noise, dropout, shadow)");
  generate->add_flag("--previews", args->previews,
                     "also write false-colour depth and label PNGs to OUT/preview/");
  generate->callback([args] {
    const int code = RunGenerate(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
  AddDatasetEvalCommand(*dataset);
}

}  // namespace binpick::tools
