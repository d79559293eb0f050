#pragma once
// The run folder of `binpick simulate`: every spec message in order (JSON Lines with simulated
// times), the summary, each pick's overlay and report.html, a static page (no network) with the
// summary, a timeline of states and picks, and each pick's picture.

#include <string>
#include <vector>

#include "binpick/module/sim/sim_run.h"

namespace binpick::tools {

struct BinReport {
  std::string dir;
  std::uint64_t seed = 0;
  sim::RunSummary summary;
};

/// Writes DIR/messages.jsonl, DIR/summary.json, DIR/picks/pick_NNN.png, DIR/bin_end.png and
/// DIR/tray_end.png (the cell at the end, as its cameras see it: captured now) and DIR/report.html.
/// Throws geometry::GeometryError when a file cannot be written.
BinReport WriteRunFolder(const std::string& dir, sim::SimulatedRun& run, const sim::RunSummary& summary,
                         const sim::SimRunConfig& config);

/// OUT/report.html linking each bin's report, with the totals.
void WriteIndex(const std::string& out, const std::vector<BinReport>& bins);

}  // namespace binpick::tools
