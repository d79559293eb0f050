#pragma once
// Progress of long command-line work.

#include <chrono>
#include <cstdio>
#include <string>

#include <unistd.h>

#include "tools/verbosity.h"

namespace binpick::tools {

// A one-line progress bar on stderr, redrawn in place on a terminal, one line per step when
// stderr is a file or a pipe (CI logs); nothing with --quiet.
class ProgressBar {
 public:
  explicit ProgressBar(std::string what) : what_(std::move(what)), tty_(isatty(2) != 0) {}
  void Update(int done, int total) {
    if (Quiet()) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const int width = 30;
    const int filled = total > 0 ? width * done / total : width;
    const double eta = done > 0 ? elapsed / done * (total - done) : 0.0;
    std::fprintf(stderr, "%s[%s%s] %d/%d %s  %.1f s elapsed, %.1f s left%s", tty_ ? "\r" : "",
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total,
                 what_.c_str(), elapsed, eta, tty_ ? "" : "\n");
    if (tty_ && done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  std::string what_;
  bool tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace binpick::tools
