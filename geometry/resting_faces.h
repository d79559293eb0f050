#pragma once
/// @file
/// How a rigid part can lie on a flat floor. A body on a plane touches it with its convex hull,
/// so it rests on a facet of the hull, and only on one over which its centre of mass lies (the
/// vertical through the centre of mass meets the facet); otherwise it tips over an edge. A
/// part set down on such a facet stays as it was set down; one set down otherwise tumbles.
///
/// The hull is built incrementally (each vertex outside the hull so far replaces the facets
/// it sees by a fan to their horizon); coplanar hull triangles are merged into facets, and each
/// facet's support polygon is the 2D convex hull of its vertices in its plane. The centre of
/// mass is the solid's (uniform density, from the signed tetrahedra of a closed mesh), the
/// vertices' mean for a mesh that encloses no volume.

#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/mesh.h"

namespace binpick::geometry {

struct RestingFace {
  /// Outward unit normal of the facet in the mesh frame: it points straight down, into the
  /// floor, while the part lies on the facet.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset_m = 0;  ///< The facet's plane: normal . x = offset_m.
  /// How far the centre of mass's projection onto the facet lies inside its boundary, m: how
  /// much the part can be pushed at the centre of mass before it tips.
  double margin_m = 0;
  double area_m2 = 0;
};

/// The solid's centre of mass (uniform density); the vertices' mean when the mesh encloses no
/// volume. Throws GeometryError for a mesh without vertices.
Eigen::Vector3d CentreOfMass(const TriangleMesh& mesh);

/// The convex hull of `points` as outward (counter-clockwise seen from outside) triangles
/// indexing `points`; empty when the points span no volume (all on a plane, a line or one point).
std::vector<Eigen::Vector3i> ConvexHull(const std::vector<Eigen::Vector3d>& points);

/// The facets the part rests on with at least `min_margin_m` to spare, steadiest (largest
/// margin) first. Empty for a mesh that spans no volume. Throws GeometryError for a mesh
/// without vertices or with a non-finite one.
std::vector<RestingFace> RestingFaces(const TriangleMesh& mesh, double min_margin_m = 0.0);

}  // namespace binpick::geometry
