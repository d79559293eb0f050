#pragma once
/// @file
/// Triangle meshes as our own type, loaded through assimp (STL, PLY, OBJ, DAE and whatever else
/// assimp reads), always held in metres.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/errors.h"
#include "binpick/geometry/point_cloud.h"

namespace binpick::geometry {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;   ///< m, in the mesh's own frame.
  std::vector<Eigen::Vector3i> triangles;  ///< Indices into vertices, counter-clockwise outward.

  /// Axis-aligned bounds of the vertices (empty box for an empty mesh).
  [[nodiscard]] Eigen::AlignedBox3d BoundingBox() const;
  /// Largest distance between two vertices, m (the BOP diameter). 0 for < 2 vertices.
  [[nodiscard]] double Diameter() const;
  /// Total triangle area, m^2.
  [[nodiscard]] double SurfaceArea() const;
  /// Unit normal of triangle i (zero for a degenerate one).
  [[nodiscard]] Eigen::Vector3d TriangleNormal(std::size_t i) const;
  /// Area-weighted vertex normals, unit length.
  [[nodiscard]] std::vector<Eigen::Vector3d> VertexNormals() const;
  /// This mesh with every vertex mapped through X.
  [[nodiscard]] TriangleMesh Transformed(const Eigen::Isometry3d& X) const;
};

/// Loads every mesh of the file, merged, with node transforms applied, scaled from `unit` to
/// metres. Throws GeometryError naming the file: missing, unreadable (assimp's reason), no
/// triangles, or a non-finite vertex.
TriangleMesh LoadMesh(const std::string& path, LengthUnit unit);

/// Writes an ASCII PLY with per-vertex normals, coordinates multiplied by `scale` (1000 writes
/// millimetres, as BOP models are). Throws GeometryError when the file cannot be written.
void WritePlyMesh(const std::string& path, const TriangleMesh& mesh, double scale);

/// Writes a binary STL (per-triangle normals), coordinates multiplied by `scale`. Throws
/// GeometryError when the file cannot be written.
void WriteStlMesh(const std::string& path, const TriangleMesh& mesh, double scale);

/// `count` points drawn uniformly over the surface (area-weighted triangle choice, uniform
/// inside each triangle), with the triangle's normal. Deterministic for a seed. Throws
/// GeometryError for a mesh without area.
PointCloud SampleSurface(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed);

}  // namespace binpick::geometry
