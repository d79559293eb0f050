// binpick: the command-line front of the binpick bin-picking system.
#include <iostream>

#include "binpick/geometry/parallel.h"
#include "tools/commands.h"
#include "tools/verbosity.h"

int main(int argc, char** argv) {
  CLI::App app{
      "binpick: an implementation of the RRI Human-Collaborative Manipulation Function Interface "
      "Specification v1.2 (bin picking with model-based 6D pose estimation).\n"
      "Run `binpick <command> --help` for the options of each command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "binpick 0.1.0");
  app.add_option_function<int>(
         "--threads", [](int n) { binpick::SetThreadCount(n); },
         "threads for the parallel stages (pose estimation, grasp checks, maps, rendering), before the command; "
         "default the BINPICK_THREADS environment variable, else the machine's hardware threads. Results are the "
         "same for any count.")
      ->check(CLI::Range(1, 4096))
      ->trigger_on_parse();
  CLI::Option* quiet = app.add_flag_callback(
      "-q,--quiet", [] { binpick::tools::CurrentVerbosity() = binpick::tools::Verbosity::kQuiet; },
      "results and errors only, before the command: no progress, no per-item lines");
  app.add_flag_callback(
         "-v,--verbose", [] { binpick::tools::CurrentVerbosity() = binpick::tools::Verbosity::kVerbose; },
         "also each step's details, before the command (per-pick stage times and compute split, detection statistics)")
      ->excludes(quiet)
      ->trigger_on_parse();
  quiet->trigger_on_parse();
  binpick::tools::AddValidateCommand(app);
  binpick::tools::AddDetectCommand(app);
  binpick::tools::AddDatasetCommand(app);
  binpick::tools::AddGraspsCommand(app);
  binpick::tools::AddSimulateCommand(app);
  binpick::tools::AddWsCommand(app);
  binpick::tools::AddPartsCommand(app);
  binpick::tools::AddDocsCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // A command's own exit code (its callback has said why).
  } catch (const CLI::ParseError& e) {
    // --help and --version print and exit 0; every other parse error (an unknown option, a
    // missing one, a value out of its set) prints why and exits 1, as bad arguments do.
    return app.exit(e) == 0 ? 0 : 1;
  }
  // The selected subcommand ran in its callback and set the exit code there.
  return 0;
}
