#include <array>
#include <map>
#include <string>
#include <unordered_map>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "binpick/geometry/errors.h"
#include "binpick/perception/internal/pose_estimator.h"
#include "binpick/perception/symmetry.h"

namespace binpick::perception {

using geometry::GeometryError;

void PoseEstimationParams::Validate() const {
  const auto bad = [](const std::string& field) {
    throw GeometryError("pose estimation parameters: " + field);
  };
  if (!(sampling_ratio > 0.005 && sampling_ratio < 0.5)) bad("sampling_ratio must be in (0.005, 0.5)");
  if (!(scene_sampling_factor >= 1 && scene_sampling_factor <= 4)) bad("scene_sampling_factor must be in [1, 4]");
  if (!(angle_step_deg >= 2 && angle_step_deg <= 45)) bad("angle_step_deg must be in [2, 45]");
  if (reference_stride < 1) bad("reference_stride must be at least 1");
  if (max_peaks_per_reference < 1) bad("max_peaks_per_reference must be at least 1");
  if (!(cluster_translation_ratio > 0) || !(cluster_rotation_deg > 0)) bad("cluster thresholds must be positive");
  if (clusters_to_refine < 1) bad("clusters_to_refine must be at least 1");
  if (clusters_per_place < 1) bad("clusters_per_place must be at least 1");
  if (clusters_per_result < 1) bad("clusters_per_result must be at least 1");
  if (icp_iterations < 0) bad("icp_iterations must be >= 0");
  if (!(inlier_ratio > 0) || !(inlier_min_m >= 0)) bad("inlier band must be positive");
  if (!(nms_ratio > 0)) bad("nms_ratio must be positive");
  if (!(max_shared_surface >= 0 && max_shared_surface <= 1)) bad("max_shared_surface must be in [0, 1]");
  if (extra_passes < 0) bad("extra_passes must be >= 0");
  if (!(found_confidence >= 0 && found_confidence <= 1)) bad("found_confidence must be in [0, 1]");
  if (!(boundary_jump_ratio >= 0 && boundary_jump_ratio < 1)) bad("boundary_jump_ratio must be in [0, 1)");
  if (!(common_feature_ratio >= 0)) bad("common_feature_ratio must be >= 0");
  if (!(turn_test_confidence >= 0 && turn_test_confidence <= 1)) bad("turn_test_confidence must be in [0, 1]");
  if (place_candidates < 0) bad("place_candidates must be >= 0");
  if (face_starts_per_result < 0) bad("face_starts_per_result must be >= 0");
  if (outline_iterations < 0) bad("outline_iterations must be >= 0");
  if (settle_iterations < 0) bad("settle_iterations must be >= 0");
  if (model_samples < 100) bad("model_samples must be at least 100");
}

void PoseEstimator::Impl::Derive() {
  voxel = static_cast<float>(params.sampling_ratio * diameter);
  angle_step = static_cast<float>(params.angle_step_deg * M_PI / 180.0);
  angle_bins = static_cast<int>(std::ceil(M_PI / angle_step));
  alpha_bins = static_cast<int>(std::ceil(2 * M_PI / angle_step));
  BuildAngleTable();
  model_frames.clear();
  for (const auto& op : model) model_frames.push_back(LocalFrame(op));
}

std::uint32_t PoseEstimator::Impl::KeyCount() const {
  const std::uint32_t A = static_cast<std::uint32_t>(angle_bins);
  const std::uint32_t distance_bins = static_cast<std::uint32_t>(1.05 * diameter / voxel) + 2;
  return distance_bins * A * A * A;
}

// `samples`: oriented surface samples to voxelise for the feature table; `dense`: the
// verification and ICP samples; `spacing`: their mean distance.
void PoseEstimator::Impl::Build(const std::vector<OrientedPoint>& samples, std::vector<OrientedPoint> dense,
                                double spacing) {
  Derive();
  model = VoxelDownsample(samples, voxel);
  dense_model = std::move(dense);
  turns = SelfAligned(BoxTurns(dense_model), dense_model, static_cast<float>(diameter));
  faces = ModelFaces(dense_model, diameter);
  sample_spacing = spacing;
  model_frames.clear();
  for (const auto& op : model) model_frames.push_back(LocalFrame(op));
  BuildTable(model, [this](const OrientedPoint& r, const OrientedPoint& i, bool& ok) { return Key(r, i, ok); }, offsets,
             entries);
}

void PoseEstimator::Impl::BuildEdgeTable() {
  BuildTable(model_edges, [this](const OrientedPoint& r, const OrientedPoint& e, bool& ok) { return Key<true>(r, e, ok); },
             edge_offsets, edge_entries);
}

namespace {

// Line samples gathered per voxel: the mean position and the mean direction, summed
// sign-aligned (a line has no sign); a cell whose directions disagree (lines meeting at a
// corner) is left out.
class LineCells {
 public:
  explicit LineCells(float cell) : cell_(cell) {}
  void Add(const Eigen::Vector3f& p, const Eigen::Vector3f& dir) {
    auto& [sum, count] = cells_.try_emplace(CellKey(p, cell_), OrientedPoint{Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero()}, 0).first->second;
    sum.p += p;
    sum.n += (count == 0 || sum.n.dot(dir) >= 0) ? dir : Eigen::Vector3f(-dir);
    ++count;
  }
  [[nodiscard]] std::vector<OrientedPoint> Points() const {
    std::vector<OrientedPoint> out;
    for (const auto& [key, value] : cells_) {
      const float norm = value.first.n.norm();
      if (norm < 0.8f * static_cast<float>(value.second)) continue;
      out.push_back({value.first.p / static_cast<float>(value.second), value.first.n / norm});
    }
    SortByPosition(out);
    return out;
  }

