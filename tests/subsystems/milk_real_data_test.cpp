// Real data: the PCL Kinect scene with a milk carton cut out of it (true pose: identity).
#include <gtest/gtest.h>

#include "binpick/geometry/depth_image.h"
#include "binpick/geometry/point_cloud.h"
#include "binpick/perception/normals.h"
#include "binpick/perception/pose_estimation.h"
#include "binpick/subsystems/work_types.h"

namespace binpick::subsystems {
namespace {

const std::string kDir = std::string(BINPICK_SOURCE_DIR) + "/data/real/pcl_milk/";

TEST(MilkRealData, KinectSceneIsAPinholeDepthImage) {
  const geometry::PointCloud scene = geometry::ReadCloud(kDir + "milk_cartoon_all_small_clorox.pcd");
  ASSERT_TRUE(scene.organised());
  const geometry::DepthView view = geometry::DepthViewOfCloud(scene);
  EXPECT_EQ(view.K.width, 640);
  EXPECT_EQ(view.K.height, 480);
  EXPECT_NEAR(view.K.fx, 525, 1);  // The Kinect's default intrinsics, which PCL's OpenNI grabber uses.
  EXPECT_LT(view.rms_px, 0.01);
  EXPECT_GT(view.depth.CountValid(), 200000u);
}

TEST(MilkRealData, MilkCartonFoundWithinFiveMillimetres) {
  const WorkType milk = MakeWorkTypeFromCloud(1, "milk", kDir + "milk.pcd", geometry::LengthUnit::kMetre);
  const perception::PoseEstimator estimator(milk.model_cloud);
  const geometry::DepthView view = geometry::DepthViewOfCloud(geometry::ReadCloud(kDir + "milk_cartoon_all_small_clorox.pcd"));
  // A Kinect's projector is not given with the PCL scene: none.
  const auto detections = estimator.Detect({view.depth, view.K, {}, Eigen::Isometry3d::Identity(), std::nullopt}, 3);
  ASSERT_FALSE(detections.empty());
  // The largest displacement of any model point from its true place (the identity).
  double worst = 0;
  for (const auto& p : milk.model_cloud.points) {
    worst = std::max(worst, (detections[0].X_SO * p.cast<double>() - p.cast<double>()).norm());
  }
  EXPECT_LT(worst, 0.005);
  EXPECT_GT(detections[0].confidence, 0.4);
  // Nothing else in the scene is a milk carton: every other detection is far less confident.
  for (std::size_t k = 1; k < detections.size(); ++k) EXPECT_LT(detections[k].confidence, 0.5 * detections[0].confidence);
}

}  // namespace
}  // namespace binpick::subsystems
