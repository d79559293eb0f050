#include "binpick/perception/pose_estimation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "binpick/datasets/generate.h"
#include "binpick/evaluation/metrics.h"
#include "binpick/datasets/scenes.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"

namespace binpick::perception {
namespace {

using datasets::SceneObject;

const std::string kPart = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_25.stl";

struct OnePartScene {
  geometry::TriangleMesh part;
  datasets::Camera camera;
  DepthFrame frame;
  Eigen::Isometry3d X_SO;
};

// One part lying on a floor, seen from 0.6 m by the VGA preset.
OnePartScene MakeOnePart(bool artefacts, bool with_part = true) {
  OnePartScene s;
  s.part = geometry::LoadMesh(kPart, geometry::LengthUnit::kMillimetre);
  const auto mesh = std::make_shared<geometry::TriangleMesh>(s.part);
  Eigen::Isometry3d X_WO = Eigen::Translation3d(0.01, -0.02, 0.0) *
                           Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
  X_WO.translation().z() -= s.part.Transformed(X_WO).BoundingBox().min().z();
  std::vector<SceneObject> scene{{std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.6, 0.6, 0.01})),
                                  Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.005)), -2}};
  if (with_part) scene.push_back({mesh, X_WO, 0});
  s.camera = datasets::CameraAbove(datasets::CameraPreset("vga"), 0.6);
  const datasets::DepthSensor sensor(scene);
  s.frame.depth = sensor.Render(s.camera, artefacts ? datasets::SensorArtefacts::Typical(4)
                                                    : datasets::SensorArtefacts{}).depth;
  s.frame.K = s.camera.K;
  s.X_SO = s.camera.X_WS.inverse() * X_WO;
  return s;
}

// An estimator of s's part with the parameters `change` makes (one step of Detect off, say).
template <typename Change>
PoseEstimator EstimatorWith(const OnePartScene& s, Change change) {
  PoseEstimationParams p;
  change(p);
  return PoseEstimator(s.part, p);
}

// Scene `index` of a generated bin dataset (30 parts, the default camera, artefacts on) and its
// frame, the projector included.
struct BinScene {
  geometry::TriangleMesh part;
  datasets::SyntheticScene scene;
  DepthFrame frame;
};

BinScene MakeBin(const std::string& part_path, std::uint64_t seed, int index) {
  datasets::GenerateOptions options;
  options.part_path = part_path;
  options.seed = seed;
  BinScene b;
  b.part = geometry::LoadMesh(part_path, options.unit);
  b.scene = datasets::MakeScene(b.part, datasets::MakeCollisionModel(b.part), options, index);
  b.frame = {b.scene.image.depth, b.scene.image.K, {}, Eigen::Isometry3d::Identity(), b.scene.image.p_CProjector};
  return b;
}

double Error(const OnePartScene& s, const Eigen::Isometry3d& X) {
  return evaluation::Mssd(X, s.X_SO, s.part.vertices, {Eigen::Isometry3d::Identity()});
}

TEST(PoseEstimation, FindsALonePartWithinAMillimetre) {
  for (bool artefacts : {false, true}) {
    SCOPED_TRACE(artefacts ? "artefacts on" : "ideal sensor");
    const OnePartScene s = MakeOnePart(artefacts);
    const PoseEstimator estimator(s.part);
    DetectStats stats;
    const auto detections = estimator.Detect(s.frame, 5, {}, &stats);
    ASSERT_FALSE(detections.empty());
    // Ideal depth: sub-millimetre. With noise (0.35 mm sigma at 0.6 m) and 0.1 mm quantisation:
    // within 2 mm, comfortably pick-grade (issue 4 asks for 3 mm).
    EXPECT_LT(Error(s, detections[0].X_SO), artefacts ? 0.002 : 0.001);
    EXPECT_GT(detections[0].confidence, 0.7);
    EXPECT_LE(detections[0].confidence, 1.0);
    EXPECT_GT(stats.scene_points, 100u);
    for (std::size_t i = 1; i < detections.size(); ++i) {
      EXPECT_LE(detections[i].confidence, detections[i - 1].confidence) << "best first";
    }
  }
}

