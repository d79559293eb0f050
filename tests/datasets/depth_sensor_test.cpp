#include "binpick/datasets/depth_sensor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "binpick/datasets/generate.h"
#include "binpick/datasets/scenes.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"

namespace binpick::datasets {
namespace {

using geometry::TriangleMesh;

const std::string kPart = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_04.stl";

Camera LookingDown(const std::string& preset, double height) {
  return CameraAbove(CameraPreset(preset), height);
}

// A 2 m square plate, 30 degrees about x, its centre 1 m in front of the camera: every pixel's
// depth follows from the plane equation alone.
TEST(DepthSensor, TiltedPlaneDepthWithinATenthOfAMillimetre) {
  Camera camera = CameraPreset("vga");
  camera.X_WS = Eigen::Isometry3d::Identity();
  SceneObject plate;
  plate.mesh = std::make_shared<TriangleMesh>(BoxMesh({2.0, 2.0, 0.001}));
  plate.X_WO = Eigen::Translation3d(0, 0, 1.0) * Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitX());
  // The camera-facing surface is the box's -z face, 0.5 mm in front of the centre.
  const Eigen::Vector3d n = plate.X_WO.linear() * Eigen::Vector3d::UnitZ();
  const double d = n.dot(plate.X_WO * Eigen::Vector3d(0, 0, -0.0005));
  const DepthSensor sensor({plate});
  const SensorFrame frame = sensor.Render(camera, SensorArtefacts{});
  double worst = 0;
  int valid = 0;
  for (int v = 0; v < camera.K.height; ++v) {
    for (int u = 0; u < camera.K.width; ++u) {
      const float z = frame.depth.at(u, v);
      if (z == 0.0f) continue;
      ++valid;
      const Eigen::Vector3d ray((u - camera.K.cx) / camera.K.fx, (v - camera.K.cy) / camera.K.fy, 1);
      worst = std::max(worst, std::abs(z - d / n.dot(ray)));
    }
  }
  EXPECT_EQ(valid, camera.K.width * camera.K.height);
  EXPECT_LT(worst, 1e-4);
  // Normals face the camera.
  EXPECT_LT(frame.normals_S[240 * 640 + 320].dot(Eigen::Vector3f(0, 0, 1)), -0.8f);
}

TEST(DepthSensor, ArtefactsAreDeterministicAndBehaveAsConfigured) {
  const auto mesh = std::make_shared<TriangleMesh>(geometry::LoadMesh(kPart, geometry::LengthUnit::kMillimetre));
  std::vector<SceneObject> scene = BinObjects(BinSpec{});
  scene.push_back({mesh, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.05)), 0});
  const DepthSensor sensor(scene);
  const Camera camera = LookingDown("vga", 0.8);
  const SensorFrame ideal = sensor.Render(camera, SensorArtefacts{});
  const SensorFrame a = sensor.Render(camera, SensorArtefacts::Typical(5));
  const SensorFrame b = sensor.Render(camera, SensorArtefacts::Typical(5));
  const SensorFrame c = sensor.Render(camera, SensorArtefacts::Typical(6));
  EXPECT_EQ(a.depth.depth, b.depth.depth);
  EXPECT_NE(a.depth.depth, c.depth.depth);
  EXPECT_LT(a.depth.CountValid(), ideal.depth.CountValid()) << "shadow and grazing drop pixels";
  // Noise: the floor at 0.795 m has sigma 0.15 + 0.3 * 0.63 = 0.34 mm; quantised to 0.1 mm.
  double sum = 0, sum2 = 0;
  int n = 0;
  for (std::size_t i = 0; i < a.depth.depth.size(); ++i) {
    if (a.labels[i] != -2 || a.depth.depth[i] == 0 || ideal.depth.depth[i] == 0) continue;
    if (a.normals_S[i].z() > -0.999f) continue;  // Floor only: normal straight at the camera.
    const double e = a.depth.depth[i] - ideal.depth.depth[i];
    sum += e;
    sum2 += e * e;
    ++n;
    EXPECT_NEAR(std::round(a.depth.depth[i] / 1e-4) * 1e-4, a.depth.depth[i], 1e-6);
  }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.15e-3 + 0.3e-3 * 0.795 * 0.795, 0.05e-3);
  EXPECT_NEAR(sum / n, 0.0, 0.03e-3);
  // Labels ignore artefacts.
  EXPECT_EQ(a.labels, ideal.labels);
  // The tiles are traced in parallel: the same frame for any thread count.
  for (const int threads : {1, 8}) {
    SetThreadCount(threads);
    const SensorFrame again = sensor.Render(camera, SensorArtefacts::Typical(5));
    EXPECT_EQ(again.depth.depth, a.depth.depth) << threads << " threads";
    EXPECT_EQ(again.labels, a.labels) << threads << " threads";
  }
  SetThreadCount(0);
}

