#include "binpick/subsystems/work_detector.h"

#include <gtest/gtest.h>

#include "binpick/datasets/generate.h"
#include "binpick/evaluation/metrics.h"
#include "binpick/datasets/scenes.h"
#include "binpick/module/spec/error.h"

namespace binpick::subsystems {
namespace {

const std::string kPart = std::string(BINPICK_SOURCE_DIR) + "/data/parts/tless/obj_19.stl";

// Counts captures, so a test can see that a refused request never reached the sensor.
class CountingSource final : public sensor::DepthSource {
 public:
  explicit CountingSource(sensor::StampedDepthFrame frame) : frame_(std::move(frame)) {}
  sensor::StampedDepthFrame Capture(const spec::StopCondition&) override {
    ++captures;
    return frame_;
  }
  int captures = 0;

 private:
  sensor::StampedDepthFrame frame_;
};

struct Cell {
  WorkTypeDatabase db{""};
  sensor::StampedDepthFrame frame;
  Eigen::Isometry3d X_WO;
};

// One part on a floor at the world origin, a VGA camera 0.6 m above.
Cell MakeCell() {
  Cell c;
  c.db.Add(MakeWorkType(19, "obj_19", kPart, geometry::LengthUnit::kMillimetre));
  const geometry::TriangleMesh& part = c.db.Get(19).mesh;
  c.X_WO = Eigen::Translation3d(0.02, 0.01, 0.0) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  c.X_WO.translation().z() -= part.Transformed(c.X_WO).BoundingBox().min().z();
  std::vector<datasets::SceneObject> scene{
      {std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh({0.6, 0.6, 0.01})),
       Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.005)), -2},
      {std::make_shared<geometry::TriangleMesh>(part), c.X_WO, 0}};
  const datasets::Camera camera = datasets::CameraAbove(datasets::CameraPreset("vga"), 0.6);
  c.frame.depth = datasets::DepthSensor(scene).Render(camera, datasets::SensorArtefacts::Typical(2)).depth;
  c.frame.K = camera.K;
  c.frame.X_WS = camera.X_WS;
  c.frame.stamp = std::chrono::system_clock::time_point(std::chrono::milliseconds(1765613412345));
  return c;
}

spec::WorldPosition World(double x, double y, double z) { return spec::FromVector3As<spec::WorldPosition>({x, y, z}); }

spec::WorkRecognitionRequest Request(spec::WorkTypeId type, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  spec::WorkRecognitionRequest r;
  r.work_command_id = 5;
  r.work_type_id = type;
  r.area.start = World(a.x(), a.y(), a.z());
  r.area.end = World(b.x(), b.y(), b.z());
  return r;
}

TEST(WorkDetector, ReportsThePartInTheSensorFrameWithTimeAndConfidence) {
  Cell c = MakeCell();
  CountingSource source(c.frame);
  WorkDetectorOptions options;
  options.pose_crs = spec::crs::kBopRtMm;
  ModelBasedWorkDetector detector(c.db, source, options);
  const auto results = detector.Recognize(Request(19, {-0.2, -0.2, -0.05}, {0.2, 0.2, 0.2}), {});
  ASSERT_FALSE(results.works.empty());
  const auto& best = results.works.front();
  EXPECT_EQ(best.work_type_id, 19u);
  EXPECT_EQ(best.measurement_time, "2025-12-13T08:10:12.345Z");
  ASSERT_TRUE(best.pose.crs_id.has_value());
  EXPECT_EQ(*best.pose.crs_id, spec::crs::kBopRtMm);
  ASSERT_TRUE(best.confidence.has_value());
  EXPECT_GT(*best.confidence, 0.5);
  EXPECT_LE(*best.confidence, 1.0);
  const Eigen::Isometry3d X_SO_true = c.frame.X_WS.inverse() * c.X_WO;
  const auto& type = c.db.Get(19);
  datasets::BopModelInfo info = datasets::ModelInfoOf(type.mesh, 1);
  info.symmetries_discrete = type.symmetries.discrete;
  EXPECT_LT(evaluation::Mssd(spec::ToIsometry(best.pose), X_SO_true, type.mesh.vertices,
                           evaluation::SymmetryTransforms(info, 0.001)),
            0.003);
  EXPECT_FALSE(best.grasp_pose.has_value());
  EXPECT_EQ(source.captures, 1);
}

TEST(WorkDetector, WithAGripperEveryResultHasItsGraspAndGraspability) {
  Cell c = MakeCell();
  CountingSource source(c.frame);
  WorkDetectorOptions options;
  options.gripper = grasp::Gripper{"2f85", grasp::GripperKind::kParallel, {}, {}};
  ModelBasedWorkDetector detector(c.db, source, options);
  const auto results = detector.Recognize(Request(19, {-0.2, -0.2, -0.05}, {0.2, 0.2, 0.2}), {});
  ASSERT_FALSE(results.works.empty());
  for (std::size_t i = 0; i < results.works.size(); ++i) {
    const auto& w = results.works[i];
    ASSERT_TRUE(w.graspability.has_value());
    EXPECT_GE(*w.graspability, 0.0);
    EXPECT_LE(*w.graspability, 1.0);
    EXPECT_EQ(w.grasp_pose.has_value(), *w.graspability > 0);
    if (i > 0) {
      EXPECT_GE(*results.works[i - 1].graspability, *w.graspability);
    }
  }
  // The lone part on the floor is graspable, its grasp a rigid transform in the work frame that
  // approaches it from above (towards the floor, -z in the world).
  const auto& best = results.works.front();
  ASSERT_TRUE(best.grasp_pose.has_value());
  EXPECT_GT(*best.graspability, 0.3);
  const Eigen::Isometry3d X_WG = c.frame.X_WS * spec::ToIsometry(best.pose) * spec::ToIsometry(*best.grasp_pose);
  EXPECT_LT(X_WG.linear().col(2).z(), -std::cos(M_PI / 4) + 1e-6);
  // A gripper with a bad field is refused up front.
  options.gripper->parallel.stroke_m = -1;
  EXPECT_THROW(ModelBasedWorkDetector(c.db, source, options), spec::SpecError);
  options.gripper->parallel.stroke_m = 0.085;
  options.obstacles.push_back({});  // An obstacle without a mesh.
  EXPECT_THROW(ModelBasedWorkDetector(c.db, source, options), spec::SpecError);
}

