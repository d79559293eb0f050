#include "binpick/module/sim/left_parts.h"

#include <memory>

#include <gtest/gtest.h>

#include "binpick/datasets/scenes.h"
#include "binpick/geometry/errors.h"
#include "binpick/grasp/grasp_generation.h"

namespace binpick::sim {
namespace {

// A bin's floor (its top at z = 0) and parts of 60 x 30 x 20 mm lying on it; the parallel
// gripper of gripper.h's defaults, its registered grasps from the mesh.
struct Bin {
  std::shared_ptr<const geometry::TriangleMesh> part =
      std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.06, 0.03, 0.02}));
  std::vector<datasets::SceneObject> scenery;
  grasp::Gripper gripper;
  std::vector<grasp::RegisteredGrasp> grasps;
  std::vector<SimPart> parts;

  Bin() {
    scenery.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.6, 0.6, 0.01})),
                       Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.005)), -2});
    gripper.kind = grasp::GripperKind::kParallel;
    grasps = grasp::GenerateGrasps(*part, gripper.parallel);
  }
  void Lay(double x, double y, PartPlace place = PartPlace::kBin) {
    parts.push_back({Eigen::Isometry3d(Eigen::Translation3d(x, y, 0.01)), place});
  }
  LeftParts Explain(const std::vector<Eigen::Isometry3d>& reported) const {
    return ExplainLeftParts(parts, part, scenery, gripper, grasps, {}, {}, reported);
  }
};

TEST(LeftParts, AFreePartIsGraspableAndReportedOrNot) {
  Bin b;
  b.Lay(0, 0);
  b.Lay(0.2, 0, PartPlace::kTray);  // Not in the bin: not judged.
  const LeftParts unreported = b.Explain({});
  EXPECT_EQ(unreported.left, 1);
  EXPECT_EQ(unreported.graspable_unreported, 1);
  EXPECT_EQ(unreported.beyond_gripper, 0);
  ASSERT_EQ(unreported.Lines().size(), 1u);
  EXPECT_NE(unreported.Lines()[0].find("not among the parts recognition reported"), std::string::npos);
  // Reported a few millimetres off: the same part.
  const LeftParts reported = b.Explain({Eigen::Isometry3d(Eigen::Translation3d(0.004, -0.003, 0.011))});
  EXPECT_EQ(reported.graspable_reported, 1);
  EXPECT_EQ(reported.graspable_unreported, 0);
  ASSERT_EQ(reported.Lines().size(), 1u);
  EXPECT_EQ(reported.Lines()[0].find("not among"), std::string::npos);
  // A report of a part elsewhere is not this one.
  EXPECT_EQ(b.Explain({Eigen::Isometry3d(Eigen::Translation3d(0.1, 0, 0.01))}).graspable_unreported, 1);
}

TEST(LeftParts, PartsUnderACoverOrPackedTightAreBeyondTheGripper) {
  Bin covered;
  covered.Lay(0, 0);
  covered.scenery.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.2, 0.2, 0.01})),
                             Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.03)), -2});
  const LeftParts c = covered.Explain({});
  EXPECT_EQ(c.beyond_gripper, 1);
  EXPECT_EQ(c.graspable_reported + c.graspable_unreported, 0);
  ASSERT_EQ(c.Lines().size(), 1u);
  EXPECT_NE(c.Lines()[0].find("no grasp of the gripper"), std::string::npos);
  // Nine parts packed 1 mm apart in a 3 x 3 grid: no finger fits beside any of them, along
  // either side; a tenth lies alone.
  Bin grid;
  for (int i = -1; i <= 1; ++i) {
    for (int j = -1; j <= 1; ++j) grid.Lay(0.061 * i, 0.031 * j);
  }
  grid.Lay(0.2, 0.15);
  const LeftParts g = grid.Explain({});
  EXPECT_EQ(g.left, 10);
  EXPECT_EQ(g.beyond_gripper, 9);
  EXPECT_EQ(g.graspable_unreported, 1);
  // The empty bin has nothing to explain; an empty mesh is refused.
  EXPECT_TRUE(Bin().Explain({}).Lines().empty());
  Bin bad;
  bad.Lay(0, 0);
  EXPECT_THROW((void)ExplainLeftParts(bad.parts, std::make_shared<geometry::TriangleMesh>(), bad.scenery, bad.gripper,
                                      bad.grasps, {}, {}, {}),
               geometry::GeometryError);
}

}  // namespace
}  // namespace binpick::sim
