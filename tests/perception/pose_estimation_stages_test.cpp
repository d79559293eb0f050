// The pose estimator's stages one by one, on small inputs (perception/pose_estimation/).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/datasets/generate.h"
#include "binpick/datasets/scenes.h"
#include "binpick/perception/internal/pose_estimator.h"
#include "binpick/perception/pose_estimation.h"
#include "binpick/perception/pose_estimation/detection_run.h"

namespace binpick::perception::internal {
namespace {

const Eigen::Vector3f kUp = Eigen::Vector3f::UnitZ();

// A 60 x 40 x 20 mm box lying on a floor (or tilted by `tilt` about a diagonal of its base,
// held above the floor), seen from 0.5 m straight above by the VGA preset, without sensor
// artefacts: the frame, the box and its pose in the sensor frame.
struct BoxScene {
  geometry::TriangleMesh box = datasets::BoxMesh({0.06, 0.04, 0.02});
  DepthFrame frame;
  Eigen::Isometry3d X_SO;
};

BoxScene MakeBoxScene(double tilt = 0) {
  BoxScene s;
  const Eigen::Isometry3d X_WO = Eigen::Translation3d(0.01, -0.01, 0.01 + 0.03 * std::sin(tilt)) *
                                 Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(tilt, Eigen::Vector3d(1, 1, 0).normalized());
  const std::vector<datasets::SceneObject> scene{
      {std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.5, 0.5, 0.01})), Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.005)), -2},
      {std::make_shared<geometry::TriangleMesh>(s.box), X_WO, 0}};
  const datasets::Camera camera = datasets::CameraAbove(datasets::CameraPreset("vga"), 0.5);
  const datasets::DepthSensor sensor(scene);
  s.frame.depth = sensor.Render(camera, datasets::SensorArtefacts{}).depth;
  s.frame.K = camera.K;
  s.X_SO = camera.X_WS.inverse() * X_WO;
  return s;
}

TEST(PoseStages, VoxelDownsampleAveragesEachCellAndDropsCancellingNormals) {
  const std::vector<OrientedPoint> in{{{0.001f, 0.001f, 0}, kUp},  {{0.003f, 0.001f, 0}, kUp},
                                      {{0.011f, 0.001f, 0}, kUp},  {{0.012f, 0.002f, 0}, -kUp},
                                      {{0.021f, 0.001f, 0}, kUp}};
  const std::vector<OrientedPoint> out = VoxelDownsample(in, 0.01f);
  ASSERT_EQ(out.size(), 2u);  // The cell at x = 0.01 holds opposite normals: an edge.
  EXPECT_NEAR(out[0].p.x(), 0.002f, 1e-7f);
  EXPECT_NEAR(out[1].p.x(), 0.021f, 1e-7f);
  EXPECT_TRUE(out[0].n.isApprox(kUp));
  EXPECT_EQ(VoxelDownsample({}, 0.01f).size(), 0u);
}

TEST(PoseStages, FitRegionFindsTheLeastAreaRectangle) {
  // A 40 x 20 mm rectangle of points turned 30 degrees in the plane z = 0.1.
  std::vector<Eigen::Vector3f> points;
  const Eigen::Matrix3f R = Eigen::AngleAxisf(static_cast<float>(M_PI / 6), kUp).toRotationMatrix();
  for (float x = -0.02f; x <= 0.02f + 1e-6f; x += 0.001f) {
    for (float y = -0.01f; y <= 0.01f + 1e-6f; y += 0.001f) points.push_back(R * Eigen::Vector3f(x, y, 0) + Eigen::Vector3f(0.05f, 0, 0.1f));
  }
  const PlanarRegion r = FitRegion(points, kUp);
  EXPECT_NEAR(r.length, 0.04f, 1e-3f);
  EXPECT_NEAR(r.width, 0.02f, 1e-3f);
  EXPECT_NEAR(std::abs(r.F.linear().col(0).dot(R.col(0))), 1.0f, 1e-3f);  // x along the long side.
  EXPECT_TRUE(r.F.translation().isApprox(Eigen::Vector3f(0.05f, 0, 0.1f), 1e-3f));
  EXPECT_TRUE(r.F.linear().col(2).isApprox(kUp));
}

TEST(PoseStages, ModelFacesAreABoxsSixSides) {
  const PoseEstimator estimator(datasets::BoxMesh({0.06, 0.04, 0.02}));
  const std::vector<PlanarRegion>& faces = estimator.impl().faces;
  ASSERT_EQ(faces.size(), 6u);
  EXPECT_NEAR(faces[0].length, 0.06f, 0.004f);  // Most samples first: the 60 x 40 faces.
  EXPECT_NEAR(faces[0].width, 0.04f, 0.004f);
  EXPECT_NEAR(faces[5].length * faces[5].width, 0.04f * 0.02f, 2e-4f);
}