TEST(WorkDetector, WithASuctionCupTheLonePartIsTakenFromAbove) {
  Cell c = MakeCell();
  CountingSource source(c.frame);
  WorkDetectorOptions options;
  options.gripper = grasp::Gripper{"cup", grasp::GripperKind::kSuction, {}, {}};
  // A 12 mm cup: obj_19's faces have few 24 mm flat squares (the default cup's), none of them up.
  options.gripper->suction.cup_diameter_m = 0.012;
  options.gripper->suction.min_flat_patch_m = 0.015;
  ModelBasedWorkDetector detector(c.db, source, options);
  const auto results = detector.Recognize(Request(19, {-0.2, -0.2, -0.05}, {0.2, 0.2, 0.2}), {});
  ASSERT_FALSE(results.works.empty());
  const auto& best = results.works.front();
  ASSERT_TRUE(best.grasp_pose.has_value());
  EXPECT_GT(*best.graspability, 0.3);
  const Eigen::Isometry3d X_WG = c.frame.X_WS * spec::ToIsometry(best.pose) * spec::ToIsometry(*best.grasp_pose);
  EXPECT_LT(X_WG.linear().col(2).z(), -std::cos(M_PI / 4) + 1e-6);
  // A known obstacle the sensor does not see, a slab 15 mm over the part's top: no grasp, for
  // either gripper, and the part is still reported (graspability 0).
  const double top = c.db.Get(19).mesh.Transformed(c.X_WO).BoundingBox().max().z();
  for (const auto kind : {grasp::GripperKind::kSuction, grasp::GripperKind::kParallel}) {
    WorkDetectorOptions covered = options;
    covered.gripper->kind = kind;
    covered.obstacles.push_back({datasets::BoxMesh({0.3, 0.3, 0.01}), Eigen::Isometry3d(Eigen::Translation3d(0.02, 0.01, top + 0.02))});
    ModelBasedWorkDetector blocked(c.db, source, covered);
    const auto none = blocked.Recognize(Request(19, {-0.2, -0.2, -0.05}, {0.2, 0.2, 0.2}), {});
    ASSERT_FALSE(none.works.empty());
    for (const auto& w : none.works) {
      EXPECT_EQ(*w.graspability, 0.0);
      EXPECT_FALSE(w.grasp_pose.has_value());
    }
  }
}

TEST(WorkDetector, AnAreaWithoutThePartYieldsNothing) {
  Cell c = MakeCell();
  CountingSource source(c.frame);
  ModelBasedWorkDetector detector(c.db, source);
  // A box beside the part, floor included: points, but no part.
  EXPECT_TRUE(detector.Recognize(Request(19, {-0.25, -0.25, -0.05}, {-0.1, -0.1, 0.2}), {}).works.empty());
  // A box in mid-air: no points at all.
  EXPECT_TRUE(detector.Recognize(Request(19, {-0.1, -0.1, 0.3}, {0.1, 0.1, 0.4}), {}).works.empty());
}

TEST(WorkDetector, BadRequestsAreRefusedBeforeCapture) {
  Cell c = MakeCell();
  CountingSource source(c.frame);
  ModelBasedWorkDetector detector(c.db, source);
  EXPECT_THROW((void)detector.Recognize(Request(42, {-0.2, -0.2, 0}, {0.2, 0.2, 0.2}), {}), spec::SpecError);
  EXPECT_THROW((void)detector.Recognize(Request(19, {0.2, 0.2, 0}, {-0.2, -0.2, 0.2}), {}), spec::SpecError);  // Inverted.
  EXPECT_THROW((void)detector.Recognize(Request(19, {NAN, 0, 0}, {0.2, 0.2, 0.2}), {}), spec::SpecError);
  EXPECT_EQ(source.captures, 0);
  WorkDetectorOptions bad;
  bad.max_results = 0;
  EXPECT_THROW(ModelBasedWorkDetector(c.db, source, bad), spec::SpecError);
}

TEST(WorkDetector, StopsWhenToldTo) {
  Cell c = MakeCell();
  CountingSource source(c.frame);
  ModelBasedWorkDetector detector(c.db, source);
  std::atomic<bool> stop{true};
  const auto results = detector.Recognize(Request(19, {-0.2, -0.2, -0.05}, {0.2, 0.2, 0.2}), spec::StopCondition::OnFlag(&stop));
  EXPECT_TRUE(results.works.empty());  // Stopped before any pose was refined.
}

TEST(WorkDetector, Iso8601) {
  EXPECT_EQ(Iso8601Utc(std::chrono::system_clock::time_point(std::chrono::milliseconds(0))), "1970-01-01T00:00:00.000Z");
}

}  // namespace
}  // namespace binpick::subsystems
