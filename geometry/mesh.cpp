#include "binpick/geometry/mesh.h"

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <fstream>
#include <random>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

namespace binpick::geometry {

LengthUnit ParseLengthUnit(const std::string& text) {
  if (text == "mm") return LengthUnit::kMillimetre;
  if (text == "m") return LengthUnit::kMetre;
  throw GeometryError("unknown length unit \"" + text + "\" (expected mm or m)");
}

double MetresPer(LengthUnit unit) { return unit == LengthUnit::kMillimetre ? 1e-3 : 1.0; }

namespace {

void AppendNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent,
                double scale, TriangleMesh& out) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      out.vertices.emplace_back(p.x * scale, p.y * scale, p.z * scale);
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // Points and lines carry no surface.
      out.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                 base + static_cast<int>(face.mIndices[1]),
                                 base + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    AppendNode(scene, *node.mChildren[c], transform, scale, out);
  }
}

// Merges vertices at exactly the same position (STL stores each triangle's corners apart, and
// assimp keeps them apart where the per-face normals differ).
TriangleMesh Welded(const TriangleMesh& mesh) {
  std::map<std::array<double, 3>, int> index;
  TriangleMesh out;
  std::vector<int> remap(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    const auto [it, inserted] =
        index.emplace(std::array<double, 3>{v.x(), v.y(), v.z()}, static_cast<int>(out.vertices.size()));
    if (inserted) out.vertices.push_back(v);
    remap[i] = it->second;
  }
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3i r(remap[t[0]], remap[t[1]], remap[t[2]]);
    if (r[0] != r[1] && r[1] != r[2] && r[0] != r[2]) out.triangles.push_back(r);
  }
  return out;
}

}  // namespace

TriangleMesh LoadMesh(const std::string& path, LengthUnit unit) {
  if (!std::ifstream(path)) throw GeometryError(path, "cannot open file");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw GeometryError(path, std::string("not a readable mesh: ") + importer.GetErrorString());
  }
  TriangleMesh mesh;
  AppendNode(*scene, *scene->mRootNode, aiMatrix4x4(), MetresPer(unit), mesh);
  if (mesh.triangles.empty()) throw GeometryError(path, "mesh has no triangles");
  mesh = Welded(mesh);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      throw GeometryError(path, "vertex " + std::to_string(i) + " is not finite");
    }
  }
  return mesh;
}

Eigen::AlignedBox3d TriangleMesh::BoundingBox() const {
  Eigen::AlignedBox3d box;
  for (const auto& v : vertices) box.extend(v);
  return box;
}