// Nothing measured around the part (the floor lost, as in a projector's shadow or out of
// range): its outline cannot be judged, which is no evidence either way. It is found, at about
// half confidence.
TEST(PoseEstimation, APartWithNothingMeasuredAroundItIsFoundAtHalfConfidence) {
  OnePartScene s = MakeOnePart(false);
  int blanked = 0;
  for (int v = 0; v < s.frame.depth.height; ++v) {
    for (int u = 0; u < s.frame.depth.width; ++u) {
      float& d = s.frame.depth.at(u, v);
      if (d > 0.595f) {  // The floor (0.6 m below the camera); the part is nearer.
        d = 0;
        ++blanked;
      }
    }
  }
  ASSERT_GT(blanked, s.frame.depth.width * s.frame.depth.height / 2);
  const PoseEstimator estimator(s.part);
  const auto detections = estimator.Detect(s.frame, 1);
  ASSERT_FALSE(detections.empty());
  EXPECT_LT(Error(s, detections[0].X_SO), 0.001);
  EXPECT_GT(detections[0].confidence, 0.3);
  // Hardly any edge pixel judged: the outline is made up with halves (a verdict on the one or
  // two judged pixels alone, as before, swung it to 0 or 1).
  EXPECT_GT(detections[0].outline, 0.4);
  EXPECT_LT(detections[0].outline, 0.65);
}

// Where nothing is measured under the model, nothing confirms it: the surface term is the share
// of the whole silhouette interior. (Taken of the measured pixels only, a pose laid over a
// projector's shadow scored as high as the truth; in full bins such poses won.)
TEST(PoseEstimation, UnmeasuredPixelsUnderTheModelDoNotConfirmIt) {
  OnePartScene s = MakeOnePart(false);
  const PoseEstimator estimator(s.part);
  EXPECT_GT(estimator.Evaluate(s.frame, s.X_SO, /*refine=*/false).surface, 0.95);
  // The part's left half (its pixels: nearer than the floor, 0.6 m below the camera) lost.
  std::vector<int> columns;
  for (int v = 0; v < s.frame.depth.height; ++v) {
    for (int u = 0; u < s.frame.depth.width; ++u) {
      const float d = s.frame.depth.at(u, v);
      if (d > 0 && d < 0.595f) columns.push_back(u);
    }
  }
  ASSERT_GT(columns.size(), 1000u);
  std::nth_element(columns.begin(), columns.begin() + columns.size() / 2, columns.end());
  const int middle = columns[columns.size() / 2];
  for (int v = 0; v < s.frame.depth.height; ++v) {
    for (int u = 0; u < middle; ++u) {
      float& d = s.frame.depth.at(u, v);
      if (d > 0 && d < 0.595f) d = 0;
    }
  }
  const Detection half = estimator.Evaluate(s.frame, s.X_SO, /*refine=*/false);
  EXPECT_GT(half.surface, 0.4);
  EXPECT_LT(half.surface, 0.6);
}

// Evaluate scores a pose from elsewhere as Detect would: the truth high, a pose a few
// centimetres off low, refinement from a pose a little off back to the truth.
TEST(PoseEstimation, EvaluateScoresAGivenPose) {
  const OnePartScene s = MakeOnePart(true);
  const PoseEstimator estimator(s.part);
  const Detection truth = estimator.Evaluate(s.frame, s.X_SO, /*refine=*/false);
  EXPECT_GT(truth.confidence, 0.9);
  EXPECT_TRUE(truth.X_SO.isApprox(s.X_SO, 1e-5)) << "not refined: the pose as given";
  Eigen::Isometry3d off = s.X_SO;
  off.translation().x() += 0.03;
  EXPECT_LT(estimator.Evaluate(s.frame, off, false).confidence, 0.3);
  Eigen::Isometry3d near = s.X_SO * Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX());
  near.translation().y() += 0.002;
  const Detection refined = estimator.Evaluate(s.frame, near, /*refine=*/true);
  EXPECT_LT(Error(s, refined.X_SO), 0.002);
  EXPECT_GT(refined.confidence, 0.9);
  Eigen::Isometry3d behind = s.X_SO;
  behind.translation().z() = -s.X_SO.translation().z();
  EXPECT_EQ(estimator.Evaluate(s.frame, behind).confidence, 0.0) << "behind the camera: nothing to see";
  Eigen::Isometry3d nan = s.X_SO;
  nan.translation().z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)estimator.Evaluate(s.frame, nan), geometry::GeometryError);
  DepthFrame wrong = s.frame;
  wrong.K.width = 320;
  EXPECT_THROW((void)estimator.Evaluate(wrong, s.X_SO), geometry::GeometryError);
}

