#pragma once
/// @file
/// The crsId registry (参照座標系 ID, spec 3.2.1.1 and 3.2.1.4): which numbers a Position or Pose
/// holds, in what order and units, and which rotation form. Every layout converts to and from
/// one canonical form: `Eigen::Vector3d` in metres for positions, `Eigen::Isometry3d` (metres,
/// proper rotation) for poses.
///
/// The ids are binpick's wire format; never renumber them.
///
/// | id | name              | position            | orientation                                 |
/// |----|-------------------|---------------------|---------------------------------------------|
/// |  1 | xyz_m             | x, y, z in m        | (positions only)                            |
/// |  2 | xyz_mm            | x, y, z in mm       | (positions only)                            |
/// | 10 | xyz_m_quat_xyzw   | x, y, z in m        | qx, qy, qz, qw                              |
/// | 11 | xyz_m_quat_wxyz   | x, y, z in m        | qw, qx, qy, qz                              |
/// | 12 | xyz_m_rpy_rad     | x, y, z in m        | roll, pitch, yaw in rad, R = Rz(y)Ry(p)Rx(r)|
/// | 13 | xyz_mm_abc_deg    | x, y, z in mm       | A, B, C in deg, R = Rz(A)Ry(B)Rx(C)         |
/// | 14 | bop_rt_mm         | t (3) in mm         | R (9, row-major)                            |
/// | 15 | matrix4x4_m       | the 16 numbers of the homogeneous 4x4 matrix, row-major, m; orientation empty |
///
/// Roll-pitch-yaw are rotations about the fixed axes X, then Y, then Z (equivalently intrinsic
/// z-y'-x''), as in ROS/URDF. ABC is the KUKA convention: A about Z, B about Y, C about X, the
/// same composition in degrees (controller style, mm). Pose layouts may also be used for a
/// Position: then only their position part is given. Layout 15 is for poses only.
///
/// Orientation checks (a bad value throws SpecError naming it): a quaternion must have a norm
/// within 1e-3 of 1 and is normalised; a rotation matrix must be orthonormal within 1e-6 with
/// determinant +1 and is re-orthonormalised; a 4x4 matrix must have the last row 0 0 0 1.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/module/spec/error.h"
#include "binpick/module/spec/types.h"

namespace binpick::spec {

namespace crs {
inline constexpr CrsId kXyzM = 1;
inline constexpr CrsId kXyzMm = 2;
inline constexpr CrsId kXyzMQuatXyzw = 10;
inline constexpr CrsId kXyzMQuatWxyz = 11;
inline constexpr CrsId kXyzMRpyRad = 12;
inline constexpr CrsId kXyzMmAbcDeg = 13;
inline constexpr CrsId kBopRtMm = 14;
inline constexpr CrsId kMatrix4x4M = 15;

/// The layout a Position without crs_id uses.
inline constexpr CrsId kDefaultPosition = kXyzM;
/// The layout a Pose without crs_id uses.
inline constexpr CrsId kDefaultPose = kXyzMQuatXyzw;
}  // namespace crs

/// How a layout's orientation numbers describe a rotation.
enum class RotationForm {
  kNone,            ///< Positions only.
  kQuaternionXyzw,  ///< qx, qy, qz, qw.
  kQuaternionWxyz,  ///< qw, qx, qy, qz.
  kRpyRad,          ///< roll, pitch, yaw (fixed X, Y, Z) in rad.
  kAbcDeg,          ///< A (Z), B (Y), C (X) in deg.
  kMatrix3RowMajor, ///< 9 numbers, row-major.
  kMatrix4RowMajor, ///< the whole pose as 16 numbers in `position`.
};

/// One entry of the registry.
struct CrsLayout {
  CrsId id;
  std::string_view name;         ///< e.g. "xyz_m_quat_xyzw".
  std::string_view description;  ///< One line for humans.
  std::size_t position_size;     ///< How many numbers `position` holds.
  std::size_t orientation_size;  ///< How many numbers `orientation` holds (0 for positions).
  double metres_per_unit;        ///< 1 for m, 1e-3 for mm.
  RotationForm rotation;
  bool for_positions;  ///< May be used by a Position (then its position part alone).
  bool for_poses;      ///< May be used by a Pose.
};

/// Every registered layout, in id order.
const std::vector<CrsLayout>& CrsRegistry();

/// The layout with that id, or nullptr.
const CrsLayout* FindCrs(CrsId id);

/// The layout a position with this (possibly absent) id uses; throws SpecError naming the id
/// when it is unknown or not usable for positions.
const CrsLayout& PositionLayout(std::optional<CrsId> id);
/// The same for poses.
const CrsLayout& PoseLayout(std::optional<CrsId> id);

/// A position in metres. Throws SpecError when the crsId is unknown, the length does not fit it
/// or a number is not finite.
Eigen::Vector3d ToVector3(const Position& position);

/// `p_m` (metres) written in layout `id`. Throws SpecError for an id that is not for positions
/// or a non-finite input.
Position FromVector3(const Eigen::Vector3d& p_m, CrsId id = crs::kDefaultPosition);

/// `base` as the derived spec type P that adds nothing to it (WorldPosition from a Position,
/// SensorPose from a Pose, ...).
template <class P, class Base>
P As(Base base) {
  P out;
  static_cast<Base&>(out) = std::move(base);
  return out;
}

/// FromVector3 for a derived position type: `FromVector3As<WorldPosition>(p_W, id)`.
template <class P>
P FromVector3As(const Eigen::Vector3d& p_m, CrsId id = crs::kDefaultPosition) {
  return As<P>(FromVector3(p_m, id));
}

/// A box (metres, corners min and max) as the spec's Area3D, its corners written in layout `id`.
/// Throws SpecError for a non-finite corner.
Area3D AreaOfBox(const Eigen::AlignedBox3d& box_m, CrsId id = crs::kDefaultPosition);

/// A pose as a canonical isometry (metres). Throws SpecError when the crsId is unknown or not
/// for poses, a length does not fit, a number is not finite, or the orientation is not a
/// rotation (see the file comment for the tolerances).
Eigen::Isometry3d ToIsometry(const Pose& pose);

/// `X` written in layout `id`. Throws SpecError for an id that is not for poses or a
/// non-finite input. Quaternions come out with qw >= 0.
Pose FromIsometry(const Eigen::Isometry3d& X, CrsId id = crs::kDefaultPose);

/// FromIsometry for a derived pose type: `FromIsometryAs<SensorPose>(X_SO, id)`.
template <class P>
P FromIsometryAs(const Eigen::Isometry3d& X, CrsId id = crs::kDefaultPose) {
  return As<P>(FromIsometry(X, id));
}

/// Checks `position` against its layout; appends issues under `path` instead of throwing.
void CheckPosition(const Position& position, const std::string& path, std::vector<Issue>& issues);
/// Checks `pose` against its layout (lengths and orientation); appends issues under `path`.
void CheckPose(const Pose& pose, const std::string& path, std::vector<Issue>& issues);

}  // namespace binpick::spec