 private:
  float cell_;
  std::unordered_map<std::int64_t, std::pair<OrientedPoint, int>> cells_;
};

// Samples of the mesh's convex edges, one per `cell` voxel, with the edge's direction: creases
// (neighbouring faces more than 30 degrees apart, the neighbour turning away from the face)
// and rounded edges (from the dense surface samples, below). These are where a part's outline
// in a depth image can lie; the outline of a broad curved side depends on the view and is not
// here.
std::vector<OrientedPoint> ConvexEdges(const geometry::TriangleMesh& mesh, const std::vector<OrientedPoint>& dense, float cell) {
  // Vertices welded by position, to 0.1 micrometre (an STL repeats them per triangle).
  std::map<std::array<std::int64_t, 3>, int> weld;
  std::vector<int> id(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    const std::array<std::int64_t, 3> at{std::llround(v.x() * 1e7), std::llround(v.y() * 1e7), std::llround(v.z() * 1e7)};
    id[i] = weld.try_emplace(at, static_cast<int>(i)).first->second;
  }
  std::unordered_map<std::uint64_t, std::vector<std::pair<int, int>>> faces_of_edge;  // (triangle, opposite vertex)
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int a = id[static_cast<std::size_t>(mesh.triangles[t][k])], b = id[static_cast<std::size_t>(mesh.triangles[t][(k + 1) % 3])];
      const int c = mesh.triangles[t][(k + 2) % 3];
      if (a == b) continue;
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
      faces_of_edge[key].push_back({static_cast<int>(t), c});
    }
  }
  LineCells cells(cell);
  const double cos_crease = std::cos(30 * M_PI / 180);
  for (const auto& [key, faces] : faces_of_edge) {
    if (faces.size() != 2) continue;
    const Eigen::Vector3d n0 = mesh.TriangleNormal(static_cast<std::size_t>(faces[0].first));
    const Eigen::Vector3d n1 = mesh.TriangleNormal(static_cast<std::size_t>(faces[1].first));
    if (n0.squaredNorm() < 0.5 || n1.squaredNorm() < 0.5 || n0.dot(n1) > cos_crease) continue;
    const Eigen::Vector3d a = mesh.vertices[static_cast<std::size_t>(key >> 32)];
    const Eigen::Vector3d b = mesh.vertices[static_cast<std::size_t>(key & 0xffffffffu)];
    // Convex: the second face's far vertex lies behind the first face's plane.
    if (n0.dot(mesh.vertices[static_cast<std::size_t>(faces[1].second)] - a) > 0) continue;
    const double length = (b - a).norm();
    if (!(length > 0)) continue;
    const Eigen::Vector3f dir = ((b - a) / length).cast<float>();
    const int samples = std::max(1, static_cast<int>(std::ceil(length / (0.25 * cell))));
    for (int s = 0; s < samples; ++s) cells.Add((a + (b - a) * ((s + 0.5) / samples)).cast<float>(), dir);
  }
  // Rounded edges (a fillet is many small faces, none 30 degrees from the next): surface
  // samples whose normals within half a voxel turn about one axis by more than about 30
  // degrees (the normals' second moment has a second eigenvalue above 0.07 and a small third),
  // the surface bending away (convex). The axis is the edge's direction.
  const SpatialHash hash(Positions(dense), 0.5f * cell);
  for (const OrientedPoint& q : dense) {
    Eigen::Matrix3f moment = Eigen::Matrix3f::Zero();
    float bend = 0;
    int k = 0;
    hash.ForEachWithin(q.p, 0.5f * cell, [&](int j) {
      const OrientedPoint& o = dense[static_cast<std::size_t>(j)];
      moment += o.n * o.n.transpose();
      bend += q.n.dot(o.p - q.p);
      ++k;
    });
    if (k < 6 || !(bend < 0)) continue;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eig(moment / static_cast<float>(k));
    const Eigen::Vector3f l = eig.eigenvalues();  // Ascending.
    if (l(1) > 0.07f && l(0) < 0.3f * l(1)) cells.Add(q.p, eig.eigenvectors().col(0).normalized());
  }
  return cells.Points();
}

}  // namespace

