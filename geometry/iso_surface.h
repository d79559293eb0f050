#pragma once
/// @file
/// A closed triangle mesh from a signed distance: the surface f = 0 of a function negative
/// inside a solid, positive outside, whose value is at most the distance to the surface (a true
/// signed distance, or a lower bound of one such as a min/max combination of them).
///
/// Marching tetrahedra on a regular grid: each cube of the grid is cut into six tetrahedra
/// along its main diagonal (Kuhn's split, which cuts every face of the grid the same way from
/// both sides), and each tetrahedron whose corners differ in sign gets one or two triangles
/// through the points where f crosses zero along its edges (linear interpolation). A crossing
/// is one vertex, shared by every triangle that meets that edge, so the mesh is watertight:
/// every edge belongs to exactly two triangles, wound opposite ways, outward. A planar face
/// of the solid comes out exactly planar (f is linear there); edges and corners sharper than
/// the grid are cut off by up to a cell. Only blocks of the grid within reach of the surface (by
/// f at their centre) are visited, so the cost follows the surface's area, not the volume.
///
/// Deterministic for any thread count: blocks are meshed in parallel and joined in block order.

#include <functional>

#include <Eigen/Geometry>

#include "binpick/geometry/mesh.h"

namespace binpick::geometry {

/// The surface f = 0 inside `bounds` (which must hold the whole solid with room to spare: the
/// grid starts two cells outside it), on a grid of `cell_m`. Throws GeometryError for a
/// non-positive or non-finite cell, empty or non-finite bounds, or a grid of more than 2^31
/// points. A function that is nowhere negative gives an empty mesh.
TriangleMesh MeshFromDistance(const std::function<double(const Eigen::Vector3d&)>& f, const Eigen::AlignedBox3d& bounds,
                              double cell_m);

/// Whether every edge of `mesh` belongs to exactly two of its triangles, once in each
/// direction (a closed, consistently wound surface), and no triangle repeats a vertex.
bool IsWatertight(const TriangleMesh& mesh);

/// The volume enclosed, m^3, by the divergence theorem: positive for a closed mesh wound
/// outward, negative for one wound inward.
double SignedVolume(const TriangleMesh& mesh);

}  // namespace binpick::geometry
