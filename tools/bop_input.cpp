#include "tools/bop_input.h"

#include <chrono>

namespace binpick::tools {

sensor::StampedDepthFrame FrameOf(const datasets::BopImage& image) {
  sensor::StampedDepthFrame frame;
  frame.depth = image.depth;
  frame.K = image.K;
  frame.X_WS = image.X_CW.inverse();
  frame.projector_S = image.p_CProjector;
  frame.stamp = std::chrono::system_clock::now();
  return frame;
}

std::optional<BopSurroundings> ReadBopSurroundings(const std::string& dataset) {
  const std::optional<datasets::BopScenery> scenery = datasets::ReadBopScenery(dataset);
  if (!scenery) return std::nullopt;
  BopSurroundings out;
  out.objects = datasets::SceneryObjects(*scenery);
  for (const auto& o : out.objects) out.obstacles.push_back({*o.mesh, o.X_WO});
  out.bin_inside = datasets::BinWorkArea(*scenery);
  return out;
}

}  // namespace binpick::tools
