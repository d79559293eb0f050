#pragma once
// How much the commands say besides their results: `binpick --quiet` (results and errors only:
// no progress, no per-item lines), the default, `binpick --verbose` (also each step's
// details: per-pick stage times and compute split, detection statistics). Results on stdout
// and errors on stderr are the same at every level.

namespace binpick::tools {

enum class Verbosity { kQuiet, kNormal, kVerbose };

inline Verbosity& CurrentVerbosity() {
  static Verbosity level = Verbosity::kNormal;
  return level;
}
inline bool Quiet() { return CurrentVerbosity() == Verbosity::kQuiet; }
inline bool Verbose() { return CurrentVerbosity() == Verbosity::kVerbose; }

}  // namespace binpick::tools
