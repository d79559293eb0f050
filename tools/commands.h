#pragma once
// The subcommands of `binpick`: each registers itself on the app and runs when selected.

#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "binpick/cell/cell_file.h"
#include "binpick/grasp/gripper.h"
#include "binpick/module/spec/error.h"
#include "binpick/geometry/errors.h"

namespace binpick::tools {

/// `binpick validate FILE [--type T]`.
void AddValidateCommand(CLI::App& app);
/// `binpick dataset generate`.
void AddDatasetCommand(CLI::App& app);
/// `binpick dataset eval` (under the `dataset` command).
void AddDatasetEvalCommand(CLI::App& dataset);
/// `binpick detect`.
void AddDetectCommand(CLI::App& app);
/// `binpick grasps`: registered grasps generated and written into the cell file.
void AddGraspsCommand(CLI::App& app);
/// `binpick simulate`: the manipulation module in the simulated cell.
void AddSimulateCommand(CLI::App& app);
/// `binpick ws save-map`: WS recognition on recorded frames, the map written as `.bt`.
void AddWsCommand(CLI::App& app);
/// `binpick parts list|make|zoo`: the part zoo's procedural meshes.
void AddPartsCommand(CLI::App& app);
/// `binpick docs spec-mapping|state-machine`.
void AddDocsCommand(CLI::App& app);

/// The gripper a command uses: `name` among the cell file's grippers (with a cell file that has
/// some), else among the built-in "parallel" (Robotiq 2F-85 class) and "suction" (20 mm cup);
/// an empty name takes the first. Throws spec::SpecError naming the known grippers for an
/// unknown name.
grasp::Gripper ChooseGripper(const cell::CellFile* file, const std::string& name);

/// The cell file at `path`, read and checked; nullopt for an empty path (no --cell given).
inline std::optional<cell::CellFile> ReadCellFileIfGiven(const std::string& path) {
  if (path.empty()) return std::nullopt;
  return cell::CellFile::Read(path);
}

/// The pose model cache options of the commands that detect (`--cache DIR`, `--no-cache`).
inline void AddModelCacheOptions(CLI::App* cmd, std::string& cache, bool& no_cache) {
  cmd->add_option("--cache", cache, "pose model cache directory (default " + cache + ")");
  cmd->add_flag("--no-cache", no_cache, "build pose models without reading or writing the cache");
}

/// A command that only groups others (`binpick dataset generate|eval`, `binpick ws save-map`):
/// one of them must be given.
inline CLI::App* AddCommandGroup(CLI::App& app, const std::string& name, const std::string& help) {
  CLI::App* group = app.add_subcommand(name, help);
  group->require_subcommand(1);
  return group;
}

/// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 1;  ///< The input was read but is not valid.
inline constexpr int kExitIoError = 3;   ///< A file could not be read or written.

/// Runs `body` (returning an exit code); bad input (SpecError, or a GeometryError about an
/// argument) exits kExitBadInput, a file that cannot be read, written or understood (a
/// GeometryError about a file) kExitIoError, each with "<me>: <what>" on stderr.
template <class Body>
int ReportingErrors(const char* me, Body&& body) {
  try {
    return body();
  } catch (const spec::SpecError& e) {
    std::cerr << me << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const geometry::GeometryError& e) {
    std::cerr << me << ": " << e.what() << "\n";
    return e.kind() == geometry::GeometryError::Kind::kFile ? kExitIoError : kExitBadInput;
  }
}

}  // namespace binpick::tools
