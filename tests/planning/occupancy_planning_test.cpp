// WS recognition into planning: a box the cell file does not know stands between the bin and
// the tray; a fixed camera sees it, WsRecognizer maps it, the snapshot's occupied voxels above the
// table go into the planning world, and the planner goes around them. The plan passes the dense
// check against the voxels and against the box's true shape.
#include <gtest/gtest.h>

#include "binpick/cell/cell_file.h"

#include <cstdio>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/datasets/scenes.h"
#include "binpick/subsystems/ws_recognition.h"
#include "binpick/planning/cell.h"
#include "binpick/planning/joint_planner.h"

namespace binpick::planning {
namespace {

TEST(OccupancyPlanning, PlansAroundWhatWsRecognitionMeasured) {
  const PlanningCell cell = cell::CellFile::Read(std::string(BINPICK_SOURCE_DIR) + "/data/cells/tless_bin.json").planning_cell();
  CellWorld w = MakeCellWorld(cell);
  const auto ik = MakeInverseKinematics(w.chain);
  // The tool down above the bin's centre and above the tray.
  const auto tool_down = [&](const Eigen::Vector3d& p) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    X.translation() = p;
    const IkResult r = ik->Solve(w.world.X_WB().inverse() * X, &cell.home);
    EXPECT_FALSE(r.solutions.empty()) << r.reason;
    return r.solutions.empty() ? cell.home : r.solutions.front();
  };
  const Eigen::VectorXd a = tool_down({0.05, 0.0, 0.40});
  const Eigen::VectorXd b = tool_down({-0.20, -0.45, 0.35});
  // A box 15 x 15 x 25 cm where the gripper passes on the straight joint motion between them
  // (its fingers 22-28 cm above the table there). The camera sees its top: space below a seen
  // surface is unknown, and planning treats unknown space as free.
  const Eigen::Vector3d box_centre(-0.02, -0.26, 0.125), box_size(0.15, 0.15, 0.25);

  // What the camera sees: the table and the box (the robot is not rendered: the self filter is
  // WS recognition's own test).
  std::vector<datasets::SceneObject> scene;
  for (const CellBox& box : {cell.table, CellBox{"obstacle", box_centre, box_size}}) {
    datasets::SceneObject o;
    o.mesh = std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh(box.size));
    o.X_WO = Eigen::Isometry3d(Eigen::Translation3d(box.center));
    o.label = -2;
    scene.push_back(o);
  }
  datasets::Camera camera = datasets::CameraPreset("vga");
  camera.X_WS = Eigen::Translation3d(-0.05, -0.25, 1.5) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
  const datasets::DepthSensor sensor(scene);
  const geometry::DepthImage depth = sensor.Render(camera, datasets::SensorArtefacts::Typical(3)).depth;
  subsystems::WsRecognizer ws({{"top", camera.K, camera.X_WS}});
  (void)ws.ProcessFrame("top", depth);
  // The table is the cell's own: the voxels above it.
  const Eigen::AlignedBox3d above_table(Eigen::Vector3d(-1, -1, 0.01), Eigen::Vector3d(1, 1, 1.5));
  std::vector<std::pair<Eigen::Vector3d, double>> voxels;
  for (const auto& v : ws.Snapshot()->OccupiedVoxelsIn(above_table)) voxels.emplace_back(v.center_W, v.size_m);
  ASSERT_GT(voxels.size(), 100u);
  w.world.SetOccupancy(voxels);

  const JointPlanner planner(w.world);
  Contact c;
  ASSERT_FALSE(planner.MotionFree(a, b, &c)) << "the box should block the direct motion";
  EXPECT_EQ(c.b, "occupancy");
  const JointPath path = planner.Plan(a, b);
  ASSERT_EQ(path.status, PlanStatus::kSuccess) << PlanStatusName(path.status) << ": " << path.detail;
  std::string failure;
  EXPECT_GT(DenseCheck(w.world, path.waypoints, 0.001, &failure), 0) << failure;
  // Against the box's true shape instead of the voxels.
  w.world.SetOccupancy({});
  w.world.AddBox("obstacle", Eigen::Isometry3d(Eigen::Translation3d(box_centre)), box_size);
  ASSERT_FALSE(planner.MotionFree(a, b));
  EXPECT_GT(DenseCheck(w.world, path.waypoints, 0.001, &failure), 0) << failure;
  std::printf("%zu voxels above the table; around the box in %.1f ms, %zu waypoints\n", voxels.size(), path.planning_ms,
              path.waypoints.size());
}

}  // namespace
}  // namespace binpick::planning
