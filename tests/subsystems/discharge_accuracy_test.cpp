// Issue 6's discharge goals on synthetic trays (fixed seeds of this file only): 200 trays
// holding 0 parts up to full (T-LESS obj_19 placed upright at random positions and yaws, VGA
// camera 0.7 m above, sensor artefacts on). No returned place may overlap a placed part (the
// parts' footprints rasterised at 1 mm), and a place must be returned whenever an upright one
// with 5 mm margin exists on that raster, in at least 99% of those trays.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "binpick/subsystems/discharge_detection.h"
#include "tests/subsystems/discharge_trays.h"

namespace binpick::subsystems {
namespace {

using binpick::testing::Tray;

TEST(DischargeAccuracy, PlacesAreFreeAndFoundWheneverOneFits) {
  const geometry::TriangleMesh part =
      geometry::LoadMesh(std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_19.stl", geometry::LengthUnit::kMillimetre);
  const PartFootprint footprint = PartFootprint::OfMesh(part);
  int overlaps = 0, outside = 0, returned = 0, fits = 0, found_when_fits = 0, full = 0, candidates = 0;
  double worst_ms = 0;
  std::mt19937_64 rng(717171);  // Not the seed the detector was tuned on (606060).
  for (int k = 0; k < 200; ++k) {
    Tray tray;
    // A quarter empty to half full, a quarter half to nearly full, half filled until full.
    const int mode = k % 4;
    std::uniform_int_distribution<int> few(0, 8), more(8, 18);
    const int count = mode == 0 ? few(rng) : mode == 1 ? more(rng) : 1000;
    tray.Fill(part, count, rng);
    sensor::FixedDepthSource source(tray.Render(part, 9000 + static_cast<std::uint64_t>(k)));
    DischargeOptions options;
    options.projector_S = Tray::Camera().p_SProjector;
    HeightMapDischargeDetector detector(&source, footprint, options);
    spec::DischargeDetectionRequest request;
    request.work_command_id = static_cast<spec::WorkCommandId>(k);
    request.areas = {tray.Area()};
    const auto t0 = std::chrono::steady_clock::now();
    const auto result = detector.DetectDischargePosition(request, {});
    worst_ms = std::max(worst_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    const bool exists = tray.PlaceExists(footprint.size_m, 0.005);
    fits += exists;
    found_when_fits += exists && !result.candidates.empty();
    full += result.candidates.empty();
    returned += !result.candidates.empty();
    for (const auto& c : result.candidates) {
      ++candidates;
      const Eigen::AlignedBox3d box = CandidateBoxInWorld(c, source.frame().X_WS);
      const int covered = tray.CoveredIn(box);
      overlaps += covered > 0;
      const bool inside = box.min().x() >= tray.interior.min().x() - 1e-9 && box.max().x() <= tray.interior.max().x() + 1e-9 &&
                          box.min().y() >= tray.interior.min().y() - 1e-9 && box.max().y() <= tray.interior.max().y() + 1e-9;
      outside += !inside;
      if (covered > 0) std::printf("tray %d (%zu parts): a candidate covers %d mm^2 of a part\n", k, tray.placed.size(), covered);
    }
    if (exists && result.candidates.empty()) {
      std::printf("tray %d (%zu parts): a 5 mm place exists but none was returned: %s\n", k, tray.placed.size(),
                  detector.last_report()[0].reason.c_str());
    }
  }
  std::printf("200 trays: %d with a 5 mm place, found in %d; %d candidates returned (%d trays), %d overlapping, "
              "%d outside; %d trays without a candidate; worst %.1f ms per call\n",
              fits, found_when_fits, candidates, returned, overlaps, outside, full, worst_ms);
  EXPECT_EQ(overlaps, 0);
  EXPECT_EQ(outside, 0);
  ASSERT_GT(fits, 50);
  EXPECT_LT(fits, 200);  // Some trays are full.
  EXPECT_GE(static_cast<double>(found_when_fits) / fits, 0.99);
}

}  // namespace
}  // namespace binpick::subsystems
