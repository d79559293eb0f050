// `binpick grasps`: registered grasps generated from each work type's mesh and written into the
// cell file, so that a new part needs no hand-written grasps.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "binpick/grasp/grasp_generation.h"
#include "binpick/grasp/gripper.h"
#include "binpick/subsystems/work_types.h"
#include "tools/commands.h"

namespace binpick::tools {

grasp::Gripper ChooseGripper(const cell::CellFile* file, const std::string& name) {
  std::vector<grasp::Gripper> known;
  if (file != nullptr) known = file->grippers();
  if (known.empty()) {
    known.push_back({"parallel", grasp::GripperKind::kParallel, {}, {}});
    known.push_back({"suction", grasp::GripperKind::kSuction, {}, {}});
  }
  if (name.empty()) return known.front();
  if (const grasp::Gripper* g = grasp::FindGripper(known, name)) return *g;
  throw spec::SpecError("--gripper", "no gripper \"" + name + "\"" + (file == nullptr ? "" : " in " + file->path()) +
                                         " (known: " + grasp::GripperNames(known) + ")");
}

namespace {

struct GraspsArgs {
  std::string cell;
  std::vector<spec::WorkTypeId> work_types;
  std::vector<std::string> grippers;
  bool dry_run = false;
  grasp::GraspGenerationParams params;
};

int RunGrasps(const GraspsArgs& args) {
  const char* me = "binpick grasps";
  return ReportingErrors(me, [&] {
    args.params.Validate();
    const cell::CellFile file = cell::CellFile::Read(args.cell);
    const std::vector<grasp::Gripper>& all = file.grippers();
    if (all.empty()) throw spec::SpecError(args.cell + ": grippers", "the cell file has no grippers to generate grasps for");
    std::vector<grasp::Gripper> grippers;
    for (const auto& name : args.grippers) grippers.push_back(ChooseGripper(&file, name));
    if (grippers.empty()) grippers = all;
    const subsystems::WorkTypeDatabase db = subsystems::WorkTypeDatabase::FromCell(file, "");
    std::vector<spec::WorkTypeId> ids = args.work_types.empty() ? db.ids() : args.work_types;
    for (spec::WorkTypeId id : ids) (void)db.Get(id);  // Unknown ids: an error before any work.
    for (spec::WorkTypeId id : ids) {
      const subsystems::WorkType& type = db.Get(id);
      if (type.mesh.triangles.empty()) {
        std::printf("work type %llu (%s): no mesh, skipped\n", static_cast<unsigned long long>(id), type.name.c_str());
        continue;
      }
      for (const auto& g : grippers) {
        const auto t0 = std::chrono::steady_clock::now();
        const std::vector<grasp::RegisteredGrasp> grasps = g.kind == grasp::GripperKind::kParallel
                                                              ? grasp::GenerateGrasps(type.mesh, g.parallel, args.params)
                                                              : grasp::GenerateGrasps(type.mesh, g.suction, args.params);
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        std::printf("work type %llu (%s), %s: %zu grasps in %.0f ms", static_cast<unsigned long long>(id),
                    type.name.c_str(), g.name.c_str(), grasps.size(), ms);
        if (!grasps.empty()) std::printf(", quality %.2f best, %.2f worst", grasps.front().quality, grasps.back().quality);
        std::printf("%s\n", grasps.empty() ? " (the part does not fit this gripper)" : "");
        if (!args.dry_run) cell::WriteRegisteredGrasps(args.cell, id, g.name, grasps);
      }
    }
    if (!args.dry_run) std::printf("written to %s (work_types[].grasps)\n", args.cell.c_str());
    return kExitOk;
  });
}

}  // namespace

void AddGraspsCommand(CLI::App& app) {
  auto args = std::make_shared<GraspsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "grasps",
      "Generate registered grasps from each work type's mesh for each gripper of a cell file and "
      "write them into the work type entries (\"grasps\": {gripper name: [{X_OG, opening_m, "
      "quality}]}), replacing that gripper's earlier ones: antipodal grasps for a parallel gripper "
      "(friction cones, stroke, the open gripper clear of the part), flat-patch grasps for a suction "
      "cup. Work detection uses them for the gripper of the same name.\n"
      "Example: binpick grasps --cell data/cells/tless_bin.json --work-type 19 --dry-run");
  cmd->add_option("--cell", args->cell, "cell file with work_types and grippers")->required();
  cmd->add_option("--work-type", args->work_types, "only these work type ids (default all)");
  cmd->add_option("--gripper", args->grippers, "only these grippers, by name (default all)");
  cmd->add_flag("--dry-run", args->dry_run, "generate and report, but do not write the file");
  cmd->add_option("--max", args->params.max_grasps, "at most this many grasps per work type and gripper (default 200)");
  cmd->add_option("--samples", args->params.samples, "surface samples (default 2000)");
  cmd->add_option("--friction", args->params.friction, "Coulomb friction mu of the contacts (default 0.5)");
  cmd->callback([args] {
    const int code = RunGrasps(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace binpick::tools
