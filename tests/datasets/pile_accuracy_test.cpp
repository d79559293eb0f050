// Accuracy of the physics-settled piles (issue 3): 20 seeded piles of 30 parts, cycling over
// three T-LESS parts. Seeds 31000-31019 were not used while the physics was tuned (0-2, 5000-5019 and 9000-9019 were).
#include <gtest/gtest.h>

#include <mutex>
#include <thread>

#include "binpick/datasets/scenes.h"

namespace binpick::datasets {
namespace {

struct PileCheck {
  bool at_rest = false;
  int outside = 0;
  double interpenetration_m = 0;
  double layers = 0;
};

TEST(PileAccuracy, TwentyPilesOfThirtyPartsAreInsideAtRestStackedAndBarelyTouching) {
  const std::vector<std::string> parts = {"obj_04", "obj_19", "obj_25"};
  std::vector<geometry::TriangleMesh> meshes;
  std::vector<PartCollisionModel> models;
  for (const auto& p : parts) {
    meshes.push_back(geometry::LoadMesh(std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/" + p + ".stl",
                                        geometry::LengthUnit::kMillimetre));
    models.push_back(MakeCollisionModel(meshes.back()));
  }
  constexpr int kPiles = 20;
  std::vector<PileCheck> checks(kPiles);
  std::atomic<int> next{0};
  const auto worker = [&] {
    for (int i = next++; i < kPiles; i = next++) {
      const auto& mesh = meshes[static_cast<std::size_t>(i) % meshes.size()];
      const BinSpec bin = BinSpec::ForParts(mesh, 30);
      PileOptions options;
      options.parts = 30;
      options.seed = 31000 + static_cast<std::uint64_t>(i);
      const PileResult pile = SettlePile(mesh, models[static_cast<std::size_t>(i) % meshes.size()], bin, options);
      PileCheck& c = checks[static_cast<std::size_t>(i)];
      c.at_rest = pile.at_rest;
      // Inside: every vertex within the bin's inner box (1 mm for the collision margin).
      const Eigen::AlignedBox3d inner = bin.Inner();
      for (const auto& X : pile.X_WO) {
        const Eigen::AlignedBox3d box = mesh.Transformed(X).BoundingBox();
        if ((box.min().array() < inner.min().array() - 0.001).any() ||
            (box.max().array() > inner.max().array() + 0.001).any()) {
          ++c.outside;
        }
      }
      c.interpenetration_m = MaxInterpenetration(mesh, pile.X_WO);
      c.layers = MeanLayerCount(mesh, pile.X_WO);
    }
  };
  std::thread second(worker);
  worker();
  second.join();
  double layers = 0;
  for (int i = 0; i < kPiles; ++i) {
    SCOPED_TRACE("pile " + std::to_string(i) + " (" + parts[static_cast<std::size_t>(i) % parts.size()] + ")");
    EXPECT_TRUE(checks[i].at_rest);
    EXPECT_EQ(checks[i].outside, 0);
    EXPECT_LE(checks[i].interpenetration_m, 0.001);
    layers += checks[i].layers;
    std::printf("pile %2d %s: layers %.2f, interpenetration %.2f mm\n", i,
                parts[static_cast<std::size_t>(i) % parts.size()].c_str(), checks[i].layers,
                checks[i].interpenetration_m * 1000);
  }
  EXPECT_GT(layers / kPiles, 1.0) << "parts stacked: more than one layer on average";
  std::printf("mean layers over %d piles: %.2f\n", kPiles, layers / kPiles);
}

}  // namespace
}  // namespace binpick::datasets
