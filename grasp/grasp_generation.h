#pragma once
/// @file
/// Registered grasps generated from a part's mesh, so that a new part needs no hand-written
/// grasps: antipodal grasps for a parallel gripper and flat-patch grasps for a suction cup,
/// each a gripper pose X_OG in the part's frame (gripper frame G as in gripper.h).
///
/// Parallel: surface samples p, q whose connecting line lies inside both friction cones
/// (Coulomb, mu; the line within atan(mu) of each inward normal) and fits the stroke less the
/// clearance on both sides. Around each such closing line, approach directions at even angles;
/// the candidates are taken in turns from cells of approach direction (best first in each), and
/// one is kept when the open gripper (finger boxes at the opening, the palm box) does not
/// touch the part (FCL, the part's mesh as a BVH) and the pads, closing, first touch the part
/// inside the friction cones (rays over the pads: a feature nearer than p or q would take the
/// contact). Suction: samples whose neighbourhood within the patch radius is flat (every neighbour
/// within the flatness of the tangent plane, normals within 10 degrees), approached against the
/// normal, the cup body clear of the part.

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/grasp/gripper.h"
#include "binpick/geometry/mesh.h"

namespace binpick::grasp {

struct RegisteredGrasp {
  Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();  ///< Gripper (TCP) in the part frame.
  double opening_m = 0;  ///< Parallel: the opening to close from; suction: 0.
  /// In [0, 1]: parallel, how far inside the friction cones the closing line is (1: along both
  /// normals); suction, how flat the patch is (1: exactly planar).
  double quality = 0;
};

struct GraspGenerationParams {
  int samples = 2000;           ///< Surface samples.
  double friction = 0.5;        ///< Coulomb coefficient mu of the cones.
  int approaches = 8;           ///< Approach directions tried around each closing line.
  int max_grasps = 600;         ///< At most this many, best first.
  /// Parallel: approach directions are binned into this many cells spread over the sphere
  /// (part frame), and the cells give grasps in turns, each its best first, so that every side
  /// a part may show the camera has grasps.
  int directions = 48;
  double min_spacing_m = 0.004; ///< Between two grasps' TCPs of the same direction.
  std::uint64_t seed = 1;
  /// Throws spec::SpecError naming the bad field.
  void Validate() const;
};

/// Throws spec::SpecError for bad parameters or gripper, geometry::GeometryError for a mesh
/// without area. A part too big for the stroke, or without flat patches, yields no grasps.
std::vector<RegisteredGrasp> GenerateGrasps(const geometry::TriangleMesh& part, const ParallelGripper& gripper,
                                            const GraspGenerationParams& params = {});
std::vector<RegisteredGrasp> GenerateGrasps(const geometry::TriangleMesh& part, const SuctionGripper& gripper,
                                            const GraspGenerationParams& params = {});

/// The first hit of the ray o + t d, t in (0, max_t], on a mesh (both faces, in the mesh's
/// frame): t (infinity when none) and the hit triangle's unit normal.
std::pair<double, Eigen::Vector3d> RayCast(const geometry::TriangleMesh& mesh, const Eigen::Vector3d& o,
                                           const Eigen::Vector3d& d, double max_t);

/// Where a parallel gripper at X_OG, closing from `opening_m`, first touches the part: per finger
/// (0: the one at -x, 1: at +x), the first hit of rays from a 3 x 3 grid over its pad along its
/// motion, within the travel to the minimum opening.
struct FingerContact {
  bool touched = false;
  Eigen::Vector3d p_O = Eigen::Vector3d::Zero();       ///< Contact point, part frame.
  Eigen::Vector3d normal_O = Eigen::Vector3d::Zero();  ///< The surface's normal there (unit).
  double travel_m = 0;                                 ///< How far the finger moved.
};
std::array<FingerContact, 2> ClosingContacts(const geometry::TriangleMesh& part, const ParallelGripper& gripper,
                                             const Eigen::Isometry3d& X_OG, double opening_m);
/// Whether both fingers touch the part and push inside the friction cones (mu) there.
bool ContactsHold(const std::array<FingerContact, 2>& contacts, const Eigen::Isometry3d& X_OG, double friction);

/// Whether the open parallel gripper at X_OG with `opening_m` touches the part (FCL): the check
/// GenerateGrasps keeps grasps by, for tests and evaluators.
bool OpenGripperTouches(const geometry::TriangleMesh& part, const ParallelGripper& gripper,
                        const Eigen::Isometry3d& X_OG, double opening_m);

}  // namespace binpick::grasp
