#include "binpick/evaluation/grasp_evaluation.h"

#include <cmath>

#include <gtest/gtest.h>

#include "binpick/datasets/scenes.h"
#include "binpick/module/spec/error.h"

namespace binpick::evaluation {
namespace {

// A 60 x 30 x 20 mm part lying on a floor (z up, the floor's top at z = 0).
struct Cell {
  std::vector<datasets::SceneObject> objects;
  Cell() {
    objects.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.06, 0.03, 0.02})), Pose({0, 0, 0.01}), 0});
    objects.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.4, 0.4, 0.01})), Pose({0, 0, -0.005}), -1});
  }
  static Eigen::Isometry3d Pose(const Eigen::Vector3d& t) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = t;
    return X;
  }
};

// From above (z_G = -z_W), closing at `angle` from the world's y axis, the TCP at `tcp`.
Eigen::Isometry3d TopGrasp(const Eigen::Vector3d& tcp, double angle = 0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d x(-std::sin(angle), std::cos(angle), 0), z(0, 0, -1);
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = tcp;
  return X;
}

const grasp::ParallelGripper kGripper;

TEST(GraspEvaluation, AGraspAcrossTheWidthFromAboveHolds) {
  const Cell cell;
  const GraspEvaluator eval(cell.objects);
  const GraspOutcome o = eval.Parallel(0, TopGrasp({0, 0, 0.015}), 0.04, kGripper);
  EXPECT_TRUE(o.success) << o.reason;
  // Along the length too (60 mm within the 85 mm stroke).
  EXPECT_TRUE(eval.Parallel(0, TopGrasp({0, 0, 0.015}, M_PI / 2), 0.07, kGripper).success);
}

TEST(GraspEvaluation, ADiagonalClosingSlipsOutOfTheFrictionCone) {
  const Cell cell;
  const GraspOutcome o = GraspEvaluator(cell.objects).Parallel(0, TopGrasp({0, 0, 0.015}, M_PI / 4), 0.08, kGripper);
  EXPECT_FALSE(o.success);
  EXPECT_EQ(o.reason, "outside the friction cone");
  // With mu = 1.1 the 45-degree push is inside the cone.
  EXPECT_TRUE(GraspEvaluator(cell.objects).Parallel(0, TopGrasp({0, 0, 0.015}, M_PI / 4), 0.08, kGripper, 1.1).success);
}

TEST(GraspEvaluation, MissingThePartOrHittingTheFloorOrANeighbourFails) {
  Cell cell;
  const GraspEvaluator eval(cell.objects);
  EXPECT_EQ(eval.Parallel(0, TopGrasp({0.1, 0, 0.015}), 0.04, kGripper).reason, "no contact on the target");
  // The TCP 2 mm above the floor puts the fingertips into it.
  EXPECT_EQ(eval.Parallel(0, TopGrasp({0, 0, 0.002}), 0.04, kGripper).reason, "the open gripper touches the scenery (object 1)");
  // A neighbour 3 mm beside the part's long side is where a finger comes down.
  cell.objects.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.06, 0.03, 0.02})), Cell::Pose({0, 0.033, 0.01}), 1});
  const GraspOutcome o = GraspEvaluator(cell.objects).Parallel(0, TopGrasp({0, 0, 0.015}), 0.04, kGripper);
  EXPECT_FALSE(o.success);
  EXPECT_EQ(o.reason, "the open gripper touches another part (object 2)");
}

TEST(GraspEvaluation, SuctionHoldsOnAFaceNotOverItsEdge) {
  Cell cell;
  const GraspEvaluator eval(cell.objects);
  const grasp::SuctionGripper cup;
  EXPECT_TRUE(eval.Suction(0, TopGrasp({0, 0, 0.02}), cup).success);
  EXPECT_EQ(eval.Suction(0, TopGrasp({0.025, 0, 0.02}), cup).reason, "the cup is not on a flat patch");
  EXPECT_EQ(eval.Suction(0, TopGrasp({0, 0, 0.025}), cup).reason, "the cup is not on a flat patch");  // 5 mm above it.
  // A tall neighbour where the cup's body comes down.
  cell.objects.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.02, 0.02, 0.1})), Cell::Pose({0.025, 0, 0.05}), 1});
  EXPECT_EQ(GraspEvaluator(cell.objects).Suction(0, TopGrasp({0, 0, 0.02}), cup).reason, "the cup's body touches another part (object 2)");
}

TEST(GraspEvaluation, TheScorerJudgesEachGraspOnTheNearestTruePart) {
  Cell cell;
  // A second part 100 mm along x; both share one mesh, as a pile's parts do.
  cell.objects.insert(cell.objects.begin() + 1, datasets::SceneObject{cell.objects[0].mesh, Cell::Pose({0.1, 0, 0.01}), 1});
  GraspScorer scorer(cell.objects[0].mesh);
  const grasp::Gripper parallel{"2f85", grasp::GripperKind::kParallel, {}, {}};
  // Detected 2 mm off the second part; its grasp there holds. Then one over the first part's
  // edge (no contact), then a detection where no part is.
  std::vector<OfferedGrasp> offered{{Cell::Pose({0.102, 0, 0.01}), TopGrasp({0.1, 0, 0.015}), 0.04},
                                    {Cell::Pose({0, 0, 0.01}), TopGrasp({0.05, 0, 0.015}), 0.04},
                                    {Cell::Pose({0.3, 0.3, 0.01}), TopGrasp({0.3, 0.3, 0.015}), 0.04}};
  scorer.AddImage(cell.objects, offered, parallel);
  scorer.AddImage(cell.objects, {}, parallel);  // Nothing offered: counted, not judged.
  std::swap(offered[0], offered[1]);
  scorer.AddImage(cell.objects, offered, parallel);
  const GraspSummary& s = scorer.summary();
  EXPECT_EQ(s.images, 3);
  EXPECT_EQ(s.offered, 2);
  EXPECT_EQ(s.top1_ok, 1);
  EXPECT_EQ(s.top5_slots, 6);
  EXPECT_EQ(s.top5_ok, 2);
  EXPECT_DOUBLE_EQ(s.top1(), 0.5);
  EXPECT_EQ(s.failures.at("no contact on the target"), 2);
  EXPECT_EQ(s.failures.at("no true part there"), 2);
  EXPECT_THROW(GraspScorer(nullptr), std::exception);
}

TEST(GraspEvaluation, ATargetOutOfRangeIsAClearError) {
  const Cell cell;
  EXPECT_THROW((void)GraspEvaluator(cell.objects).Parallel(5, TopGrasp({0, 0, 0.015}), 0.04, kGripper), spec::SpecError);
  EXPECT_THROW(GraspEvaluator({datasets::SceneObject{}}), std::exception);
}

}  // namespace
}  // namespace binpick::evaluation
