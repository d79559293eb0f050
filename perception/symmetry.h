#pragma once
/// @file
/// Symmetries of a part found from its mesh, for work types whose symmetries are not given.
///
/// Candidate axes are the principal axes of the surface through its area centroid. About each,
/// a rotation by 2 pi / n (n = 2, 3, 4, 5, 6, 8) is a discrete symmetry, and every rotation a
/// continuous one, when the rotated surface lies on the original: the 99th percentile of the
/// distance from rotated surface samples to the nearest original sample is below the
/// tolerance (the 1% tail forgives sampling, not shape). Square to an axis of higher order
/// (n >= 3, or continuous) the surface spreads alike in every direction, so the principal axes
/// there point anywhere: that plane is searched for the half turn that fits best (a nut's or a
/// prism's flips, a pin's end to end), which replaces a principal axis's there. The discrete
/// set is closed under composition, identity excluded.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/mesh.h"

namespace binpick::perception {

struct ContinuousSymmetry {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< Unit, model frame.
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  ///< A point on the axis.
};

struct SymmetryReport {
  std::vector<Eigen::Isometry3d> discrete;  ///< Without the identity.
  std::vector<ContinuousSymmetry> continuous;
  /// One line per symmetry found, e.g. "continuous about (0, 0, 1) through (0, 0, 0.1) mm".
  std::vector<std::string> description;
};

/// Finds the symmetries of `mesh` to `tolerance_m`. The default, 1% of the diameter but at
/// least 2 mm, stays below pick-grade accuracy (3 mm): a twin that close is as good as the pose
/// itself for grasping. T-LESS obj_04 is then continuous about its axis and obj_19 2-fold.
/// Throws geometry::GeometryError for an empty mesh.
SymmetryReport DetectSymmetries(const geometry::TriangleMesh& mesh, double tolerance_m = 0.0);

}  // namespace binpick::perception