PoseEstimator::PoseEstimator() : impl_(std::make_unique<Impl>()) {}

PoseEstimator::PoseEstimator(const geometry::TriangleMesh& mesh, const PoseEstimationParams& params)
    : impl_(std::make_unique<Impl>()) {
  params.Validate();
  if (mesh.triangles.empty()) throw GeometryError("pose estimation: the model mesh is empty");
  Impl& m = *impl_;
  m.params = params;
  m.diameter = mesh.Diameter();
  if (!(m.diameter > 0)) throw GeometryError("pose estimation: the model has no extent");
  const geometry::PointCloud samples = geometry::SampleSurface(mesh, 40000, 1);
  std::vector<OrientedPoint> all;
  for (std::size_t i = 0; i < samples.size(); ++i) all.push_back({samples.points[i], samples.normals[i]});
  const geometry::PointCloud dense = geometry::SampleSurface(mesh, static_cast<std::size_t>(params.model_samples), 2);
  std::vector<OrientedPoint> dense_points;
  for (std::size_t i = 0; i < dense.size(); ++i) dense_points.push_back({dense.points[i], dense.normals[i]});
  m.Build(all, std::move(dense_points), std::sqrt(mesh.SurfaceArea() / static_cast<double>(dense.size())));
  for (const auto& v : mesh.vertices) m.mesh_vertices.push_back(v.cast<float>());
  m.mesh_triangles = mesh.triangles;
  m.model_edges = ConvexEdges(mesh, m.dense_model, m.voxel);
  m.BuildEdgeTable();
  // Twins: symmetric to 4% of the diameter (at least 3 mm) but not at the default tolerance.
  const SymmetryReport exact = DetectSymmetries(mesh);
  const SymmetryReport near = DetectSymmetries(mesh, std::max(0.04 * m.diameter, 0.003));
  // A rotation the model's exact symmetries already make the same pose.
  const auto known = [&](const Eigen::Isometry3d& S) {
    const Eigen::AngleAxisd aa(S.linear());
    return std::any_of(exact.discrete.begin(), exact.discrete.end(), [&](const Eigen::Isometry3d& E) {
             return RotationAngle(E.linear().cast<float>(), S.linear().cast<float>()) < 5 * M_PI / 180 &&
                    (E.translation() - S.translation()).norm() < 0.01 * m.diameter;
           }) ||
           std::any_of(exact.continuous.begin(), exact.continuous.end(), [&](const ContinuousSymmetry& c) {
             return std::abs(c.axis.dot(aa.axis())) > std::cos(5 * M_PI / 180);
           });
  };
  for (const Eigen::Isometry3d& S : near.discrete) {
    if (!known(S)) m.twins.push_back(S.cast<float>());
  }
  m.turns.erase(std::remove_if(m.turns.begin(), m.turns.end(), [&](const Eigen::Isometry3f& S) { return known(S.cast<double>()); }),
                m.turns.end());
}