TEST(DepthSensor, ProjectorShadowFallsBesideAnObject) {
  // A tall box on a floor: with the projector 0.075 m to the camera's +x, the floor just beside
  // the box on the -x side is in shadow... of the box, as seen from the projector.
  SceneObject floor{std::make_shared<TriangleMesh>(BoxMesh({1, 1, 0.01})),
                    Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.005)), -2};
  SceneObject box{std::make_shared<TriangleMesh>(BoxMesh({0.05, 0.05, 0.2})),
                  Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.1)), 0};
  const DepthSensor sensor({floor, box});
  const Camera camera = LookingDown("vga", 0.8);
  SensorArtefacts shadow;
  shadow.projector_shadow = true;
  const SensorFrame with = sensor.Render(camera, shadow);
  const SensorFrame without = sensor.Render(camera, SensorArtefacts{});
  // Pixels on the floor 1 cm beyond the box's -x edge and 1 cm beyond its +x edge.
  const auto pixel = [&](double x) {
    const Eigen::Vector2d uv = camera.K.Project(camera.X_WS.inverse() * Eigen::Vector3d(x, 0, 0));
    return static_cast<std::size_t>(std::lround(uv.y())) * camera.K.width + std::lround(uv.x());
  };
  EXPECT_GT(without.depth.depth[pixel(-0.035)], 0.0f);
  EXPECT_EQ(with.depth.depth[pixel(-0.035)], 0.0f) << "shadowed from the projector at +x";
  EXPECT_GT(with.depth.depth[pixel(0.035)], 0.0f);
}

TEST(DepthSensor, BareTraceMatchesTheIdealDepth) {
  SceneObject plate{std::make_shared<TriangleMesh>(BoxMesh({2, 2, 0.01})), Eigen::Isometry3d::Identity(), 0};
  const DepthSensor sensor({plate});
  const Camera camera = LookingDown("vga", 1.0);
  std::vector<float> bare;
  sensor.TraceBare(camera, bare);
  EXPECT_EQ(bare, sensor.Render(camera, SensorArtefacts{}).depth.depth);
}

TEST(DepthSensor, BadInput) {
  EXPECT_THROW(DepthSensor({SceneObject{}}), geometry::GeometryError);
  const DepthSensor sensor(std::vector<SceneObject>{});
  Camera camera = CameraPreset("vga");
  camera.near_m = 2.0;
  camera.far_m = 1.0;
  EXPECT_THROW((void)sensor.Render(camera, SensorArtefacts{}), geometry::GeometryError);
  SensorArtefacts bad;
  bad.max_incidence_deg = 120;
  EXPECT_THROW((void)sensor.Render(CameraPreset("vga"), bad), geometry::GeometryError);
  try {
    CameraPreset("kinect9");
    FAIL();
  } catch (const geometry::GeometryError& e) {
    EXPECT_STREQ(e.what(), "unknown camera preset \"kinect9\" (known: industrial_sxga, vga)");
  }
  EXPECT_THROW((void)sensor.RenderAlone(3, CameraPreset("vga")), geometry::GeometryError);
}