double TriangleMesh::Diameter() const {
  if (vertices.size() < 2) return 0.0;
  // Exact maximum over pairs, pruned: with points sorted by distance r from the centroid,
  // |a - b| <= r_a + r_b, so once r_a + r_max falls below the best the rest cannot win.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& v : vertices) centroid += v;
  centroid /= static_cast<double>(vertices.size());
  std::vector<std::pair<double, Eigen::Vector3d>> by_radius;
  by_radius.reserve(vertices.size());
  for (const auto& v : vertices) by_radius.emplace_back((v - centroid).norm(), v);
  std::sort(by_radius.begin(), by_radius.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  double best = 0.0;
  for (std::size_t i = 0; i < by_radius.size(); ++i) {
    if (by_radius[i].first + by_radius[0].first <= best) break;
    for (std::size_t j = i + 1; j < by_radius.size(); ++j) {
      if (by_radius[i].first + by_radius[j].first <= best) break;
      best = std::max(best, (by_radius[i].second - by_radius[j].second).norm());
    }
  }
  return best;
}

double TriangleMesh::SurfaceArea() const {
  double area = 0.0;
  for (const auto& t : triangles) {
    area += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  }
  return area;
}

Eigen::Vector3d TriangleMesh::TriangleNormal(std::size_t i) const {
  const auto& t = triangles[i];
  const Eigen::Vector3d n =
      (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
  const double norm = n.norm();
  return norm > 0 ? Eigen::Vector3d(n / norm) : Eigen::Vector3d::Zero();
}

std::vector<Eigen::Vector3d> TriangleMesh::VertexNormals() const {
  std::vector<Eigen::Vector3d> normals(vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : triangles) {
    // The cross product's length is twice the area: area-weighted by construction.
    const Eigen::Vector3d n =
        (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    for (int k = 0; k < 3; ++k) normals[t[k]] += n;
  }
  for (auto& n : normals) {
    const double norm = n.norm();
    n = norm > 0 ? Eigen::Vector3d(n / norm) : Eigen::Vector3d::UnitZ();
  }
  return normals;
}

TriangleMesh TriangleMesh::Transformed(const Eigen::Isometry3d& X) const {
  TriangleMesh out = *this;
  for (auto& v : out.vertices) v = X * v;
  return out;
}

void WritePlyMesh(const std::string& path, const TriangleMesh& mesh, double scale) {
  std::ofstream out(path);
  if (!out) throw GeometryError(path, "cannot open file for writing");
  const auto normals = mesh.VertexNormals();
  out << "ply\nformat ascii 1.0\ncomment written by binpick\n";
  out << "element vertex " << mesh.vertices.size() << "\n";
  out << "property float x\nproperty float y\nproperty float z\n";
  out << "property float nx\nproperty float ny\nproperty float nz\n";
  out << "element face " << mesh.triangles.size() << "\n";
  out << "property list uchar int vertex_indices\nend_header\n";
  out.precision(9);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = mesh.vertices[i] * scale;
    out << p.x() << " " << p.y() << " " << p.z() << " " << normals[i].x() << " "
        << normals[i].y() << " " << normals[i].z() << "\n";
  }
  for (const auto& t : mesh.triangles) out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  if (!out) throw GeometryError(path, "write failed");
}

void WriteStlMesh(const std::string& path, const TriangleMesh& mesh, double scale) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw GeometryError(path, "cannot open file for writing");
  char header[80] = "binary STL written by binpick";
  out.write(header, sizeof(header));
  const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
  out.write(reinterpret_cast<const char*>(&count), sizeof(count));
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    float record[12];
    const Eigen::Vector3d n = mesh.TriangleNormal(i);
    for (int a = 0; a < 3; ++a) record[a] = static_cast<float>(n[a]);
    for (int v = 0; v < 3; ++v) {
      const Eigen::Vector3d p = mesh.vertices[static_cast<std::size_t>(mesh.triangles[i][v])] * scale;
      for (int a = 0; a < 3; ++a) record[3 + 3 * v + a] = static_cast<float>(p[a]);
    }
    out.write(reinterpret_cast<const char*>(record), sizeof(record));
    const std::uint16_t attributes = 0;
    out.write(reinterpret_cast<const char*>(&attributes), sizeof(attributes));
  }
  if (!out) throw GeometryError(path, "write failed");
}

PointCloud SampleSurface(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed) {
  std::vector<double> cumulative;
  cumulative.reserve(mesh.triangles.size());
  double total = 0.0;
  for (const auto& t : mesh.triangles) {
    total += 0.5 *
             (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
    cumulative.push_back(total);
  }
  if (!(total > 0.0)) throw GeometryError("cannot sample a mesh without surface area");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  PointCloud cloud;
  cloud.points.reserve(count);
  cloud.normals.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double pick = uniform(rng) * total;
    const std::size_t tri = std::min<std::size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
        mesh.triangles.size() - 1);
    const auto& t = mesh.triangles[tri];
    // Uniform in the triangle: reflect (r1, r2) into the lower half of the unit square.
    double r1 = uniform(rng);
    double r2 = uniform(rng);
    if (r1 + r2 > 1.0) {
      r1 = 1.0 - r1;
      r2 = 1.0 - r2;
    }
    const Eigen::Vector3d p = mesh.vertices[t[0]] + r1 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]) +
                              r2 * (mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    cloud.points.push_back(p.cast<float>());
    cloud.normals.push_back(mesh.TriangleNormal(tri).cast<float>());
  }
  cloud.width = static_cast<int>(cloud.points.size());
  return cloud;
}

}  // namespace binpick::geometry