TEST(PoseStages, DominantPlaneFindsTheFloorOnlyWhenItHoldsMostPoints) {
  std::vector<OrientedPoint> points;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) points.push_back({{0.005f * i, 0.005f * j, 0.3f}, -kUp});
  }
  for (int i = 0; i < 200; ++i) points.push_back({{0.01f * (i % 10), 0.01f * (i / 10), 0.25f - 0.001f * (i % 7)}, Eigen::Vector3f::UnitX()});
  const std::optional<OrientedPoint> floor = DominantPlane(points, 0.003f);
  ASSERT_TRUE(floor.has_value());
  EXPECT_NEAR(floor->p.z(), 0.3f, 1e-6f);
  EXPECT_EQ(WithoutPlane(points, *floor, 0.003f).size(), 200u);
  // The same clutter with a tenth of the floor: no plane holds 40%.
  std::vector<OrientedPoint> sparse(points.begin(), points.begin() + 90);
  sparse.insert(sparse.end(), points.begin() + 900, points.end());
  EXPECT_FALSE(DominantPlane(sparse, 0.003f).has_value());
}

TEST(PoseStages, SceneSamplingAndPlanarRegionsSeeTheBoxTopAndTheFloor) {
  const BoxScene s = MakeBoxScene();
  const std::vector<OrientedPoint> points = SceneFromDepth(s.frame, 0.002f, 2);
  ASSERT_GT(points.size(), 10000u);
  for (std::size_t i = 0; i < points.size(); i += 97) EXPECT_LT(points[i].n.z(), -0.99f);  // Facing the camera.
  const std::vector<CoplanarGroup> regions = PlanarRegions(points, s.frame.K, 2, 0.002f, 10);
  ASSERT_GE(regions.size(), 2u);
  // The box's top: 60 x 40 mm at 0.48 m.
  bool top = false;
  for (const CoplanarGroup& g : regions) {
    std::vector<Eigen::Vector3f> p;
    for (std::size_t i : g.points) p.push_back(points[i].p);
    const PlanarRegion r = FitRegion(p, -kUp);
    if (std::abs(r.F.translation().z() - 0.48f) < 0.002f) {
      top = true;
      EXPECT_NEAR(r.length, 0.06f, 0.004f);
      EXPECT_NEAR(r.width, 0.04f, 0.004f);
    }
  }
  EXPECT_TRUE(top);
  // The outline: the box's rim, where the floor lies 20 mm behind.
  const std::vector<OrientedPoint> outline = SceneBoundary(s.frame, 2, 0.01f, 0.003f);
  ASSERT_GT(outline.size(), 20u);
  for (const OrientedPoint& q : outline) EXPECT_NEAR(q.p.z(), 0.48f, 0.002f);
}

TEST(PoseStages, RenderingAndVerificationConfirmTheTruePoseAndNotAShiftedOne) {
  const BoxScene s = MakeBoxScene();
  const PoseEstimator estimator(s.box);
  const PoseEstimator::Impl& m = estimator.impl();
  const Eigen::Isometry3f X = s.X_SO.cast<float>();
  const Rendering r = m.Render(X, s.frame.K);
  const Eigen::Vector2d centre = s.frame.K.Project(s.X_SO.translation());
  const float z = r.At(static_cast<int>(std::lround(centre.x())), static_cast<int>(std::lround(centre.y())));
  EXPECT_NEAR(z, 0.48f, 1e-4f);  // The top face, 20 mm above the floor at 0.5 m.
  const std::vector<OrientedPoint> fine = VoxelDownsample(m.ScenePoints(s.frame), m.FineVoxel());
  const SpatialHash hash = m.FineIndex(fine);
  const SceneView view{&s.frame, &fine, &hash, m.Band(), Nearest(s.frame)};
  const Verified truth = m.Verify(view, X, 0);
  EXPECT_GT(truth.det.confidence, 0.9);
  EXPECT_GT(truth.explained.size(), 1000u);
  const Eigen::Isometry3f shifted = Eigen::Translation3f(0.03f, 0, 0) * X;
  EXPECT_LT(m.Verify(view, shifted, 0).det.confidence, 0.5);
  EXPECT_GT(m.Look(s.frame, X, m.Band()), 0.9);
  EXPECT_LT(m.Look(s.frame, shifted, m.Band()), 0.5);
}

