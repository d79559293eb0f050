#pragma once
/// @file
/// The geometry the manipulation module derives from the subsystems' answers: obstacle boxes
/// from a WS recognition result, a discharge candidate as a world box, the pick-and-place
/// request for a recognised part and a free place, the gripper opening for a recognised grasp,
/// the TCP's peak speed along a trajectory, and a detour around a new obstacle.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/resting_faces.h"
#include "binpick/module/core/manipulation_module.h"
#include "binpick/planning/pick_place.h"

namespace binpick::module {

/// The obstacle points of a WS result (in the WS sensor's frame) as world boxes of `voxel_m`.
/// Left out: the table top; the bin's and the tray's own walls and floors (points in their
/// outer boxes grown by `margin_m` but not `voxel_m` inside their walls and above their floors:
/// the cell model has them exactly); and everything in `work_zones` (world boxes: where the
/// gripper goes in to grasp and to set down, which the grasp check and discharge detection
/// vouch for). A container's contents are obstacles everywhere else: the parts around the one
/// being picked, those already set down. Over the table, outside the containers, the space
/// behind each point along the sensor's ray, down to the table top, is unknown and counts as
/// occupied.
std::vector<std::pair<Eigen::Vector3d, double>> ObstacleVoxels(const spec::WsRecognitionResult& result,
                                                               const ModuleCell& cell, double margin_m, double voxel_m,
                                                               const std::vector<Eigen::AlignedBox3d>& work_zones = {});

/// The work zone of a grasp: the part at X_WO, the gripper (opened to `opening_m`) at the grasp
/// X_WO * X_OG and `approach_m` back along its axis, grown by `margin_m`, as a column from the
/// bin's floor to the top of what may stand in it.
Eigen::AlignedBox3d GraspZone(const planning::PlanningCell& cell, const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO,
                              const Eigen::Isometry3d& X_OG, double opening_m, double approach_m, double margin_m);

/// The work zone of a place (a world box discharge detection found free), grown by `margin_m`,
/// from below the tray's floor up to the placed part's top (grown by the margin): discharge
/// detection vouched for the floor, not for what appears above it later (an obstacle put over
/// the tray while the part is on its way).
Eigen::AlignedBox3d PlaceZone(const planning::PlanningCell& cell, const Eigen::AlignedBox3d& place_box, double margin_m);

/// A discharge candidate's area (in the discharge sensor's frame) as a world box.
Eigen::AlignedBox3d CandidateBoxWorld(const spec::DischargeCandidate& candidate, const Eigen::Isometry3d& X_WS);

/// The gripper's TCP in the flange frame.
Eigen::Isometry3d TcpOffset(const grasp::Gripper& gripper);

/// The parallel gripper's opening for a recognised grasp X_OG: the opening of the work type's
/// registered grasp nearest it (the TCP's position and the closing line's direction; the roll
/// about the closing line does not count), else the stroke. 0 for suction.
double OpeningFor(const ModuleWorkType& type, const Eigen::Isometry3d& X_OG, const grasp::Gripper& gripper);

/// The largest speed of the TCP (X_FG from the flange) along a trajectory, world, m/s
/// (finite differences at 5 ms).
double TcpPeakSpeed(const planning::KinematicChain& chain, const Eigen::Isometry3d& X_WB, const Eigen::Isometry3d& X_FG,
                    const planning::Trajectory& trajectory);

struct PickRequestOutcome {
  std::optional<planning::PickPlaceRequest> request;
  std::string why;  ///< When there is none.
};

/// How the held part is set down: on the resting face (geometry/resting_faces.h) nearest to
/// lying under the tool's axis, when one is within `max_tilt_rad` of it: the tool tilted by that
/// angle so that the face is level and the part stays as it is set down; else the tool
/// straight down (the part settles as it falls). Turned about the vertical to `yaw` (world,
/// rad, of the flange's x axis), the one in [0, 90) deg whose footprint is smallest. The
/// footprint is what the place must leave free: the part and, for a parallel gripper, the
/// fingers opened to `opening_m` to let it go. `extent` is its world-axis extent then, x and y
/// (a quarter turn swaps them), and the part's height, z.
struct PlacedPart {
  double yaw = 0;
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();
  double tilt_rad = 0;  ///< Of the tool from straight down.
};
/// For the part at X_WO grasped at X_OG (TCP in the work frame).
PlacedPart SmallestFootprint(const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO,
                             const Eigen::Isometry3d& X_OG, const grasp::Gripper& gripper, double opening_m,
                             const std::vector<geometry::RestingFace>& resting = {}, double max_tilt_rad = 0);

/// The pick-and-place request for the part at X_WO grasped at X_OG (the TCP in the work frame),
/// set down in `place_box` (a world box whose lower face is the floor): the grasp turned about
/// the tool's axis where the gripper looks the same (half turns for two fingers, quarter turns
/// for a cup), and the tool at the place as SmallestFootprint sets it (with the same `resting`
/// faces and `max_tilt_rad`: straight down, or tilted to set the part on a face), turned about the vertical by
/// one of four quarter turns of `place_yaw` with collision-free IK at the place and above it;
/// of each, the one the arm reaches with the least travel of its farthest-moving joint (from
/// q_current to the grasp, from the grasp to the place); the part's lowest point
/// `drop_m` above the floor, its footprint centred in the box. The approach from 3 cm above
/// the bin's rim (5 to 30 cm back), a lift that takes the part 8 cm above the rim; the bin's
/// walls named in `lift_keep_clear` (the caller sets how far, `lift_keep_clear_m`). The
/// pre-place is 5 cm over the place, or higher so that the part's lowest point is at
/// `pre_place_above_z` (world z): the transfer then ends above what lies around the place, and
/// the place comes straight down.
PickRequestOutcome PickRequestFor(const planning::PlanningCell& cell, const geometry::TriangleMesh& mesh,
                                  const Eigen::Isometry3d& X_WO, const Eigen::Isometry3d& X_OG, double opening_m,
                                  const Eigen::AlignedBox3d& place_box, double place_yaw, double drop_m,
                                  double pre_place_above_z, const Eigen::VectorXd& q_current,
                                  const planning::InverseKinematics& ik, planning::CollisionWorld& world,
                                  const std::vector<geometry::RestingFace>& resting = {}, double max_tilt_rad = 0);

/// The highest top of the obstacle voxels (centre, edge) that lie over `box` grown by `reach_m`
/// on the floor (x, y), world z; -infinity when none.
double HighestAround(const std::vector<std::pair<Eigen::Vector3d, double>>& voxels, const Eigen::AlignedBox3d& box,
                     double reach_m);

/// The rest of `plan` from segment `k` at that segment's trajectory time `t`, the robot at
/// `q_now`: segment k's path from q_now through its waypoints after t, then the later segments.
planning::PickPlacePlan RestOf(const planning::PickPlacePlan& plan, std::size_t k, double t, const Eigen::VectorXd& q_now);

/// A joint motion from `q_now` to the end of `segment`, in the world as that segment has it
/// (the held part, the tool, its allowed pairs), passing the dense check; nullopt when none.
std::optional<planning::Trajectory> Detour(planning::CellWorld& world, const planning::PickPlaceRequest& request,
                                           const planning::PickPlaceSegment& segment, const Eigen::VectorXd& q_now,
                                           const planning::JointPlannerOptions& planner,
                                           const planning::TimingLimits& timing, const spec::StopCondition& stop);

}  // namespace binpick::module
