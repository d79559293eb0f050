#pragma once
// The subcommands of `binpick`: each registers itself on the app and runs when selected.

#include <CLI/CLI.hpp>

namespace binpick::tools {

/// `binpick validate FILE [--type T]`.
void AddValidateCommand(CLI::App& app);
/// `binpick dataset generate`.
void AddDatasetCommand(CLI::App& app);
/// `binpick docs spec-mapping|state-machine`.
void AddDocsCommand(CLI::App& app);

/// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 1;  ///< The input was read but is not valid.
inline constexpr int kExitIoError = 3;   ///< A file could not be read or written.

}  // namespace binpick::tools
