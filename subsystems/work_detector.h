#pragma once
/// @file
/// The work detection subsystem (spec 3.2.3.7): model-based pose estimation of the requested
/// work type inside the command's area, on the latest frame of a depth source.

#include <chrono>
#include <map>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/interfaces.h"
#include "binpick/geometry/depth_image.h"
#include "binpick/sensor/depth_source.h"
#include "binpick/grasp/grasp_check.h"
#include "binpick/subsystems/work_types.h"

namespace binpick::subsystems {

struct WorkDetectorOptions {
  int max_results = 10;           ///< At most this many works per call.
  double min_confidence = 0.15;   ///< Detections below are not reported (Detection::confidence).
  spec::CrsId pose_crs = spec::crs::kDefaultPose;  ///< Layout of the reported poses.
  /// With a gripper (parallel or suction), every result gets its best grasp (grasp_pose, X_OG
  /// in the work frame) and graspability (grasp_check.h; 0 and no grasp pose when none is
  /// collision-free), and the results are sorted by graspability. The work type's registered
  /// grasps for the gripper's name are used (an opening of 0: the stroke), else grasps
  /// generated from its mesh once per type.
  std::optional<grasp::Gripper> gripper;
  grasp::GraspCheckParams grasp_check;
  /// With a gripper, the frame's graspability map (Domae; its region of interest the command's
  /// area as the image sees it) gives each grasp its map score (grasp_check.h). Off: the map
  /// term is 1.
  bool graspability_map = true;
  grasp::GraspabilityParams map_params;
  /// The direction into the bin through its opening, in the world frame (a cell's z is up).
  Eigen::Vector3d into_bin_W{0, 0, -1};
  /// The cell's fixed obstacles (the bin's walls and floor), world frame: no grasp may touch
  /// them (the sensor misses walls it sees at grazing angles).
  struct Obstacle {
    geometry::TriangleMesh mesh;
    Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity();
  };
  std::vector<Obstacle> obstacles;
  void Validate() const;
};

/// Finds the parts with the database's pose models. Each result carries the work type id, the
/// frame's measurement time (ISO 8601, UTC, ms), the pose X_SO of the part in the sensor frame
/// in `pose_crs`, and the confidence (see Detection::confidence); best first. With a gripper in
/// the options, also the grasp pose and graspability, best graspability first.
class ModelBasedWorkDetector final : public spec::WorkDetector {
 public:
  /// Both must outlive the detector.
  ModelBasedWorkDetector(const WorkTypeDatabase& types, sensor::DepthSource& source, WorkDetectorOptions options = {});

  /// Throws spec::SpecError for an invalid request (spec validation) or an unknown work type
  /// id, before it captures anything. An area with no points yields an empty list.
  spec::WorkRecognitionResultList Recognize(const spec::WorkRecognitionRequest& request,
                                            const spec::StopCondition& stop) override;

  /// Stats of the last Recognize call.
  [[nodiscard]] const perception::DetectStats& last_stats() const { return stats_; }
  /// With a gripper and the map on: the last call's graspability map (for pictures).
  [[nodiscard]] const grasp::GraspabilityMap& last_map() const { return map_; }
  /// Time the last call spent on grasps (map and checks), ms.
  [[nodiscard]] double last_grasp_ms() const { return grasp_ms_; }
  /// With a gripper: the chosen grasp of each work of the last result list, in its order (the
  /// gripper pose in the sensor frame, the opening to close from, the clearance), or nullopt
  /// where no grasp is free. The spec's result carries the pose only; a module executing the
  /// grasp needs the opening too.
  [[nodiscard]] const std::vector<std::optional<grasp::CheckedGrasp>>& last_grasps() const { return grasps_chosen_; }

 private:
  // A work type's grasps (with its symmetries) and surface samples, made on first use.
  struct TypeGrasps {
    std::vector<grasp::RegisteredGrasp> grasps;
    grasp::PartSurface surface;
  };
  const TypeGrasps& GraspsOf(const WorkType& type);

  const WorkTypeDatabase& types_;
  sensor::DepthSource& source_;
  WorkDetectorOptions options_;
  perception::DetectStats stats_;
  std::vector<std::optional<grasp::CheckedGrasp>> grasps_chosen_;
  grasp::GraspabilityMap map_;
  double grasp_ms_ = 0;
  std::map<spec::WorkTypeId, TypeGrasps> grasps_;
};

/// "2026-12-13T08:10:12.345Z".
std::string Iso8601Utc(std::chrono::system_clock::time_point t);

}  // namespace binpick::subsystems