// The outline looks across the edge, far enough out that a pose a pixel off still finds what
// lies beyond the part. Here nothing is measured in a one-pixel band around the part (a
// projector's shadow all round), then the floor: a pose one pixel off keeps its outline.
// (It used to look two pixels along a slanted edge when across was unmeasured, land on the
// part itself, and call the edge flush: a good pose off by half a pixel lost half its
// confidence.)
TEST(PoseEstimation, APoseAPixelOffKeepsItsOutlineBesideAShadow) {
  OnePartScene s = MakeOnePart(false);
  geometry::DepthImage& depth = s.frame.depth;
  const auto part = [&](int u, int v) {
    return u >= 0 && v >= 0 && u < depth.width && v < depth.height && depth.at(u, v) > 0 && depth.at(u, v) < 0.595f;
  };
  std::vector<std::pair<int, int>> shadow;
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      if (part(u, v)) continue;
      bool near_part = false;
      for (int dv = -1; dv <= 1 && !near_part; ++dv) {
        for (int du = -1; du <= 1 && !near_part; ++du) near_part = part(u + du, v + dv);
      }
      if (near_part) shadow.push_back({u, v});
    }
  }
  ASSERT_GT(shadow.size(), 100u);
  for (const auto& [u, v] : shadow) depth.at(u, v) = 0;
  const PoseEstimator estimator(s.part);
  EXPECT_GT(estimator.Evaluate(s.frame, s.X_SO, false).outline, 0.95);
  const double pixel = s.X_SO.translation().z() / s.frame.K.fx;
  for (const Eigen::Vector3d& shift : {Eigen::Vector3d(pixel, 0, 0), Eigen::Vector3d(0, pixel, 0),
                                       Eigen::Vector3d(-pixel, pixel, 0)}) {
    Eigen::Isometry3d X = s.X_SO;
    X.translation() += shift;
    const Detection d = estimator.Evaluate(s.frame, X, false);
    EXPECT_GT(d.outline, 0.85) << "shifted by " << shift.transpose() / pixel << " px";
    EXPECT_GT(d.surface, 0.8);
  }
}

// A plain box lying flat right under the camera shows only its top face: every pair of its
// points is coplanar and none votes. Its outline, where the depth drops to the floor, does
// (surface-to-boundary pairs). So do the face starts, which lay the model's top face onto the
// measured one; without either the box is not found.
TEST(PoseEstimation, AFaceOnPartIsFoundByItsOutline) {
  const geometry::TriangleMesh box = datasets::BoxMesh({0.06, 0.04, 0.02});
  const Eigen::Isometry3d X_WO = Eigen::Translation3d(0.0, 0.0, 0.01) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  const std::vector<SceneObject> scene{
      {std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.6, 0.6, 0.01})),
       Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.005)), -2},
      {std::make_shared<geometry::TriangleMesh>(box), X_WO, 0}};
  const datasets::Camera camera = datasets::CameraAbove(datasets::CameraPreset("vga"), 0.6);
  const DepthFrame frame{datasets::DepthSensor(scene).Render(camera, datasets::SensorArtefacts::Typical(4)).depth,
                         camera.K, {}, Eigen::Isometry3d::Identity(), camera.p_SProjector};
  const Eigen::Isometry3d X_SO = camera.X_WS.inverse() * X_WO;
  // The box's own symmetries: half turns about its axes.
  std::vector<Eigen::Isometry3d> symmetries{Eigen::Isometry3d::Identity()};
  for (int axis = 0; axis < 3; ++axis) {
    symmetries.push_back(Eigen::Isometry3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::Unit(axis))));
  }
  const double diameter = box.Diameter();
  const auto best_error = [&](const std::vector<Detection>& detections) {
    double best = std::numeric_limits<double>::infinity();
    for (const Detection& d : detections) {
      if (d.confidence >= 0.5) best = std::min(best, evaluation::Mssd(d.X_SO, X_SO, box.vertices, symmetries));
    }
    return best;
  };
  const auto found = PoseEstimator(box).Detect(frame, 3);
  ASSERT_FALSE(found.empty());
  EXPECT_LT(best_error(found), 0.1 * diameter);
  PoseEstimationParams no_outline;
  no_outline.boundary_jump_ratio = 0;
  // Without the outline's votes the face starts (fewer found than asked) find it by its face;
  // without either, nothing does.
  EXPECT_LT(best_error(PoseEstimator(box, no_outline).Detect(frame, 3)), 0.1 * diameter);
  no_outline.face_starts_per_result = 0;
  EXPECT_GT(best_error(PoseEstimator(box, no_outline).Detect(frame, 3)), 0.1 * diameter);
}