// Tilted, so that three faces pin the pose (a box seen face-on leaves ICP loose across the line
// of sight: the outline alignment's job).
TEST(PoseStages, RefinementTakesAPerturbedPoseBackAndOutlineAlignmentKeepsIt) {
  const BoxScene s = MakeBoxScene(0.6);
  const PoseEstimator estimator(s.box);
  const PoseEstimator::Impl& m = estimator.impl();
  const std::vector<OrientedPoint> fine = VoxelDownsample(m.ScenePoints(s.frame), m.FineVoxel());
  const SpatialHash hash = m.FineIndex(fine);
  const SceneView view{&s.frame, &fine, &hash, m.Band(), Nearest(s.frame)};
  const Eigen::Isometry3f X = s.X_SO.cast<float>();
  const Eigen::Isometry3f start = Eigen::Translation3f(0.002f, -0.001f, 0.003f) * X *
                                  Eigen::AngleAxisf(0.05f, Eigen::Vector3f(1, 1, 0).normalized());
  const Eigen::Isometry3f refined = m.Icp(view, start, m.params.icp_iterations);
  EXPECT_LT((refined.translation() - X.translation()).norm(), 0.0015f);
  EXPECT_LT(RotationAngle(refined.linear(), X.linear()), 0.02);
  Detection d = m.Verify(view, refined, 0).det;
  const double before = d.surface * d.outline;
  m.Polish(view, d, m.Render(refined, s.frame.K));
  EXPECT_GE(d.surface * d.outline, before);
}

TEST(PoseStages, BoxTurnsAreTheHalfTurnsOfABoxOfThreeExtents) {
  const PoseEstimator estimator(datasets::BoxMesh({0.06, 0.04, 0.02}));
  const PoseEstimator::Impl& m = estimator.impl();
  const std::vector<Eigen::Isometry3f> turns = BoxTurns(m.dense_model);
  ASSERT_EQ(turns.size(), 3u);  // Half turns about x, y and z; no extents equal.
  for (const auto& T : turns) EXPECT_NEAR(RotationAngle(T.linear(), Eigen::Matrix3f::Identity()), M_PI, 1e-3);
  // A plain box maps onto itself by each: the estimator keeps none (exact symmetries).
  EXPECT_TRUE(m.turns.empty());
}

TEST(PoseStages, VotesOnTheModelsOwnSurfaceFindItsPose) {
  const PoseEstimator estimator(datasets::BoxMesh({0.06, 0.04, 0.02}));
  const PoseEstimator::Impl& m = estimator.impl();
  // The model's own voting samples, moved: a scene that is the model at X.
  const Eigen::Isometry3f X = Eigen::Translation3f(0.1f, 0.05f, 0.5f) * Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized());
  std::vector<OrientedPoint> scene;
  for (const OrientedPoint& q : m.model) scene.push_back({X * q.p, X.linear() * q.n});
  const SpatialHash scene_hash(Positions(scene), static_cast<float>(m.diameter) / 2);
  const std::vector<OrientedPoint> boundary;
  const SpatialHash boundary_hash(Positions(boundary), static_cast<float>(m.diameter) / 2);
  std::vector<std::size_t> references;
  for (std::size_t i = 0; i < scene.size(); i += 5) references.push_back(i);
  const std::vector<Hypothesis> hypotheses =
      CastVotes(m, {&scene, &scene_hash, &boundary, &boundary_hash}, references, ~0u, spec::StopCondition{});
  ASSERT_FALSE(hypotheses.empty());
  for (std::size_t k = 1; k < hypotheses.size(); ++k) ASSERT_LT(hypotheses[k - 1].order, hypotheses[k].order);
  const std::vector<PoseCluster> clusters = ClusterPoses(m, hypotheses);
  ASSERT_FALSE(clusters.empty());
  // The strongest cluster is the pose or one of the box's symmetric poses: the centre is right
  // and each axis lies along one of the true axes.
  const Eigen::Isometry3f& best = clusters.front().X;
  EXPECT_LT((best * Eigen::Vector3f::Zero() - X.translation()).norm(), 0.1f * static_cast<float>(m.diameter));
  for (int a = 0; a < 3; ++a) EXPECT_GT(std::abs(best.linear().col(a).dot(X.linear().col(a))), 0.9f);
  for (std::size_t k = 1; k < clusters.size(); ++k) EXPECT_GE(clusters[k - 1].votes, clusters[k].votes);
}

TEST(PoseStages, TheTwinDecisionsCertaintyGrowsWithItsMargin) {
  EXPECT_DOUBLE_EQ(EvidenceCertainty(10, 10), 0.5);
  EXPECT_DOUBLE_EQ(EvidenceCertainty(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(EvidenceCertainty(30, 10), 1.0);  // A margin of one half.
  EXPECT_NEAR(EvidenceCertainty(12, 8), 0.7, 1e-12);
  EXPECT_NEAR(EvidenceCertainty(-3, -1), 1.0, 1e-12);
}

}  // namespace
}  // namespace binpick::perception::internal
