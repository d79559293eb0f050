#include "binpick/evaluation/evaluation.h"

#include <gtest/gtest.h>

#include "binpick/datasets/scenes.h"

namespace binpick::evaluation {
namespace {

// Three instances of a 10 x 20 x 40 mm box, 0.5 m in front of a VGA camera.
struct Fixture {
  geometry::TriangleMesh box = datasets::BoxMesh({0.01, 0.02, 0.04});
  datasets::BopModelInfo info = datasets::ModelInfoOf(box, 1);
  datasets::BopImage image;
  Fixture() {
    image.K = {640, 480, 525, 525, 320, 240};
    for (int i = 0; i < 3; ++i) {
      datasets::BopGt gt;
      gt.obj_id = 1;
      gt.X_CO = Eigen::Translation3d(0.08 * (i - 1), 0, 0.5) * Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitX());
      image.gt.push_back(gt);
      datasets::BopGtInfo gi;
      gi.visib_fract = i == 2 ? 0.2 : 0.9;  // The third barely visible: not counted for recall.
      image.gt_info.push_back(gi);
    }
  }
};

TEST(PoseEvaluation, TruePosesScorePerfectly) {
  Fixture f;
  PoseEvaluator evaluator(f.box, f.info);
  evaluator.AddImage(f.image, {{0.9, f.image.gt[0].X_CO}, {0.8, f.image.gt[1].X_CO}, {0.7, f.image.gt[2].X_CO}});
  const EvaluationSummary s = evaluator.Summary();
  EXPECT_EQ(s.images, 1);
  EXPECT_DOUBLE_EQ(s.top1(), 1.0);
  EXPECT_EQ(s.top5_hits, 3);  // Two of five slots empty.
  EXPECT_EQ(s.top5_slots, 5);
  EXPECT_EQ(s.instances, 2);
  EXPECT_EQ(s.found, 2);
  EXPECT_DOUBLE_EQ(s.ar_mssd, 1.0);
  EXPECT_DOUBLE_EQ(s.ar_mspd, 1.0);
}

TEST(PoseEvaluation, ErrorsAreGradedByThreshold) {
  Fixture f;
  PoseEvaluator evaluator(f.box, f.info);
  // 2 mm off: pick grade. 4 mm off: not pick grade, found (below 0.1 x 45.8 mm), partly in AR.
  const Eigen::Isometry3d a = Eigen::Translation3d(0.002, 0, 0) * f.image.gt[0].X_CO;
  const Eigen::Isometry3d b = Eigen::Translation3d(0, 0.004, 0) * f.image.gt[1].X_CO;
  evaluator.AddImage(f.image, {{0.9, b}, {0.8, a}});
  const EvaluationSummary s = evaluator.Summary();
  EXPECT_EQ(s.top1_hits, 0);  // The best-scored one is 4 mm off.
  EXPECT_EQ(s.top5_hits, 1);
  EXPECT_EQ(s.found, 2);
  EXPECT_GT(s.ar_mssd, 0.7);
  EXPECT_LT(s.ar_mssd, 1.0);
}

TEST(PoseEvaluation, SymmetricTwinCountsOnlyWhenTheSymmetryIsDeclared) {
  Fixture f;
  const Eigen::Isometry3d flip(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));  // The box's 2-fold.
  const std::vector<PoseEstimate> twin{{0.9, f.image.gt[0].X_CO * flip}};
  PoseEvaluator plain(f.box, f.info);
  plain.AddImage(f.image, twin);
  EXPECT_EQ(plain.Summary().top1_hits, 0);
  datasets::BopModelInfo symmetric = f.info;
  symmetric.symmetries_discrete.push_back(flip);
  PoseEvaluator aware(f.box, symmetric);
  aware.AddImage(f.image, twin);
  EXPECT_EQ(aware.Summary().top1_hits, 1);
}

TEST(PoseEvaluation, NoEstimatesIsZeroNotACrash) {
  Fixture f;
  PoseEvaluator evaluator(f.box, f.info);
  evaluator.AddImage(f.image, {});
  EXPECT_EQ(evaluator.Summary().top1(), 0.0);
  EXPECT_EQ(evaluator.Summary().recall(), 0.0);
  EXPECT_THROW(PoseEvaluator(geometry::TriangleMesh{}, f.info), geometry::GeometryError);
}

}  // namespace
}  // namespace binpick::evaluation