// The turn test's turns are those of the model's principal box, each placed where the turned
// model overlays the model: obj_25 (67 x 43 x 43 mm with a cable gland at one end and a rocker
// switch on top) has the box's seven, and each turn maps its surface nearly onto itself. A
// plain box's turns are all its exact symmetries, so it has none.
TEST(PoseEstimation, TurnsAreTheNearSymmetriesOfThePrincipalBox) {
  const geometry::TriangleMesh part = geometry::LoadMesh(kPart, geometry::LengthUnit::kMillimetre);
  const PoseEstimator estimator(part);
  const std::vector<Eigen::Isometry3d> turns = estimator.turns();
  ASSERT_EQ(turns.size(), 7u) << "three half turns; two extents equal: two quarter turns, two diagonal half turns";
  const geometry::PointCloud surface = geometry::SampleSurface(part, 4000, 3);
  const double diameter = part.Diameter();
  // Mean distance from the turned samples (every tenth) to the nearest sample.
  const auto off_surface = [&](const Eigen::Isometry3d& S) {
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < surface.size(); i += 10) {
      const Eigen::Vector3f p = (S * surface.points[i].cast<double>()).cast<float>();
      float nearest = std::numeric_limits<float>::infinity();
      for (const Eigen::Vector3f& q : surface.points) nearest = std::min(nearest, (q - p).norm());
      sum += nearest;
      ++n;
    }
    return sum / n;
  };
  for (const Eigen::Isometry3d& S : turns) {
    EXPECT_GT(Eigen::AngleAxisd(S.linear()).angle(), 0.45 * M_PI) << "a quarter or a half turn";
    EXPECT_LT(off_surface(S), 0.04 * diameter) << "the turned surface lies near the surface";
  }
  // Against that, a quarter turn about the model's z (not one of the box's) lies further off.
  EXPECT_GT(off_surface(Eigen::Isometry3d(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()))), 0.05 * diameter);
  EXPECT_TRUE(PoseEstimator(datasets::BoxMesh({0.06, 0.04, 0.04})).turns().empty()) << "all exact symmetries";
  EXPECT_TRUE(PoseEstimator(datasets::BoxMesh({0.06, 0.04, 0.02})).turns().empty());
}

// A pose found in a wrong turn of the box comes back: Evaluate (as Detect does with each kept
// detection) refines it to where the wrong turn fits best, then tries every turn of the box,
// refined, and takes the one that the pixels where the poses disagree side with. Without the
// place search only the twin (obj_25's half turn about z, which the twin test decides) comes
// back; with it, 6 of the 7 on this frame.
TEST(PoseEstimation, APoseInAWrongTurnOfTheBoxIsTurnedBack) {
  const OnePartScene s = MakeOnePart(true);
  const PoseEstimator estimator(s.part);
  const PoseEstimator without = EstimatorWith(s, [](PoseEstimationParams& p) { p.turn_test_confidence = 0; });
  int back_with = 0, back_without = 0;
  for (const Eigen::Isometry3d& S : estimator.turns()) {
    const Eigen::Isometry3d wrong = s.X_SO * S.inverse();
    back_without += Error(s, without.Evaluate(s.frame, wrong).X_SO) < 0.003;
    const Detection turned = estimator.Evaluate(s.frame, wrong);
    if (Error(s, turned.X_SO) < 0.003) {
      ++back_with;
      EXPECT_GT(turned.confidence, 0.9);
    }
  }
  EXPECT_EQ(back_without, 1);
  EXPECT_GE(back_with, 5);
}

