#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"

namespace binpick::perception {

using geometry::GeometryError;

namespace {

constexpr char kMagic[8] = {'B', 'P', 'P', 'P', 'F', 'v', '0', '3'};
constexpr std::uint64_t kFormatVersion = 7;  // 5: the boundary table; 6: the box turns; 7: flips square to an axis.

std::uint64_t Fnv(std::uint64_t h, const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

template <class T>
void Put(std::ofstream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}
template <class T>
void PutVector(std::ofstream& out, const std::vector<T>& v) {
  Put(out, static_cast<std::uint64_t>(v.size()));
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}
template <class T>
bool Get(std::ifstream& in, T& value) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(&value), sizeof(T)));
}
template <class T>
bool GetVector(std::ifstream& in, std::vector<T>& v, std::uint64_t max_size) {
  std::uint64_t n = 0;
  if (!Get(in, n) || n > max_size) return false;
  v.resize(static_cast<std::size_t>(n));
  return static_cast<bool>(in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T))));
}

}  // namespace

namespace {

std::uint64_t HashParams(std::uint64_t h, const PoseEstimationParams& p) {
  // Field by field (the struct may have padding).
  for (double x : {p.sampling_ratio, p.angle_step_deg, p.scene_sampling_factor, p.cluster_translation_ratio,
                   p.cluster_rotation_deg, p.inlier_ratio, p.inlier_min_m, p.nms_ratio, p.max_shared_surface, p.found_confidence,
                   p.boundary_jump_ratio, p.common_feature_ratio, p.turn_test_confidence}) {
    h = Fnv(h, &x, sizeof x);
  }
  for (int x : {p.reference_stride, p.max_peaks_per_reference, p.clusters_to_refine, p.clusters_per_place, p.clusters_per_result,
                p.icp_iterations, p.model_samples, p.extra_passes, p.place_candidates, p.outline_iterations,
                p.face_starts_per_result, p.settle_iterations}) {
    h = Fnv(h, &x, sizeof x);
  }
  return h;
}

}  // namespace

std::uint64_t PoseEstimator::CacheKey(const geometry::TriangleMesh& mesh, const PoseEstimationParams& p) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  h = Fnv(h, &kFormatVersion, sizeof kFormatVersion);
  for (const auto& v : mesh.vertices) h = Fnv(h, v.data(), sizeof(double) * 3);
  for (const auto& t : mesh.triangles) h = Fnv(h, t.data(), sizeof(t[0]) * 3);
  return HashParams(h, p);
}

std::uint64_t PoseEstimator::CacheKey(const geometry::PointCloud& cloud, const PoseEstimationParams& p) {
  std::uint64_t h = 0xcbf29ce484222325ull ^ 0x5bd1e995ull;  // Seeded apart from meshes.
  h = Fnv(h, &kFormatVersion, sizeof kFormatVersion);
  for (const auto& v : cloud.points) h = Fnv(h, v.data(), sizeof(float) * 3);
  for (const auto& n : cloud.normals) h = Fnv(h, n.data(), sizeof(float) * 3);
  return HashParams(h, p);
}

void PoseEstimator::Save(const std::string& path, std::uint64_t key) const {
  const Impl& m = *impl_;
  // A temporary name of this process's own: processes that build the same model at once (tests
  // run in parallel on an empty cache) each write their own file, and the last rename wins.
  const std::string tmp = path + ".tmp." + std::to_string(static_cast<long>(getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw GeometryError("cannot write the pose model file '" + tmp + "'");
    out.write(kMagic, sizeof kMagic);
    Put(out, key);
    Put(out, m.params);
    Put(out, m.diameter);
    Put(out, m.sample_spacing);
    PutVector(out, m.model);
    PutVector(out, m.dense_model);
    PutVector(out, m.offsets);
    PutVector(out, m.entries);
    PutVector(out, m.mesh_vertices);
    PutVector(out, m.mesh_triangles);
    PutVector(out, m.model_edges);
    PutVector(out, m.edge_offsets);
    PutVector(out, m.edge_entries);
    std::vector<Eigen::Matrix4f> twins;
    for (const auto& S : m.twins) twins.push_back(S.matrix());
    PutVector(out, twins);
    std::vector<Eigen::Matrix4f> turns;
    for (const auto& S : m.turns) turns.push_back(S.matrix());
    PutVector(out, turns);
    if (!out) throw GeometryError("cannot write the pose model file '" + tmp + "'");
  }
  // Written whole, then renamed: a reader never sees half a file.
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw GeometryError("cannot write the pose model file '" + path + "'");
  }
}

std::unique_ptr<PoseEstimator> PoseEstimator::Load(const std::string& path, std::uint64_t key) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return nullptr;
  char magic[sizeof kMagic] = {};
  std::uint64_t file_key = 0;
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0) return nullptr;
  if (!Get(in, file_key) || file_key != key) return nullptr;
  std::unique_ptr<PoseEstimator> estimator(new PoseEstimator());
  Impl& m = *estimator->impl_;
  constexpr std::uint64_t kMax = 1ull << 31;
  if (!Get(in, m.params) || !Get(in, m.diameter) || !Get(in, m.sample_spacing) ||
      !GetVector(in, m.model, kMax) || !GetVector(in, m.dense_model, kMax) ||
      !GetVector(in, m.offsets, kMax) || !GetVector(in, m.entries, kMax) ||
      !GetVector(in, m.mesh_vertices, kMax) || !GetVector(in, m.mesh_triangles, kMax) ||
      !GetVector(in, m.model_edges, kMax) || !GetVector(in, m.edge_offsets, kMax) ||
      !GetVector(in, m.edge_entries, kMax)) {
    return nullptr;
  }
  for (auto* rotations : {&m.twins, &m.turns}) {
    std::vector<Eigen::Matrix4f> stored;
    if (!GetVector(in, stored, 64)) return nullptr;
    for (const auto& T : stored) {
      Eigen::Isometry3f S;
      S.matrix() = T;
      if (!T.allFinite() || (S.linear() * S.linear().transpose() - Eigen::Matrix3f::Identity()).norm() > 1e-3f) return nullptr;
      rotations->push_back(S);
    }
  }
  try {
    m.params.Validate();
  } catch (const GeometryError&) {
    return nullptr;
  }
  if (!(m.diameter > 0) || !std::isfinite(m.diameter)) return nullptr;
  m.Derive();
  m.faces = ModelFaces(m.dense_model, m.diameter);
  // The table must fit the keys and model points it indexes.
  if (m.offsets.size() != static_cast<std::size_t>(m.KeyCount()) + 1 || m.offsets.back() != m.entries.size()) return nullptr;
  if (!std::is_sorted(m.offsets.begin(), m.offsets.end())) return nullptr;
  if (!m.edge_offsets.empty() &&
      (m.edge_offsets.size() != m.offsets.size() || m.edge_offsets.back() != m.edge_entries.size() ||
       !std::is_sorted(m.edge_offsets.begin(), m.edge_offsets.end()))) {
    return nullptr;
  }
  if (m.edge_offsets.empty() && !m.edge_entries.empty()) return nullptr;
  for (const auto* table : {&m.entries, &m.edge_entries}) {
    for (const auto& e : *table) {
      if (e.reference < 0 || static_cast<std::size_t>(e.reference) >= m.model.size()) return nullptr;
    }
  }
  for (const auto& t : m.mesh_triangles) {
    if ((t.array() < 0).any() || (t.array() >= static_cast<int>(m.mesh_vertices.size())).any()) return nullptr;
  }
  return estimator;
}

}  // namespace binpick::perception