TEST(GroundTruth, PartHalfHiddenBehindABoxHasVisibFractOneHalf) {
  const auto mesh = std::make_shared<TriangleMesh>(geometry::LoadMesh(kPart, geometry::LengthUnit::kMillimetre));
  const Camera camera = LookingDown("industrial_sxga", 1.0);
  // The part lying on its side on a floor, alone first: find the image column that splits its
  // silhouette into two equal halves.
  SceneObject part{mesh, Eigen::Translation3d(0.01, 0.005, 0.02) *
                             Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()), 0};
  SceneObject floor{std::make_shared<TriangleMesh>(BoxMesh({1, 1, 0.01})),
                    Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.005)), -2};
  const auto alone = DepthSensor({part, floor}).RenderAlone(0, camera);
  std::vector<int> per_column(camera.K.width, 0);
  int total = 0;
  for (int v = 0; v < camera.K.height; ++v) {
    for (int u = 0; u < camera.K.width; ++u) {
      per_column[u] += alone[static_cast<std::size_t>(v) * camera.K.width + u];
    }
  }
  for (int c : per_column) total += c;
  ASSERT_GT(total, 1000);
  int u_half = 0;
  for (int acc = 0; acc + per_column[u_half] <= total / 2; ++u_half) acc += per_column[u_half];
  // A box 0.3 m above the floor whose +x face projects onto that column: everything left of it
  // is hidden.
  const double depth_box = 1.0 - 0.3;
  const double x_edge = (u_half - camera.K.cx) / camera.K.fx * depth_box;
  SceneObject occluder{std::make_shared<TriangleMesh>(BoxMesh({0.4, 0.4, 0.01})),
                       Eigen::Isometry3d(Eigen::Translation3d(x_edge - 0.2, 0, 0.3 + 0.005)), -3};
  const std::vector<SceneObject> scene{part, floor, occluder};
  const DepthSensor sensor(scene);
  const SensorFrame frame = sensor.Render(camera, SensorArtefacts{});
  const BopImage gt = GroundTruth(sensor, scene, camera, frame, 1);
  ASSERT_EQ(gt.gt_info.size(), 1u);
  EXPECT_NEAR(gt.gt_info[0].visib_fract, 0.5, 0.02);
  EXPECT_EQ(gt.gt_info[0].px_count_all, total);
  EXPECT_LT(gt.gt_info[0].bbox_visib[2], gt.gt_info[0].bbox_obj[2]);
  // The GT pose is the part in the camera frame.
  EXPECT_TRUE(gt.gt[0].X_CO.isApprox(camera.X_WS.inverse() * part.X_WO, 1e-12));
}

}  // namespace
}  // namespace binpick::datasets

namespace binpick::datasets {
namespace {

TEST(Pallet, PartsStandOnThePalletOnAGridWithBoundedErrors) {
  const auto part = geometry::LoadMesh(std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_25.stl",
                                       geometry::LengthUnit::kMillimetre);
  PalletOptions options;
  options.rows = 3;
  options.cols = 4;
  options.seed = 8;
  const PileResult pallet = MakePallet(part, MakeCollisionModel(part), options);
  ASSERT_EQ(pallet.X_WO.size(), 12u);
  const Eigen::Matrix3d R0 = pallet.X_WO[0].linear();
  for (std::size_t i = 0; i < pallet.X_WO.size(); ++i) {
    const auto box = part.Transformed(pallet.X_WO[i]).BoundingBox();
    EXPECT_NEAR(box.min().z(), 0.0, 1e-12) << "stands on the pallet top";
    // Same resting face for all: the rotations differ by a yaw of at most 2 x 3 degrees.
    const Eigen::AngleAxisd relative(R0.transpose() * pallet.X_WO[i].linear());
    EXPECT_LT(relative.angle(), 6.01 * M_PI / 180.0);
    if (relative.angle() > 1e-6) {  // (The first part's own axis is arbitrary.)
      EXPECT_GT(std::abs(relative.axis().dot(R0.transpose() * Eigen::Vector3d::UnitZ())), 0.999)
          << "about the vertical";
    }
  }
  EXPECT_EQ(MaxInterpenetration(part, pallet.X_WO), 0.0) << "the clearance keeps parts apart";
  EXPECT_THROW(MakePallet(part, MakeCollisionModel(part), PalletOptions{0, 3}), geometry::GeometryError);
}

TEST(Scenes, InterpenetrationMeasureSeesOverlaps) {
  const auto part = geometry::LoadMesh(std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_25.stl",
                                       geometry::LengthUnit::kMillimetre);
  const double width = part.BoundingBox().sizes().x();
  for (double overlap : {0.0005, 0.002}) {
    const Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
    const Eigen::Isometry3d b(Eigen::Translation3d(width - overlap, 0, 0));
    EXPECT_NEAR(MaxInterpenetration(part, {a, b}), overlap, 0.0002) << overlap;
  }
  const Eigen::Isometry3d far(Eigen::Translation3d(width + 0.01, 0, 0));
  EXPECT_EQ(MaxInterpenetration(part, {Eigen::Isometry3d::Identity(), far}), 0.0);
  EXPECT_NEAR(MeanLayerCount(part, {Eigen::Isometry3d::Identity(), far}), 1.0, 1e-12);
  EXPECT_NEAR(MeanLayerCount(part, {Eigen::Isometry3d::Identity(),
                                    Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.05))}),
              2.0, 1e-12);
}

}  // namespace
}  // namespace binpick::datasets