// The outline alignment (outline_iterations) pins what the faces leave loose. From poses moved
// across the line of sight and turned about it, Evaluate refines with ICP and then aligns the
// rendered outline to the measured one: it ends nearer the truth than ICP alone, on average
// and in the worst case, and no less well confirmed. The settling steps (settle_iterations,
// denser ICP for the poses the twin test judges) pin it too; each is measured alone here.
TEST(PoseEstimation, TheOutlineAlignsAPoseAcrossTheLineOfSight) {
  const OnePartScene s = MakeOnePart(true);
  const PoseEstimator estimator = EstimatorWith(s, [](PoseEstimationParams& p) { p.settle_iterations = 0; });
  const PoseEstimator without = EstimatorWith(s, [](PoseEstimationParams& p) {
    p.outline_iterations = 0;
    p.settle_iterations = 0;
  });
  const PoseEstimator settled = EstimatorWith(s, [](PoseEstimationParams& p) { p.outline_iterations = 0; });
  double sum_with = 0, sum_without = 0, sum_settled = 0, worst_with = 0, worst_without = 0;
  int n = 0;
  for (int k = 0; k < 8; ++k) {
    const double a = k * M_PI / 4;
    Eigen::Isometry3d X = s.X_SO;
    X.translation() += 0.0015 * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
    X.linear() = Eigen::AngleAxisd((k % 2 ? 2.0 : -2.0) * M_PI / 180, Eigen::Vector3d::UnitZ()) * X.linear();
    const Detection with = estimator.Evaluate(s.frame, X);
    const Detection plain = without.Evaluate(s.frame, X);
    EXPECT_GE(with.surface * with.outline, plain.surface * plain.outline - 1e-9) << "start " << k;
    sum_with += Error(s, with.X_SO);
    sum_without += Error(s, plain.X_SO);
    sum_settled += Error(s, settled.Evaluate(s.frame, X).X_SO);
    worst_with = std::max(worst_with, Error(s, with.X_SO));
    worst_without = std::max(worst_without, Error(s, plain.X_SO));
    ++n;
  }
  std::printf("mean error %.3f mm with the outline, %.3f without, %.3f settled; worst %.3f, %.3f\n",
              1e3 * sum_with / n, 1e3 * sum_without / n, 1e3 * sum_settled / n, 1e3 * worst_with, 1e3 * worst_without);
  EXPECT_LT(sum_with, 0.8 * sum_without);
  EXPECT_LT(worst_with, worst_without);
  EXPECT_LT(sum_settled, 0.8 * sum_without);
}

// A box-like part standing on end shows the camera one face (obj_25's end: 36 x 29 mm of
// plane): that face's pairs never vote, and its outline votes as much for a part lying there.
// The face starts lay each model face of a measured region's size onto it. In a bin of the
// development seed 6025, every part asked, they find parts standing on end (long axis within
// 25 degrees of the line of sight, at least half visible) that the votes alone miss. (A lone
// standing part, or one between two lying ones, the votes find too.)
TEST(PoseEstimation, PartsStandingOnEndAreFoundByTheirFace) {
  const BinScene bin = MakeBin(kPart, 6025, 6);
  const geometry::TriangleMesh& part = bin.part;
  const datasets::SyntheticScene& scene = bin.scene;
  const DepthFrame& frame = bin.frame;
  const int asked = static_cast<int>(scene.image.gt.size());
  PoseEstimationParams no_faces;
  no_faces.face_starts_per_result = 0;
  const auto with = PoseEstimator(part).Detect(frame, asked);
  const auto without = PoseEstimator(part, no_faces).Detect(frame, asked);
  const auto found = [&](const std::vector<Detection>& detections, const Eigen::Isometry3d& X) {
    return std::any_of(detections.begin(), detections.end(), [&](const Detection& d) {
      return evaluation::Mssd(d.X_SO, X, part.vertices, {Eigen::Isometry3d::Identity()}) < 0.1 * part.Diameter();
    });
  };
  const Eigen::Vector3d centre = part.BoundingBox().center();
  int standing = 0, found_with = 0, found_without = 0;
  for (std::size_t g = 0; g < scene.image.gt.size(); ++g) {
    const Eigen::Isometry3d& X = scene.image.gt[g].X_CO;
    const double along_sight = std::abs((X.linear() * Eigen::Vector3d::UnitX()).dot((X * centre).normalized()));
    if (scene.image.gt_info[g].visib_fract < 0.5 || along_sight < 0.9) continue;
    ++standing;
    found_with += found(with, X);
    found_without += found(without, X);
  }
  std::printf("parts standing on end: %d; found %d with face starts, %d without\n", standing, found_with,
              found_without);
  EXPECT_GE(found_with, found_without + 2);
}

