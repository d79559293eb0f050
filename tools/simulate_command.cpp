// `binpick simulate`: the manipulation module emptying bins in the simulated cell.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "binpick/datasets/visualize.h"
#include "binpick/module/sim/sim_run.h"
#include "binpick/module/spec/json.h"
#include "binpick/subsystems/work_types.h"
#include "tools/commands.h"
#include "tools/verbosity.h"
#include "tools/simulate_report.h"

namespace binpick::tools {
namespace {

namespace fs = std::filesystem;

struct SimulateArgs {
  std::string cell = BINPICK_DEFAULT_CELL;
  std::string part;
  std::string unit = "mm";
  spec::WorkTypeId work_type = 0;
  int parts = 25;
  int bins = 1;
  std::uint64_t seed = 1;
  std::string commands;
  std::string events;
  std::string gripper;
  std::string out;
  bool realtime = false;
  bool ideal = false;
  std::string cache = subsystems::DefaultCacheDir();
  bool no_cache = false;
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double k = p * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(k);
  return i + 1 < v.size() ? v[i] + (k - static_cast<double>(i)) * (v[i + 1] - v[i]) : v.back();
}

int RunSimulate(const SimulateArgs& args) {
  const char* me = "binpick simulate";
  if (args.parts < 1 || args.bins < 1) {
    std::cerr << me << ": --parts and --bins must be at least 1\n";
    return kExitBadInput;
  }
  return ReportingErrors(me, [&] {
    nlohmann::json events;
    if (!args.events.empty()) {
      std::ifstream in(args.events);
      if (!in) throw geometry::GeometryError(args.events, "cannot be read");
      try {
        in >> events;
      } catch (const nlohmann::json::exception& e) {
        throw spec::SpecError(args.events, std::string("not JSON: ") + e.what());
      }
    }
    std::optional<spec::WorkCommandList> commands;
    if (!args.commands.empty()) commands = sim::SimulatedRun::ReadCommands(args.commands);
    std::vector<sim::RunSummary> summaries;
    std::vector<BinReport> reports;
    for (int b = 0; b < args.bins; ++b) {
      sim::SimRunConfig config;
      config.cell_file = args.cell;
      config.part_mesh = args.part;
      config.unit = geometry::ParseLengthUnit(args.unit);
      config.work_type = args.work_type;
      config.gripper = args.gripper;
      config.cache_dir = args.no_cache ? std::string() : args.cache;
      config.sim.seed = args.seed + static_cast<std::uint64_t>(b);
      config.sim.parts = args.parts;
      config.sim.realtime = args.realtime;
      config.sim.artefacts = !args.ideal;
      if (!Quiet()) {
        std::fprintf(stderr, "bin %d/%d (seed %llu): settling %d parts, loading the pose model...\n", b + 1, args.bins,
                     static_cast<unsigned long long>(config.sim.seed), args.parts);
      }
      sim::SimulatedRun run(config);
      if (!Quiet()) {
        std::fprintf(stderr, "bin %d/%d: work type %llu, gripper %s\n", b + 1, args.bins,
                     static_cast<unsigned long long>(run.work_type()), run.gripper().c_str());
      }
      if (!events.is_null()) run.ScheduleEvents(events, args.events);
      run.OnResult([&](const module::PickReport& r, double compute_ms) {
        if (Quiet()) return;
        std::printf("t=%7.2f s  command %llu pick %llu: %s", r.finished_s, static_cast<unsigned long long>(r.result.work_command_id),
                    static_cast<unsigned long long>(r.result.pickup_number), r.result.result ? "ok" : "FAILED");
        std::printf("  (cycle %.2f s, compute %.0f ms)", r.finished_s - r.started_s, compute_ms);
        if (!r.result.result) std::printf("  %s", r.failure.c_str());
        std::printf("\n");
        if (Verbose()) {
          std::printf("  recognition %.0f ms, discharge %.0f ms, planning %.0f ms (wall, with the simulation's rendering); "
                      "%d candidates, %d tried\n",
                      r.recognition_ms, r.discharge_ms, r.planning_ms, r.candidates, r.tried);
          if (!r.stage_s.empty()) {
            std::printf("  stages:");
            for (const auto& [stage, seconds] : r.stage_s) std::printf(" %s %.2f s", stage.c_str(), seconds);
            std::printf("\n");
          }
        }
        std::printf("  %s\n", spec::ToJsonText(r.result).c_str());
        std::fflush(stdout);
      });
      const spec::WorkCommandList list = commands ? *commands : run.DefaultCommands();
      const spec::WorkCommandResponse response = run.Run(list);
      if (response != spec::WorkCommandResponse::kReceived) {
        std::cerr << me << ": the module did not take the list (" << (response == spec::WorkCommandResponse::kBusy ? "busy" : "fatal error") << ")\n";
      }
      const sim::RunSummary s = run.Summary();
      summaries.push_back(s);
      if (!args.out.empty()) {
        const fs::path dir = args.bins == 1 ? fs::path(args.out) : fs::path(args.out) / ("bin_" + std::to_string(b));
        reports.push_back(WriteRunFolder(dir.string(), run, s, config));
      }
      std::printf("bin %d: %d of %d parts on the tray, %d left in the bin, %d outside; %d attempts, %d successes; "
                  "collisions %d (grazes %d); compute per pick median %.0f ms, p95 %.0f ms; cycle per pick median %.2f s; "
                  "simulated %.1f s (simulation itself %.1f s wall)\n",
                  b, s.on_tray, s.parts, s.in_bin, s.outside, s.attempts, s.successes, s.collisions, s.grazes,
                  Percentile(s.compute_ms, 0.5), Percentile(s.compute_ms, 0.95), Percentile(s.cycle_s, 0.5), s.sim_time_s, s.wall_s);
      for (const auto& why : s.left_why) std::printf("  %s\n", why.c_str());
      if (s.result_mismatches > 0) std::printf("  %d work results disagree with where the parts ended\n", s.result_mismatches);
    }
    if (args.bins > 1) {
      int parts = 0, tray = 0, collisions = 0, outside = 0, mismatches = 0;
      std::vector<double> compute, cycle;
      for (const auto& s : summaries) {
        parts += s.parts;
        tray += s.on_tray;
        collisions += s.collisions;
        outside += s.outside;
        mismatches += s.result_mismatches;
        compute.insert(compute.end(), s.compute_ms.begin(), s.compute_ms.end());
        cycle.insert(cycle.end(), s.cycle_s.begin(), s.cycle_s.end());
      }
      std::printf("all %d bins: %d of %d parts on the tray (%.1f%%), %d outside, %d collisions, %d result mismatches; "
                  "compute per pick median %.0f ms, p95 %.0f ms; cycle per pick median %.2f s\n",
                  args.bins, tray, parts, 100.0 * tray / std::max(1, parts), outside, collisions, mismatches, Percentile(compute, 0.5),
                  Percentile(compute, 0.95), Percentile(cycle, 0.5));
    }
    if (!args.out.empty()) {
      if (args.bins > 1) WriteIndex(args.out, reports);
      std::printf("run folder: %s (report.html)\n", args.out.c_str());
    }
    return kExitOk;
  });
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "The manipulation module at work in the simulated cell: a bin of physics-settled parts seen by the "
      "simulated depth camera, the spec's subsystems (work detection with grasps, discharge detection, WS and "
      "surroundings recognition), a UR5e and its gripper in simulated time. The module empties the bin onto the "
      "tray through the spec's interfaces and reports each pick as the spec's WorkResult.\n"
      "Examples:\n"
      "  binpick simulate --out /tmp/run            (the shipped cell, 25 parts of its first work type)\n"
      "  binpick simulate --work-type 25 --bins 10 --seed 100\n"
      "  binpick simulate --part my_part.stl --unit mm --events examples/person_walks_in.json --out /tmp/run\n"
      "Exit codes: 0 done (whatever the picks gave), 1 bad input, 3 unreadable file.");
  cmd->add_option("--cell", args->cell, "cell file (default: the shipped " + args->cell + ")");
  cmd->add_option("--part", args->part, "any mesh to pick instead of the cell's work types (its pose model and grasps are made)");
  cmd->add_option("--unit", args->unit, "unit of --part: mm or m (default mm)")->check(CLI::IsMember({"mm", "m"}));
  cmd->add_option("--work-type", args->work_type, "the cell's work type id to fill the bin with (default its first)");
  cmd->add_option("--parts", args->parts, "parts per bin (default 25)");
  cmd->add_option("--bins", args->bins, "bins to empty one after another, seeds S, S+1, ... (default 1)");
  cmd->add_option("--seed", args->seed, "seed of the first bin's pile and the sensors' noise (default 1)");
  cmd->add_option("--commands", args->commands, "a work command list (JSON, spec 3.2.1.12) instead of one that empties the bin");
  cmd->add_option("--events", args->events,
                  "scripted events (JSON array of {\"t\": s, \"action\": ...}: pause, release, interrupt_after, end, "
                  "collaboration_start, collaboration_end, shutdown, person, obstacle, surroundings_off, estop, fill_tray; "
                  "docs/module.md)");
  cmd->add_option("--gripper", args->gripper, "one of the cell's grippers (default the work type's \"gripper\" in the cell file, else the robot's)");
  cmd->add_option("--out", args->out, "run folder: messages.jsonl (every spec message with its simulated time), pick overlays, report.html");
  cmd->add_flag("--realtime", args->realtime, "pace simulated time to the wall clock (default: as fast as it computes)");
  cmd->add_flag("--ideal", args->ideal, "an ideal depth sensor (no noise, no missing data)");
  AddModelCacheOptions(cmd, args->cache, args->no_cache);
  cmd->callback([args] {
    const int code = RunSimulate(*args);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace binpick::tools
