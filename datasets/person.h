#pragma once
/// @file
/// A person for the synthetic cell: a body of capsules (head, torso, arms, legs) that walks a
/// path on the floor (z = 0) with a swinging gait, to be rendered by the depth sensor and to
/// say how much of it is inside an area (the ground truth of surroundings recognition).

#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/geometry/mesh.h"

namespace binpick::datasets {

/// A segment a-b swept by a sphere of `radius`, in the world frame, m.
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0;
  [[nodiscard]] bool Contains(const Eigen::Vector3d& p) const;
};

/// A closed triangle mesh of a capsule (world frame): `segments` around, hemispherical ends.
geometry::TriangleMesh CapsuleMesh(const Capsule& c, int segments = 12);

/// A person walking along floor waypoints at a constant speed.
class WalkingPerson {
 public:
  /// Throws geometry::GeometryError for fewer than two waypoints, a non-finite one, a zero-length
  /// path, or a non-positive speed or height.
  WalkingPerson(std::vector<Eigen::Vector2d> path_xy, double speed_mps = 1.2, double height_m = 1.75);

  /// Seconds from the first waypoint to the last.
  [[nodiscard]] double duration() const { return length_ / speed_; }
  /// The body at time t (clamped to [0, duration]): 11 capsules (head, torso, two upper arms,
  /// forearms, thighs, shins).
  [[nodiscard]] std::vector<Capsule> BodyAt(double t_s) const;

 private:
  std::vector<Eigen::Vector2d> path_;
  std::vector<double> cumulative_;  // Path length at each waypoint.
  double length_ = 0;
  double speed_ = 0;
  double height_ = 0;
};

/// The body as scene objects (one capsule mesh each), labelled `label`.
std::vector<SceneObject> BodyObjects(const std::vector<Capsule>& body, std::int32_t label = 100);

/// The share of the body's volume inside `box` (0..1), from a fixed set of samples per capsule
/// (deterministic; `samples` per capsule, about 0.3% resolution at the default).
double VolumeFractionInside(const std::vector<Capsule>& body, const Eigen::AlignedBox3d& box, int samples = 4000);

}  // namespace binpick::datasets