// The parallel stages hand out their items as the threads come for them; the detections must
// not depend on which thread took which, nor on how many there are (a full bin, every part
// asked: every step runs).
TEST(PoseEstimation, TheSameFrameGivesTheSameDetectionsForAnyThreadCount) {
  const BinScene bin = MakeBin(kPart, 6025, 1);
  const PoseEstimator estimator(bin.part);
  const int asked = static_cast<int>(bin.scene.image.gt.size());
  const DepthFrame& frame = bin.frame;
  SetThreadCount(2);
  const std::vector<Detection> first = estimator.Detect(frame, asked);
  ASSERT_GE(first.size(), 10u);
  for (const int threads : {2, 1, 8, 3}) {
    SetThreadCount(threads);
    const std::vector<Detection> again = estimator.Detect(frame, asked);
    ASSERT_EQ(again.size(), first.size()) << threads << " threads";
    for (std::size_t k = 0; k < first.size(); ++k) {
      EXPECT_EQ(again[k].X_SO.matrix(), first[k].X_SO.matrix()) << threads << " threads, detection " << k;
      EXPECT_EQ(again[k].confidence, first[k].confidence) << threads << " threads, detection " << k;
    }
  }
  SetThreadCount(0);
}

TEST(PoseEstimation, NoConfidentPoseWhereThereIsNoPart) {
  const OnePartScene s = MakeOnePart(true, /*with_part=*/false);
  const PoseEstimator estimator(s.part);
  for (const auto& d : estimator.Detect(s.frame, 5)) EXPECT_LT(d.confidence, 0.5);
}

TEST(PoseEstimation, BadOrEmptyInputNeverCrashes) {
  OnePartScene s = MakeOnePart(false);
  const PoseEstimator estimator(s.part);
  DepthFrame empty = s.frame;
  std::fill(empty.depth.depth.begin(), empty.depth.depth.end(), 0.0f);
  EXPECT_TRUE(estimator.Detect(empty, 5).empty());
  DepthFrame nan = s.frame;
  std::fill(nan.depth.depth.begin(), nan.depth.depth.end(), std::numeric_limits<float>::quiet_NaN());
  EXPECT_TRUE(estimator.Detect(nan, 5).empty());
  DepthFrame outside = s.frame;
  outside.roi_R = Eigen::AlignedBox3d(Eigen::Vector3d(5, 5, 5), Eigen::Vector3d(6, 6, 6));
  EXPECT_TRUE(estimator.Detect(outside, 5).empty());
  DepthFrame wrong = s.frame;
  wrong.K.width = 320;
  EXPECT_THROW((void)estimator.Detect(wrong, 5), geometry::GeometryError);
  DepthFrame projector = s.frame;
  projector.projector_S = Eigen::Vector3d(0.075, std::numeric_limits<double>::quiet_NaN(), 0);
  try {
    (void)estimator.Detect(projector, 5);
    FAIL() << "a NaN projector was taken";
  } catch (const geometry::GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("projector position is not finite"), std::string::npos) << e.what();
  }
  // With a projector, a frame of nothing but NaN or nothing at all is still no part.
  nan.projector_S = empty.projector_S = Eigen::Vector3d(0.075, 0, 0);
  EXPECT_TRUE(estimator.Detect(nan, 5).empty());
  EXPECT_TRUE(estimator.Detect(empty, 5).empty());
  EXPECT_TRUE(estimator.Detect(s.frame, 0).empty());
  PoseEstimationParams bad;
  bad.sampling_ratio = 0;
  EXPECT_THROW(PoseEstimator(s.part, bad), geometry::GeometryError);
  EXPECT_THROW(PoseEstimator(geometry::TriangleMesh{}), geometry::GeometryError);
  // A deadline already passed: whatever it has, quickly, and no crash.
  (void)estimator.Detect(s.frame, 5, spec::StopCondition::AtDeadline(spec::StopCondition::Clock::now()));
}

}  // namespace
}  // namespace binpick::perception

namespace binpick::perception {
namespace {

// A bin of obj_04 (cylinders) searched with other parts' models: no confident pose. The right
// model finds its parts with high confidence in the same frame.
TEST(PoseEstimation, AModelTheBinDoesNotHoldGetsNoConfidentPose) {
  const BinScene bin = MakeBin(std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_04.stl", 5151, 0);
  const geometry::TriangleMesh& obj04 = bin.part;
  const DepthFrame& frame = bin.frame;
  const auto right = PoseEstimator(obj04).Detect(frame, 5);
  ASSERT_FALSE(right.empty());
  EXPECT_GT(right.front().confidence, 0.9);
  for (const char* other : {"obj_19", "obj_25"}) {
    SCOPED_TRACE(other);
    const auto mesh = geometry::LoadMesh(std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/" + other + ".stl",
                                         geometry::LengthUnit::kMillimetre);
    for (const auto& d : PoseEstimator(mesh).Detect(frame, 5)) EXPECT_LT(d.confidence, 0.7);
  }
}

}  // namespace
}  // namespace binpick::perception