PoseEstimator::PoseEstimator(const geometry::PointCloud& cloud, const PoseEstimationParams& params)
    : impl_(std::make_unique<Impl>()) {
  params.Validate();
  if (cloud.size() < 10) throw GeometryError("pose estimation: the model cloud has fewer than 10 points");
  if (!cloud.has_normals() || cloud.normals.size() != cloud.size()) {
    throw GeometryError("pose estimation: the model cloud has no normals");
  }
  std::vector<OrientedPoint> all;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    const Eigen::Vector3f& n = cloud.normals[i];
    if (!p.allFinite()) continue;  // Missing data of an organised cloud.
    if (!n.allFinite() || std::abs(n.norm() - 1.0f) > 1e-2f) {
      throw GeometryError("pose estimation: model cloud point " + std::to_string(i) + " has no unit normal");
    }
    all.push_back({p, n});
  }
  if (all.size() < 10) throw GeometryError("pose estimation: the model cloud has fewer than 10 finite points");
  Impl& m = *impl_;
  m.params = params;
  // Exact diameter over at most 20,000 points (every n-th beyond that).
  const std::size_t step = std::max<std::size_t>(1, all.size() / 20000);
  double d2 = 0;
  for (std::size_t i = 0; i < all.size(); i += step) {
    for (std::size_t j = i + step; j < all.size(); j += step) d2 = std::max(d2, static_cast<double>((all[i].p - all[j].p).squaredNorm()));
  }
  m.diameter = std::sqrt(d2);
  if (!(m.diameter > 0)) throw GeometryError("pose estimation: the model has no extent");
  // Dense samples: the cloud itself, thinned to about model_samples; spacing from the median
  // nearest-neighbour distance.
  std::vector<OrientedPoint> dense;
  const std::size_t dense_step = std::max<std::size_t>(1, all.size() / static_cast<std::size_t>(params.model_samples));
  for (std::size_t i = 0; i < all.size(); i += dense_step) dense.push_back(all[i]);
  std::vector<Eigen::Vector3f> positions = Positions(dense);
  const SpatialHash hash(positions, static_cast<float>(0.02 * m.diameter));
  std::vector<float> nearest;
  for (std::size_t i = 0; i < positions.size(); i += std::max<std::size_t>(1, positions.size() / 500)) {
    float best = std::numeric_limits<float>::infinity();
    hash.ForEachWithin(positions[i], static_cast<float>(0.02 * m.diameter), [&](int j) {
      if (static_cast<std::size_t>(j) != i) best = std::min(best, (positions[static_cast<std::size_t>(j)] - positions[i]).norm());
    });
    if (std::isfinite(best)) nearest.push_back(best);
  }
  double spacing = 0.005 * m.diameter;
  if (!nearest.empty()) {
    std::nth_element(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2), nearest.end());
    spacing = nearest[nearest.size() / 2];
  }
  m.Build(all, std::move(dense), spacing);
}

PoseEstimator::~PoseEstimator() = default;
double PoseEstimator::diameter() const { return impl_->diameter; }
std::size_t PoseEstimator::model_points() const { return impl_->model.size(); }
std::size_t PoseEstimator::table_entries() const { return impl_->entries.size(); }

std::vector<Eigen::Isometry3d> PoseEstimator::twins() const {
  std::vector<Eigen::Isometry3d> out;
  for (const auto& S : impl_->twins) out.push_back(S.cast<double>());
  return out;
}

std::vector<Eigen::Isometry3d> PoseEstimator::turns() const {
  std::vector<Eigen::Isometry3d> out;
  for (const auto& S : impl_->turns) out.push_back(S.cast<double>());
  return out;
}

}  // namespace binpick::perception
