#include "perception/pose_estimation.h"

#include <unistd.h>
#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <future>
#include <mutex>
#include <numeric>
#include <optional>
#include <thread>
#include <unordered_map>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "perception/geometry/errors.h"
#include "perception/internal/spatial_hash.h"
#include "perception/symmetry.h"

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

namespace {

using internal::CellKey;
using internal::SpatialHash;

struct OrientedPoint {
  Eigen::Vector3f p;
  Eigen::Vector3f n;  // Unit.
};

// Points gathered from a hash map, in a deterministic order regardless of the map's.
void SortByPosition(std::vector<OrientedPoint>& points) {
  std::sort(points.begin(), points.end(), [](const OrientedPoint& a, const OrientedPoint& b) {
    return std::tie(a.p.x(), a.p.y(), a.p.z()) < std::tie(b.p.x(), b.p.y(), b.p.z());
  });
}

// Averages points and normals per voxel. The points are sorted by cell (a hash map of cells
// cost five times as much on a 50k-point scene) and summed in input order within each.
std::vector<OrientedPoint> VoxelDownsample(const std::vector<OrientedPoint>& in, float cell) {
  std::vector<std::pair<std::int64_t, std::uint32_t>> keyed(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) keyed[i] = {CellKey(in[i].p, cell), static_cast<std::uint32_t>(i)};
  std::sort(keyed.begin(), keyed.end());
  std::vector<OrientedPoint> out;
  for (std::size_t begin = 0; begin < keyed.size();) {
    std::size_t end = begin;
    OrientedPoint sum{Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero()};
    for (; end < keyed.size() && keyed[end].first == keyed[begin].first; ++end) {
      sum.p += in[keyed[end].second].p;
      sum.n += in[keyed[end].second].n;
    }
    const float count = static_cast<float>(end - begin);
    begin = end;
    const float norm = sum.n.norm();
    if (norm < 1e-3f * count) continue;  // Normals cancel: an edge, unusable.
    out.push_back({sum.p / count, sum.n / norm});
  }
  SortByPosition(out);
  return out;
}

std::vector<Eigen::Vector3f> Positions(const std::vector<OrientedPoint>& points) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points.size());
  for (const auto& op : points) out.push_back(op.p);
  return out;
}

// The rigid map taking p to the origin and n onto +x.
Eigen::Isometry3f LocalFrame(const OrientedPoint& op) {
  const Eigen::Quaternionf q = Eigen::Quaternionf::FromTwoVectors(op.n, Eigen::Vector3f::UnitX());
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = -(T.linear() * op.p);
  return T;
}

double RotationAngle(const Eigen::Matrix3f& a, const Eigen::Matrix3f& b) {
  const double c = ((a.transpose() * b).trace() - 1.0) / 2.0;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

// Whether a and b are one pose to the pose clustering: centres within t_thr (m), rotations
// within r_thr (rad).
bool SamePose(const Eigen::Isometry3f& a, const Eigen::Isometry3f& b, float t_thr, double r_thr) {
  return (a.translation() - b.translation()).norm() < t_thr && RotationAngle(a.linear(), b.linear()) < r_thr;
}

struct PairEntry {
  std::int32_t reference;  // Model reference point.
  float alpha;             // Angle of the other point about x in the reference's local frame.
};

// What refinement and verification look at in one frame.
struct SceneView {
  const DepthFrame* frame;
  const std::vector<OrientedPoint>* fine;  // The ICP cloud...
  const SpatialHash* fine_hash;            // ...and its index.
  float band;                              // Verification inlier band, m.
  float nearest;                           // Nearest measured depth, m (Nearest).
};

// The nearest measured depth of the frame, m; 0 without a projector (only Lit, which needs
// one, asks) or a measurement.
float Nearest(const DepthFrame& frame) {
  if (!frame.projector_S) return 0.0f;
  float nearest = std::numeric_limits<float>::infinity();
  for (const float d : frame.depth.depth) {
    if (d > 0 && d < nearest) nearest = d;
  }
  return std::isfinite(nearest) ? nearest : 0.0f;
}

// The model's depth over its image bounding box [u0, u1) x [v0, v1) (Impl::Render).
struct Rendering {
  std::vector<float> z;
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  // The depth at pixel (u, v); infinity where the model is not, inside the box or out of it.
  [[nodiscard]] float At(int u, int v) const {
    return (u >= u0 && v >= v0 && u < u1 && v < v1) ? z[static_cast<std::size_t>(v - v0) * (u1 - u0) + (u - u0)]
                                                    : std::numeric_limits<float>::infinity();
  }
};

// A silhouette pixel (u, v) of a rendering at X matched to the measured outline: the model point
// seen there (model frame), the outline's outward normal in the image, and how far along that
// normal, in pixels, the measured outline lies from the rendered one.
struct OutlineMatch {
  Eigen::Vector3f p;
  Eigen::Vector2f n;
  Eigen::Vector2f uv;
  float offset;
};

// The turn test's turns (defined with the constructors).
std::vector<Eigen::Isometry3f> BoxTurns(const std::vector<OrientedPoint>& samples);
std::vector<Eigen::Isometry3f> SelfAligned(std::vector<Eigen::Isometry3f> turns, const std::vector<OrientedPoint>& model,
                                           float diameter);

// A planar region: the frame of its least-area bounding rectangle (origin at the rectangle's
// centre, z the region's normal, x along the longer side) and the rectangle's sides.
struct PlanarRegion {
  Eigen::Isometry3f F = Eigen::Isometry3f::Identity();
  float length = 0, width = 0;  // m, length >= width.
};

// The PlanarRegion of `points` in the plane through their mean with the unit normal n: the
// least-area bounding rectangle over turns of one degree.
PlanarRegion FitRegion(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& n) {
  PlanarRegion out;
  if (points.empty()) return out;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<float>(points.size());
  const Eigen::Vector3f a = n.unitOrthogonal(), b = n.cross(a);
  std::vector<Eigen::Vector2f> q;
  q.reserve(points.size());
  for (const auto& p : points) q.push_back({a.dot(p - mean), b.dot(p - mean)});
  float best_area = std::numeric_limits<float>::infinity(), best_turn = 0;
  Eigen::Vector2f best_lo = Eigen::Vector2f::Zero(), best_hi = Eigen::Vector2f::Zero();
  for (int deg = 0; deg < 90; ++deg) {
    const float t = static_cast<float>(deg * M_PI / 180.0), c = std::cos(t), s = std::sin(t);
    Eigen::Vector2f lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
    for (const auto& x : q) {
      const Eigen::Vector2f r(c * x.x() + s * x.y(), -s * x.x() + c * x.y());
      lo = lo.cwiseMin(r);
      hi = hi.cwiseMax(r);
    }
    const float area = (hi - lo).prod();
    if (area < best_area) {
      best_area = area;
      best_turn = t;
      best_lo = lo;
      best_hi = hi;
    }
  }
  const float c = std::cos(best_turn), s = std::sin(best_turn);
  Eigen::Vector3f x = c * a + s * b;
  const Eigen::Vector3f y = -s * a + c * b;
  const Eigen::Vector2f mid = 0.5f * (best_lo + best_hi), side = best_hi - best_lo;
  out.length = side.x();
  out.width = side.y();
  if (out.width > out.length) {
    std::swap(out.length, out.width);
    x = y;
  }
  out.F.linear().col(0) = x;
  out.F.linear().col(1) = n.cross(x);
  out.F.linear().col(2) = n;
  out.F.translation() = mean + mid.x() * (c * a + s * b) + mid.y() * y;
  return out;
}

// The model's planar faces of at least 2% of its surface samples (z: the outward normal), most
// samples first: greedily, the plane through a sample that gathers most of the samples not yet
// in a face, those within 5 degrees of its normal and 0.005 x `diameter` of it. Seeds are every 64th sample
// and counted over every 4th (a face of 2% holds several seeds; every seed on a plane gathers
// the same samples): at every 16th over all of them, obj_25's faces took 0.4 s, there at every
// build and every load from the cache.
std::vector<PlanarRegion> ModelFaces(const std::vector<OrientedPoint>& dense, double diameter) {
  const float tol = 0.005f * static_cast<float>(diameter);
  std::vector<PlanarRegion> faces;
  std::vector<bool> taken(dense.size(), false);
  const float cos_max = std::cos(static_cast<float>(5.0 * M_PI / 180.0));
  const auto member = [&](const OrientedPoint& seed, std::size_t j) {
    return !taken[j] && seed.n.dot(dense[j].n) > cos_max && std::abs(seed.n.dot(dense[j].p - seed.p)) < tol;
  };
  const std::size_t least = std::max<std::size_t>(3, dense.size() / 200);  // 2%, of every 4th.
  for (;;) {
    std::size_t best = 0, best_seed = 0;
    for (std::size_t i = 0; i < dense.size(); i += 64) {
      if (taken[i]) continue;
      std::size_t n = 0;
      for (std::size_t j = 0; j < dense.size(); j += 4) n += member(dense[i], j);
      if (n > best) {
        best = n;
        best_seed = i;
      }
    }
    if (best < least) break;
    const OrientedPoint seed = dense[best_seed];
    std::vector<Eigen::Vector3f> points;
    Eigen::Vector3f n = Eigen::Vector3f::Zero();
    for (std::size_t j = 0; j < dense.size(); ++j) {
      if (!member(seed, j)) continue;
      taken[j] = true;
      points.push_back(dense[j].p);
      n += dense[j].n;
    }
    faces.push_back(FitRegion(points, n.normalized()));
  }
  return faces;
}

// A verified pose and the pixels (v * width + u) its rendering explains: measured within the
// band.
struct Verified {
  Detection det;
  std::vector<std::int32_t> explained;
  // The rendering verified, where the caller keeps it for the contest and the polish
  // (RefineAndVerify, Try); empty otherwise, or when the pose is off the image. It is of the pose
  // before det.X_SO's rotation was projected back onto a rotation matrix (some 1e-4 apart).
  Rendering rendering;
};

}  // namespace

struct PoseEstimator::Impl {
  PoseEstimationParams params;
  double diameter = 0;
  float voxel = 0;         // m
  float angle_step = 0;    // rad
  int angle_bins = 0;      // Feature angle bins over [0, pi].
  int alpha_bins = 0;      // Vote angle bins over [-pi, pi).
  std::vector<OrientedPoint> model;        // Downsampled, in the model frame.
  std::vector<OrientedPoint> dense_model;  // Surface samples for ICP and verification.
  double sample_spacing = 0;               // m: mean distance between dense samples.
  std::vector<Eigen::Isometry3f> model_frames;
  // The feature table, dense: the entries of key k are entries[offsets[k] .. offsets[k + 1]).
  std::vector<std::uint32_t> offsets;
  std::vector<PairEntry> entries;

  // Angle bin of acos(c) by table (acos per feature was most of the voting time): 4096 cells
  // over c in [-1, 1], each holding the bin of its centre; at most 0.03 degrees off at a bin edge.
  std::vector<std::uint8_t> angle_bin_of_cos;
  std::uint32_t right_angle_bin = 0;
  void BuildAngleTable() {
    right_angle_bin = static_cast<std::uint32_t>(std::min(static_cast<int>((M_PI / 2) / angle_step), angle_bins - 1));
    constexpr int kCells = 4096;
    angle_bin_of_cos.resize(kCells);
    for (int i = 0; i < kCells; ++i) {
      const double c = -1.0 + (i + 0.5) * 2.0 / kCells;
      angle_bin_of_cos[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(
          std::min(static_cast<int>(std::acos(c) / angle_step), angle_bins - 1));
    }
  }
  std::uint32_t AngleBin(float c) const {
    const int i = static_cast<int>((std::clamp(c, -1.0f, 1.0f) + 1.0f) * 2048.0f);
    return angle_bin_of_cos[static_cast<std::size_t>(std::min(i, 4095))];
  }

  // The feature key of the pair (a, b): b a surface point, or with kLine a boundary point
  // whose n is its line's direction (below).
  template <bool kLine = false>
  std::uint32_t Key(const OrientedPoint& a, const OrientedPoint& b, bool& ok) const {
    const Eigen::Vector3f d = b.p - a.p;
    const float dist = d.norm();
    ok = dist > 1e-9f && dist <= diameter * 1.05;
    if (!ok) return 0;
    const Eigen::Vector3f dn = d / dist;
    const std::uint32_t f0 = static_cast<std::uint32_t>(dist / voxel);
    const std::uint32_t f1 = AngleBin(a.n.dot(dn));
    const float c2 = b.n.dot(dn), c3 = a.n.dot(b.n);
    const std::uint32_t f2 = AngleBin(kLine ? std::abs(c2) : c2);
    const std::uint32_t f3 = AngleBin(kLine ? std::abs(c3) : c3);
    // Coplanar pairs (parallel normals, both perpendicular to the line between the points) say
    // nothing but "plane": bin floors and part faces are full of them, and their votes both
    // swamp the accumulator and cost most of the voting time. Neither model nor scene uses them.
    if (!kLine && f3 == 0 && f1 == right_angle_bin && f2 == right_angle_bin) {
      ok = false;
      return 0;
    }
    const std::uint32_t A = static_cast<std::uint32_t>(angle_bins);
    return ((f0 * A + f1) * A + f2) * A + f3;
  }

  // Surface-to-boundary pairs (Choi et al., ICRA 2012): a part seen face-on shows one plane,
  // whose pairs never vote (above), and its outline. The outline is where the depth image
  // jumps; on the model it is a convex crease or rounded edge. `model_edges` holds samples of
  // those (n: the edge's direction, sign arbitrary); the boundary table is keyed by
  // Key<true>: (distance, angle(n_r, d), angle(l, d), angle(n_r, l)), the last two folded to
  // [0, pi/2] since a line has no sign. Empty for a model cloud (no mesh edges).
  std::vector<OrientedPoint> model_edges;
  std::vector<std::uint32_t> edge_offsets;
  std::vector<PairEntry> edge_entries;
  // The table of pairs (model point, edge sample), from model_edges.
  void BuildEdgeTable();
  // A dense feature table of the pairs (model point r, partner i), keyed by key_of(r, i, ok),
  // the model point paired with itself left out.
  template <class KeyOf>
  void BuildTable(const std::vector<OrientedPoint>& partners, KeyOf key_of, std::vector<std::uint32_t>& table_offsets,
                  std::vector<PairEntry>& table_entries) const {
    const std::uint32_t keys = KeyCount();
    std::vector<std::pair<std::uint32_t, PairEntry>> keyed;
    for (std::size_t r = 0; r < model.size(); ++r) {
      for (std::size_t i = 0; i < partners.size(); ++i) {
        if (&partners == &model && i == r) continue;
        bool ok = false;
        const std::uint32_t key = key_of(model[r], partners[i], ok);
        if (!ok || key >= keys) continue;
        const Eigen::Vector3f q = model_frames[r] * partners[i].p;
        keyed.push_back({key, {static_cast<std::int32_t>(r), std::atan2(q.z(), q.y())}});
      }
    }
    std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    table_offsets.assign(keys + 1, 0);
    for (const auto& [key, entry] : keyed) ++table_offsets[key + 1];
    for (std::uint32_t k = 0; k < keys; ++k) table_offsets[k + 1] += table_offsets[k];
    table_entries.clear();
    table_entries.reserve(keyed.size());
    for (const auto& [key, entry] : keyed) table_entries.push_back(entry);
  }

  // Near symmetries that are not symmetries: rotations S (model frame) under which the surface
  // nearly maps onto itself. X * S is then a twin of pose X that verification must tell apart.
  std::vector<Eigen::Isometry3f> twins;
  // BoxTurns, each moved to where the turned model best overlays the model (SelfAligned):
  // where a detection of the wrong turn converges, seen from the right one. The turn test's.
  std::vector<Eigen::Isometry3f> turns;
  // The model's planar faces (ModelFaces; not stored, derived from dense_model).
  std::vector<PlanarRegion> faces;
  // The model laid with a face onto a measured planar region (z towards the camera) whose
  // sides are that face's to 15% and 2 mm: the face's rectangle on the region's, in its two
  // half turns about the normal (four quarter turns for a face whose sides are within 25% of
  // each other: a region seen partly, or a face that is no rectangle, matches such a face's
  // sides either way round; obj_25's end faces are 0.8).
  [[nodiscard]] std::vector<Eigen::Isometry3f> FaceStarts(const PlanarRegion& region) const {
    std::vector<Eigen::Isometry3f> out;
    const auto fits = [](float measured, float side) { return std::abs(measured - side) <= 0.15f * side + 0.002f; };
    for (const PlanarRegion& f : faces) {
      if (!fits(region.length, f.length) || !fits(region.width, f.width)) continue;
      const int turns_about_normal = f.width >= 0.75f * f.length ? 4 : 2;
      for (int k = 0; k < turns_about_normal; ++k) {
        const float angle = static_cast<float>(2 * M_PI * k / turns_about_normal);
        out.push_back(region.F * Eigen::AngleAxisf(angle, Eigen::Vector3f::UnitZ()) * f.F.inverse());
      }
    }
    return out;
  }

  // The mesh, for rendering (empty for a model cloud).
  std::vector<Eigen::Vector3f> mesh_vertices;
  std::vector<Eigen::Vector3i> mesh_triangles;

  // The model's depth at X_SO over its image bounding box: z per pixel, infinity where the
  // model is not. A mesh is rasterised (exact silhouette, perspective-correct depth, back faces
  // culled); a model cloud is splatted, each sample covering its share of the surface.
  [[nodiscard]] Rendering Render(const Eigen::Isometry3f& X, const geometry::PinholeIntrinsics& K) const;

  // Point-to-plane ICP from X against the fine scene, `iterations` steps at most.
  [[nodiscard]] Eigen::Isometry3f Icp(const SceneView& s, Eigen::Isometry3f X, int iterations) const;
  // settle_iterations more ICP steps at the final radius with twice the model points of Icp's second half
  // (every 4th dense sample), for the poses the twin test and the place search decide between:
  // Icp leaves a face-on part loose across the line of sight by up to a few millimetres, and
  // the evidence where two renderings differ then measures the bands along their outlines
  // rather than what tells them apart.
  [[nodiscard]] Eigen::Isometry3f Settle(const SceneView& s, Eigen::Isometry3f X) const;
  // One Gauss-Newton step of AddPlaneTerms at X (radius, stride). False when ICP should stop:
  // too few pairs or a step that is not finite (X untouched), or converged (X has taken it).
  bool IcpStep(const SceneView& s, float radius, std::size_t stride, Eigen::Isometry3f& X) const;
  // One step's point-to-plane terms at X (every stride-th dense sample, correspondences within
  // radius) added to the normal equations A x = b; the pairs found.
  int AddPlaneTerms(const SceneView& s, const Eigen::Isometry3f& X, float radius, std::size_t stride,
                    Eigen::Matrix<double, 6, 6>& A, Eigen::Matrix<double, 6, 1>& b) const;
  // Where the outline of the rendering `r` at X meets the part's measured outline.
  [[nodiscard]] std::vector<OutlineMatch> OutlineMatches(const SceneView& s, const Eigen::Isometry3f& X,
                                                         const Rendering& r) const;
  // Outline alignment: point-to-plane at ICP's final radius together with the outline's matches,
  // outline_iterations steps from X (rendered as `r`). Pins the directions across the line of
  // sight, which the faces of a box-like part seen from above leave loose.
  [[nodiscard]] Eigen::Isometry3f AlignOutline(const SceneView& s, Eigen::Isometry3f X, const Rendering& r) const;
  // A reported detection aligned to the outline, kept when it is confirmed at least as well.
  // `r` is d's rendering (Verified::rendering).
  void Polish(const SceneView& s, Detection& d, const Rendering& r) const;
  // Compares the model's rendering at X (`rendering`) with the measured depth (the
  // confidence's terms).
  [[nodiscard]] Verified Verify(const SceneView& s, const Eigen::Isometry3f& X, const Rendering& rendering,
                                int votes) const;
  [[nodiscard]] Verified Verify(const SceneView& s, const Eigen::Isometry3f& X, int votes) const {
    return Verify(s, X, Render(X, s.frame->K), votes);
  }
  // Evidence for poses A and B (their renderings) where they differ: +1 a pixel where the
  // measured depth agrees with the pose, -1 where it is seen through it, and, when the frame
  // knows its projector, -1 where nothing was measured though the pose's surface there would
  // have been (Lit).
  [[nodiscard]] std::pair<int, int> TwinEvidence(const SceneView& s, const Rendering& A, const Rendering& B) const;
  // Whether the sensor would have measured the surface rendering `r` shows at pixel (u, v) (in
  // its interior, where it is smooth): seen within kMaxIncidence of its normal, facing the
  // projector, and with nothing between it and the projector, neither what was measured (each
  // measured pixel taken as the top of a solid, as over a bin) nor the model itself. False
  // without a projector, and wherever it cannot tell.
  [[nodiscard]] bool Lit(const SceneView& s, const Rendering& r, int u, int v) const;
  // Whether pose B (rendering `b`) rather than A (`a`) is the part, by TwinEvidence; `certainty`
  // is how clear the decision is: 1 from a margin of one half down to 0.5 for a tie.
  [[nodiscard]] bool PreferSecond(const SceneView& s, const Rendering& a, const Rendering& b, double& certainty) const;
  // A quick look at a pose without rendering it: of every 16th camera-facing model point at X,
  // the share that lands within `tol` of the measured depth, less the share the sensor sees
  // through.
  [[nodiscard]] double Look(const DepthFrame& frame, const Eigen::Isometry3f& X, float tol) const;
  // The place search's quick-look tolerance: 0.05 x diameter (or the band).
  [[nodiscard]] float PlaceTolerance(const SceneView& s) const {
    return std::max(0.05f * static_cast<float>(diameter), s.band);
  }
  // A kept detection's pose and its quick looks, at PlaceTolerance and at the band.
  struct Place {
    Eigen::Isometry3f X;
    double look = 0, look_band = 0;
  };
  [[nodiscard]] Place PlaceOf(const SceneView& s, const Eigen::Isometry3f& X) const;
  // Whether a start whose quick look at PlaceTolerance is `look` is worth refining at `place`:
  // one that looks far worse than the kept pose could not contend (Contest's kContender).
  // Before ICP; Try screens again after it. On the 30 development bins of obj_25, every part
  // asked, the two screens kept the parts found (443 against 444) and cut what the search adds
  // to a frame from about 370 to 60 ms.
  static bool Promising(double look, const Place& place) { return look >= 0.7 * place.look; }
  // The place's pose in each turn of the box that is Promising: the place search's first starts.
  [[nodiscard]] std::vector<Eigen::Isometry3f> TurnStarts(const SceneView& s, const Place& place) const {
    std::vector<Eigen::Isometry3f> out;
    for (const Eigen::Isometry3f& T : turns) {
      const Eigen::Isometry3f X0 = place.X * T;
      if (Promising(Look(*s.frame, X0, PlaceTolerance(s)), place)) out.push_back(X0);
    }
    return out;
  }
  // A pose tried at a kept detection's place (the place search), from a Promising start:
  // refined, rendered, verified. Left unrendered (confidence 0) when ICP takes it off the place
  // (to a neighbour) or back to the place's own pose, or when its quick look at the band says
  // it could not contend.
  [[nodiscard]] Verified Try(const SceneView& s, const Eigen::Isometry3f& X0, const Place& place) const;
  // The place search's decision for the verified pose `v` (with its rendering, as
  // RefineAndVerify returns it) among the poses Try refined at v's place: those it rendered
  // (still at the place, within nms_ratio x diameter) and confirmed at least kContender x as
  // well (the surface term) are taken best first, and each replaces the pose so far when it is
  // another pose (cluster_rotation_deg apart) and the twin evidence (TwinEvidence) sides with
  // it by kLeastEvidence pixels or more. The winner's confidence is scaled by the last
  // decision's certainty. Whether `v` changed.
  bool Contest(const SceneView& s, Verified& v, std::vector<Verified>& tried) const;
  // ICP from X0, verification, and the twin decision: what Detect does with one cluster.
  [[nodiscard]] Verified RefineAndVerify(const SceneView& s, const Eigen::Isometry3f& X0, int votes) const;

  // Oriented scene points from the frame's depth image, cropped to its region of interest;
  // sampled about as densely as the finest use needs (the ICP and verification cloud, voxel
  // FineVoxel()).
  [[nodiscard]] std::vector<OrientedPoint> ScenePoints(const DepthFrame& frame) const;
  [[nodiscard]] float FineVoxel() const { return 0.35f * voxel; }
  // The fine cloud's index for Icp, whose correspondence radius shrinks from 2 to 0.5 voxels:
  // cells of one voxel.
  [[nodiscard]] SpatialHash FineIndex(const std::vector<OrientedPoint>& fine) const { return {Positions(fine), voxel}; }
  [[nodiscard]] float Band() const {
    return static_cast<float>(std::max(params.inlier_ratio * diameter, params.inlier_min_m));
  }

  void Derive();  // voxel, angle bins and tables, model frames from params and diameter.
  [[nodiscard]] std::uint32_t KeyCount() const;
  void Build(const std::vector<OrientedPoint>& samples, std::vector<OrientedPoint> dense, double spacing);
};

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

Rendering PoseEstimator::Impl::Render(const Eigen::Isometry3f& X, const geometry::PinholeIntrinsics& K) const {
  Rendering r;
  std::vector<float>& zbuf = r.z;
  int &u0 = r.u0, &v0 = r.v0, &u1 = r.u1, &v1 = r.v1;
  const float inf = std::numeric_limits<float>::infinity();
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  u0 = K.width;
  v0 = K.height;
  u1 = -1;
  v1 = -1;
  if (!mesh_triangles.empty()) {
    // Project every vertex once: (u, v, z).
    std::vector<Eigen::Vector3f> q(mesh_vertices.size());
    for (std::size_t i = 0; i < mesh_vertices.size(); ++i) {
      const Eigen::Vector3f p = X * mesh_vertices[i];
      q[i] = Eigen::Vector3f(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy, p.z());
      if (p.z() > 0) {
        u0 = std::min(u0, static_cast<int>(std::floor(q[i].x())));
        v0 = std::min(v0, static_cast<int>(std::floor(q[i].y())));
        u1 = std::max(u1, static_cast<int>(std::ceil(q[i].x())) + 1);
        v1 = std::max(v1, static_cast<int>(std::ceil(q[i].y())) + 1);
      }
    }
    u0 = std::max(u0 - 1, 0);
    v0 = std::max(v0 - 1, 0);
    u1 = std::min(u1 + 1, K.width);
    v1 = std::min(v1 + 1, K.height);
    if (u1 <= u0 || v1 <= v0) {
      u1 = u0;
      v1 = v0;
      zbuf.clear();
      return r;
    }
    const int bw = u1 - u0;
    zbuf.assign(static_cast<std::size_t>(bw) * (v1 - v0), inf);
    for (const auto& t : mesh_triangles) {
      const Eigen::Vector3f& a = q[static_cast<std::size_t>(t[0])];
      const Eigen::Vector3f& b = q[static_cast<std::size_t>(t[1])];
      const Eigen::Vector3f& c = q[static_cast<std::size_t>(t[2])];
      if (!(a.z() > 0 && b.z() > 0 && c.z() > 0)) continue;
      // Signed area in the image (y down): counter-clockwise outward faces seen from the front
      // come out negative.
      const float area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
      if (!(area < 0)) continue;  // Back face or degenerate.
      const int tu0 = std::max(u0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
      const int tu1 = std::min(u1 - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
      const int tv0 = std::max(v0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
      const int tv1 = std::min(v1 - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
      if (tu0 > tu1 || tv0 > tv1) continue;
      const float inv = 1.0f / area;
      const float iza = 1.0f / a.z(), izb = 1.0f / b.z(), izc = 1.0f / c.z();
      // Rows of a narrow triangle are scanned whole; a wide one's are cut to their span: where
      // the row crosses the edges, a pixel wider each side (CAD meshes are full of long thin
      // triangles, whose bounding boxes are mostly empty). The weights below decide each pixel
      // in it, so the span need only hold every pixel inside.
      const bool narrow = tu1 - tu0 < 8;
      struct Edge {
        float y0 = 1, y1 = 0;  // Rows from, to (as set, none).
        float x0 = 0, slope = 0;  // x at y0, dx / dy.
      };
      std::array<Edge, 3> edges;
      if (!narrow) {
        const std::array<std::pair<const Eigen::Vector3f*, const Eigen::Vector3f*>, 3> sides{
            std::pair{&a, &b}, std::pair{&b, &c}, std::pair{&c, &a}};
        for (std::size_t k = 0; k < 3; ++k) {
          const Eigen::Vector3f& P = sides[k].first->y() <= sides[k].second->y() ? *sides[k].first : *sides[k].second;
          const Eigen::Vector3f& Q = &P == sides[k].first ? *sides[k].second : *sides[k].first;
          const float dy = Q.y() - P.y();
          // A level edge's ends are the other two edges' ends: they hold its row's span.
          if (dy > 0) edges[k] = {P.y(), Q.y(), P.x(), (Q.x() - P.x()) / dy};
        }
      }
      for (int v = tv0; v <= tv1; ++v) {
        int su0 = tu0, su1 = tu1;
        if (!narrow) {
          const float y = static_cast<float>(v);
          float lo = std::numeric_limits<float>::infinity(), hi = -lo;
          for (const Edge& e : edges) {
            if (y < e.y0 || y > e.y1) continue;
            const float x = e.x0 + (y - e.y0) * e.slope;
            lo = std::min(lo, x);
            hi = std::max(hi, x);
          }
          if (lo <= hi) {
            su0 = std::max(tu0, static_cast<int>(std::floor(lo)) - 1);
            su1 = std::min(tu1, static_cast<int>(std::ceil(hi)) + 1);
          }
        }
        // Without a branch per pixel, so that the loop is vectorised: every pixel of the span
        // is written, those outside the triangle with their own depth.
        const float py = static_cast<float>(v);
        float* row = zbuf.data() + static_cast<std::size_t>(v - v0) * bw;
        for (int u = su0; u <= su1; ++u) {
          const float px = static_cast<float>(u);
          // Barycentric weights; pixel centres on an edge belong to the triangle.
          const float wa = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) * inv;
          const float wb = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) * inv;
          const float wc = 1.0f - wa - wb;
          const bool inside = !(wa < 0) && !(wb < 0) && !(wc < 0);
          const float z = 1.0f / (wa * iza + wb * izb + wc * izc);  // Perspective-correct.
          float& cell = row[u - u0];
          cell = inside ? std::min(cell, z) : cell;
        }
      }
    }
    return r;
  }
  std::vector<std::array<float, 3>> splats;  // u, v, z
  for (const auto& mp : dense_model) {
    const Eigen::Vector3f p = X * mp.p;
    if ((X.linear() * mp.n).dot(p) >= 0 || p.z() <= 0) continue;
    const float u = fx * p.x() / p.z() + cx, v = fy * p.y() / p.z() + cy;
    if (!(u > -1 && v > -1 && u < K.width && v < K.height)) continue;
    splats.push_back({u, v, p.z()});
  }
  zbuf.clear();
  if (splats.empty()) {
    u0 = v0 = u1 = v1 = 0;
    return r;
  }
  for (const auto& sp : splats) {
    u0 = std::min(u0, static_cast<int>(sp[0]) - 3);
    v0 = std::min(v0, static_cast<int>(sp[1]) - 3);
    u1 = std::max(u1, static_cast<int>(sp[0]) + 4);
    v1 = std::max(v1, static_cast<int>(sp[1]) + 4);
  }
  u0 = std::max(u0, 0);
  v0 = std::max(v0, 0);
  u1 = std::min(u1, K.width);
  v1 = std::min(v1, K.height);
  const int bw = u1 - u0;
  zbuf.assign(static_cast<std::size_t>(bw) * (v1 - v0), inf);
  for (const auto& sp : splats) {
    // Cover the sample's share of the surface, no more: an oversized splat spills past the
    // outline onto the background and reads as "seen through".
    const int half = std::clamp(static_cast<int>(0.5 * K.fx * sample_spacing / sp[2] + 0.5), 0, 3);
    const int cu = static_cast<int>(std::lround(sp[0])), cv = static_cast<int>(std::lround(sp[1]));
    for (int v = std::max(cv - half, v0); v <= std::min(cv + half, v1 - 1); ++v) {
      for (int u = std::max(cu - half, u0); u <= std::min(cu + half, u1 - 1); ++u) {
        float& z = zbuf[static_cast<std::size_t>(v - v0) * bw + (u - u0)];
        z = std::min(z, sp[2]);
      }
    }
  }
  return r;
}

PoseEstimator::PoseEstimator() : impl_(std::make_unique<Impl>()) {}

namespace {

Eigen::Isometry3f Exp(const Eigen::Matrix<double, 6, 1>& x);

// The turns of the model's principal box onto itself, in the model frame about the box's
// centre: the half turns about its three axes and, where two of its extents are equal to 5%,
// the quarter turns about the third axis and the half turns about the diagonals between the
// two. A box-like part seen at a right place in a wrong one of these turns explains most of
// what is seen (obj_25 of T-LESS: most of its misses were such turns).
std::vector<Eigen::Isometry3f> BoxTurns(const std::vector<OrientedPoint>& samples) {
  if (samples.size() < 3) return {};
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& op : samples) mean += op.p;
  mean /= static_cast<float>(samples.size());
  Eigen::Matrix3f covariance = Eigen::Matrix3f::Zero();
  for (const auto& op : samples) covariance += (op.p - mean) * (op.p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eigen(covariance);
  Eigen::Matrix3f axes = eigen.eigenvectors();
  if (axes.determinant() < 0) axes.col(0) = -axes.col(0);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (const auto& op : samples) {
    const Eigen::Vector3f q = axes.transpose() * (op.p - mean);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector3f extent = hi - lo;
  const Eigen::Vector3f centre = mean + axes * (0.5f * (lo + hi));
  const float pi = static_cast<float>(M_PI);
  std::vector<Eigen::Matrix3f> in_box;
  for (int a = 0; a < 3; ++a) in_box.push_back(Eigen::AngleAxisf(pi, Eigen::Vector3f::Unit(a)).toRotationMatrix());
  for (int a = 0; a < 3; ++a) {
    const int j = (a + 1) % 3, k = (a + 2) % 3;
    if (std::abs(extent[j] - extent[k]) > 0.05f * std::max(extent[j], extent[k])) continue;
    for (float quarter : {0.5f, -0.5f}) in_box.push_back(Eigen::AngleAxisf(quarter * pi, Eigen::Vector3f::Unit(a)).toRotationMatrix());
    for (float sign : {1.0f, -1.0f}) {
      const Eigen::Vector3f diagonal = (Eigen::Vector3f::Unit(j) + sign * Eigen::Vector3f::Unit(k)).normalized();
      in_box.push_back(Eigen::AngleAxisf(pi, diagonal).toRotationMatrix());
    }
  }
  std::vector<Eigen::Isometry3f> turns;
  for (const Eigen::Matrix3f& R : in_box) {
    Eigen::Isometry3f S = Eigen::Isometry3f::Identity();
    S.linear() = axes * R * axes.transpose();
    S.translation() = centre - S.linear() * centre;
    turns.push_back(S);
  }
  return turns;
}

// Each turn S moved to where the turned model best overlays the model (point-to-plane ICP of
// the model onto itself from S, its correspondence radius shrinking from 0.1 to 0.02 x
// diameter), less the turns that are exact symmetries. Turning a box about its box's centre
// puts a part with a boss at one end (obj_25's cable gland) off by the boss; a detection of the
// wrong turn converges to the overlay instead.
std::vector<Eigen::Isometry3f> SelfAligned(std::vector<Eigen::Isometry3f> turns, const std::vector<OrientedPoint>& model,
                                           float diameter) {
  const SpatialHash hash(Positions(model), 0.1f * diameter);
  const std::size_t step = std::max<std::size_t>(1, model.size() / 1000);
  constexpr int kIterations = 16;
  for (Eigen::Isometry3f& S : turns) {
    for (int it = 0; it < kIterations; ++it) {
      const float radius = std::max(0.02f, 0.1f * (1.0f - static_cast<float>(it) / (0.75f * kIterations))) * diameter;
      Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
      int pairs = 0;
      for (std::size_t i = 0; i < model.size(); i += step) {
        const Eigen::Vector3f p = S * model[i].p;
        const int j = hash.Nearest(p, radius);
        if (j < 0) continue;
        const OrientedPoint& q = model[static_cast<std::size_t>(j)];
        if (q.n.dot(S.linear() * model[i].n) < 0.7f) continue;
        const Eigen::Vector3d pd = p.cast<double>(), nd = q.n.cast<double>();
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = pd.cross(nd);
        J.tail<3>() = nd;
        A += J * J.transpose();
        b -= J * (pd - q.p.cast<double>()).dot(nd);
        ++pairs;
      }
      if (pairs < 12) break;
      const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
      if (!x.allFinite()) break;
      S = Exp(x) * S;
    }
  }
  // A turn the surface maps onto itself to within its sampling (an exact symmetry that symmetry
  // detection missed, as the half turns of a square bar about its square's axes) would only
  // cost confidence: the test would compare a pose with itself. Such turns are dropped.
  const float far = 0.05f * diameter;
  const auto mean_distance = [&](const Eigen::Isometry3f& S) {
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < model.size(); i += step) {
      const Eigen::Vector3f p = S * model[i].p;
      const int j = hash.Nearest(p, far);
      sum += j < 0 ? far : (model[static_cast<std::size_t>(j)].p - p).norm();
      ++n;
    }
    return n > 0 ? sum / n : 0.0;
  };
  // The samples' own spacing: how far a sample's nearest other sample lies, on average.
  double spacing = 0;
  int counted = 0;
  for (std::size_t i = 0; i < model.size(); i += step) {
    float nearest = far;
    hash.ForEachWithin(model[i].p, far, [&](int j) {
      if (static_cast<std::size_t>(j) != i) nearest = std::min(nearest, (model[static_cast<std::size_t>(j)].p - model[i].p).norm());
    });
    spacing += nearest;
    ++counted;
  }
  spacing /= std::max(1, counted);
  // On a plain box the turned samples lie 0.98 to 1.02 spacings from the nearest sample;
  // obj_25's nearest turn (its twin) 1.14, its others 2.7 to 3.2.
  turns.erase(std::remove_if(turns.begin(), turns.end(), [&](const Eigen::Isometry3f& S) { return mean_distance(S) < 1.05 * spacing; }),
              turns.end());
  return turns;
}

}  // namespace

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

namespace {

constexpr char kMagic[8] = {'B', 'P', 'P', 'P', 'F', 'v', '0', '3'};
constexpr std::uint64_t kFormatVersion = 6;  // 5: the boundary table; 6: the box turns.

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

namespace {

struct Hypothesis {
  Eigen::Isometry3f X_SO;
  int votes;
  std::uint32_t order;  // Reference x peaks + peak: the same order whichever thread voted.
};

// Normals of an organised depth image from central differences `step` pixels apart, facing
// the camera, on every step-th pixel of every step-th row (two threads, row halves).
std::vector<OrientedPoint> SceneFromDepth(const DepthFrame& frame, float max_jump_per_pixel, int step) {
  const auto& d = frame.depth;
  // A surface as steep as one that jumps max_jump_per_pixel between neighbouring pixels jumps
  // step times that between samples.
  const float max_jump = max_jump_per_pixel * static_cast<float>(step);
  const auto& K = frame.K;
  const auto point = [&](int u, int v) -> Eigen::Vector3f {
    return K.Unproject(u, v, d.at(u, v)).cast<float>();
  };
  const auto rows = [&](int v_begin, int v_end, std::vector<OrientedPoint>& out) {
    for (int v = v_begin; v < v_end; v += step) {
      for (int u = step; u + step < d.width; u += step) {
        // Written as !(x > 0) so that NaN and infinities count as missing too.
        const auto usable = [](float x) { return x > 0 && std::isfinite(x); };
        const float z = d.at(u, v);
        if (!usable(z)) continue;
        const float zl = d.at(u - step, v), zr = d.at(u + step, v), zu = d.at(u, v - step), zd = d.at(u, v + step);
        if (!usable(zl) || !usable(zr) || !usable(zu) || !usable(zd)) continue;
        if (std::abs(zl - z) > max_jump || std::abs(zr - z) > max_jump || std::abs(zu - z) > max_jump ||
            std::abs(zd - z) > max_jump) {
          continue;  // A depth edge: no reliable normal.
        }
        const Eigen::Vector3f p = point(u, v);
        if (frame.roi_R && !frame.roi_R->contains(frame.X_RS * p.cast<double>())) continue;
        Eigen::Vector3f n = (point(u + step, v) - point(u - step, v)).cross(point(u, v + step) - point(u, v - step));
        const float norm = n.norm();
        if (!(norm > 0)) continue;
        n /= norm;
        if (n.dot(p) > 0) n = -n;
        out.push_back({p, n});
      }
    }
  };
  // Row ranges on the step grid: [step, middle) and [middle, height - step).
  const int first = step, last = d.height - step;
  if (last <= first) return {};
  const int middle = first + ((last - first) / 2 / step) * step;
  std::vector<OrientedPoint> top, bottom;
  std::thread other([&] { rows(middle, last, bottom); });
  rows(first, middle, top);
  other.join();
  top.insert(top.end(), bottom.begin(), bottom.end());
  return top;
}

// The outline points of an organised depth image: pixels on the step grid (cropped to the
// region of interest) whose measured neighbour `step` pixels away, or the first measured one
// within eight steps (a projector's shadow lies beside raised edges), lies more than
// `min_jump` behind. One per `cell` voxel, at the mean of its points, with the outline's direction (n)
// from the principal axis of the outline points within `cell`; cells where the outline is not
// a line (corners, speckle) are left out.
std::vector<OrientedPoint> SceneBoundary(const DepthFrame& frame, int step, float min_jump, float cell) {
  const auto& d = frame.depth;
  const auto& K = frame.K;
  const auto usable = [](float x) { return x > 0 && std::isfinite(x); };
  std::vector<Eigen::Vector3f> raw;
  constexpr int kShadowSteps = 8;
  for (int v = step; v + step < d.height; v += step) {
    for (int u = step; u + step < d.width; u += step) {
      const float z = d.at(u, v);
      if (!usable(z)) continue;
      bool boundary = false;
      for (const auto& [du, dv] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        for (int k = 1; k <= kShadowSteps && !boundary; ++k) {
          const int ou = u + k * step * du, ov = v + k * step * dv;
          if (ou < 0 || ov < 0 || ou >= d.width || ov >= d.height) break;
          const float zz = d.at(ou, ov);
          if (!usable(zz)) continue;
          boundary = zz > z + min_jump;
          break;
        }
        if (boundary) break;
      }
      if (!boundary) continue;
      const Eigen::Vector3f p = K.Unproject(u, v, z).cast<float>();
      if (frame.roi_R && !frame.roi_R->contains(frame.X_RS * p.cast<double>())) continue;
      raw.push_back(p);
    }
  }
  std::unordered_map<std::int64_t, std::pair<Eigen::Vector3f, int>> cells;
  for (const auto& p : raw) {
    auto& [sum, count] = cells.try_emplace(CellKey(p, cell), Eigen::Vector3f::Zero(), 0).first->second;
    sum += p;
    ++count;
  }
  const SpatialHash hash(raw, cell);
  std::vector<OrientedPoint> out;
  for (const auto& [key, value] : cells) {
    const Eigen::Vector3f mean = value.first / static_cast<float>(value.second);
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
    int n = 0;
    hash.ForEachWithin(mean, cell, [&](int i) {
      c += raw[static_cast<std::size_t>(i)];
      cov += raw[static_cast<std::size_t>(i)] * raw[static_cast<std::size_t>(i)].transpose();
      ++n;
    });
    if (n < 3) continue;
    c /= static_cast<float>(n);
    cov = cov / static_cast<float>(n) - c * c.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eig(cov);
    const Eigen::Vector3f l = eig.eigenvalues();  // Ascending.
    if (!(l(2) > 4 * l(1))) continue;
    out.push_back({mean, eig.eigenvectors().col(2).normalized()});
  }
  SortByPosition(out);
  return out;
}

// A planar region of PlanarRegions: its points (indices) and, when it was merged, the grown
// regions it was merged from (their points; empty when it was grown whole).
struct CoplanarGroup {
  std::vector<std::size_t> points;
  std::vector<std::vector<std::size_t>> parts;
};

// PlanarRegions' merging (see there): `regions` partition the points on `grid` (gw x gh, point
// index or -1); the merged regions of at least `least` points.
std::vector<CoplanarGroup> MergeCoplanar(std::vector<std::vector<std::size_t>> regions,
                                         const std::vector<OrientedPoint>& points,
                                         const std::vector<std::int32_t>& grid, int gw, int gh, float tol,
                                         std::size_t least) {
  // Each region's moments, from which the plane of any union follows, and its plane's normal
  // (fitted when the region is made or grows).
  struct Moments {
    double n = 0;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum_normals = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    void Add(const Moments& o) {
      n += o.n;
      sum += o.sum;
      sum_normals += o.sum_normals;
      outer += o.outer;
    }
    // Fits `normal`: the least-squares plane's (towards the points' normals); returns the RMS
    // distance from that plane.
    double Fit() {
      const Eigen::Vector3d c = sum / n;
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(outer / n - c * c.transpose());
      normal = eig.eigenvectors().col(0);
      if (normal.dot(sum_normals) < 0) normal = -normal;
      return std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
    }
  };
  std::vector<int> label(points.size(), -1);
  std::vector<Moments> moments(regions.size());
  std::vector<int> parent(regions.size());
  for (std::size_t r = 0; r < regions.size(); ++r) {
    parent[r] = static_cast<int>(r);
    for (std::size_t i : regions[r]) {
      label[i] = static_cast<int>(r);
      const Eigen::Vector3d p = points[i].p.cast<double>();
      moments[r].n += 1;
      moments[r].sum += p;
      moments[r].sum_normals += points[i].n.cast<double>();
      moments[r].outer += p * p.transpose();
    }
    moments[r].Fit();
  }
  const auto root = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    }
    return x;
  };
  const double rms_max = 0.3 * tol, cos_max = std::cos(10.0 * M_PI / 180.0);
  for (bool merged = true; merged;) {
    merged = false;
    for (int v = 0; v < gh; ++v) {
      for (int u = 0; u < gw; ++u) {
        const std::int32_t i = grid[static_cast<std::size_t>(v) * gw + static_cast<std::size_t>(u)];
        if (i < 0) continue;
        for (const auto& [du, dv] : {std::pair{1, 0}, std::pair{0, 1}}) {
          if (u + du >= gw || v + dv >= gh) continue;
          const std::int32_t j = grid[static_cast<std::size_t>(v + dv) * gw + static_cast<std::size_t>(u + du)];
          if (j < 0) continue;
          const int a = root(label[static_cast<std::size_t>(i)]), b = root(label[static_cast<std::size_t>(j)]);
          if (a == b) continue;
          const Moments &ma = moments[static_cast<std::size_t>(a)], &mb = moments[static_cast<std::size_t>(b)];
          Moments both = ma;
          both.Add(mb);
          if (both.Fit() > rms_max) continue;
          if (ma.n >= 10 && mb.n >= 10 && ma.normal.dot(mb.normal) < cos_max) continue;
          parent[static_cast<std::size_t>(b)] = a;
          moments[static_cast<std::size_t>(a)] = both;
          merged = true;
        }
      }
    }
  }
  std::vector<CoplanarGroup> by_root(regions.size());
  for (std::size_t r = 0; r < regions.size(); ++r) {
    CoplanarGroup& to = by_root[static_cast<std::size_t>(root(static_cast<int>(r)))];
    to.points.insert(to.points.end(), regions[r].begin(), regions[r].end());
    to.parts.push_back(std::move(regions[r]));
  }
  std::vector<CoplanarGroup> out;
  for (CoplanarGroup& g : by_root) {
    if (g.points.size() < least) continue;
    if (g.parts.size() == 1) g.parts.clear();
    out.push_back(std::move(g));
  }
  return out;
}

// The planar regions among `points` (SceneFromDepth's, on the pixel grid of `step`), each with
// its points' indices (and those of the regions it was merged from): grown from each point not
// yet in one over its four grid neighbours, taking those whose normal is within 15 degrees of the region's mean normal and that lie within `tol` of
// the plane through the region's mean; then neighbouring regions are merged while their union
// fits a plane to 0.3 x `tol` RMS and, for two of at least 10 points, their own planes lie within
// 10 degrees. Growing alone splits a face: its first points' noisy normals tilt the plane it
// grows against. On obj_25's end faces (3725, scene 36 part 16, say) it left bands of half the
// face whose least-area rectangle lay 46 degrees off the face's; merged, the whole face, and a
// face start within 1.3 degrees. Regions of fewer than `least` points are left out.
std::vector<CoplanarGroup> PlanarRegions(const std::vector<OrientedPoint>& points,
                                         const geometry::PinholeIntrinsics& K, int step, float tol, std::size_t least) {
  const int gw = (K.width + step - 1) / step, gh = (K.height + step - 1) / step;
  std::vector<std::int32_t> grid(static_cast<std::size_t>(gw) * gh, -1);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d uv = K.Project(points[i].p.cast<double>());
    const long u = std::lround(uv.x()) / step, v = std::lround(uv.y()) / step;
    if (u < 0 || v < 0 || u >= gw || v >= gh) continue;
    grid[static_cast<std::size_t>(v) * gw + static_cast<std::size_t>(u)] = static_cast<std::int32_t>(i);
  }
  const float cos_max = std::cos(static_cast<float>(15.0 * M_PI / 180.0));
  std::vector<bool> visited(grid.size(), false);
  std::vector<std::vector<std::size_t>> regions;
  std::vector<std::size_t> members, queue;
  for (std::size_t g0 = 0; g0 < grid.size(); ++g0) {
    if (grid[g0] < 0 || visited[g0]) continue;
    visited[g0] = true;
    members.assign(1, static_cast<std::size_t>(grid[g0]));
    queue.assign(1, g0);
    Eigen::Vector3f sum_p = points[members[0]].p, sum_n = points[members[0]].n;
    while (!queue.empty()) {
      const std::size_t g = queue.back();
      queue.pop_back();
      const Eigen::Vector3f mean = sum_p / static_cast<float>(members.size());
      const Eigen::Vector3f n = sum_n.normalized();
      const int gu = static_cast<int>(g % static_cast<std::size_t>(gw));
      const int gv = static_cast<int>(g / static_cast<std::size_t>(gw));
      for (const auto& [du, dv] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        const int nu = gu + du, nv = gv + dv;
        if (nu < 0 || nv < 0 || nu >= gw || nv >= gh) continue;
        const std::size_t ng = static_cast<std::size_t>(nv) * gw + static_cast<std::size_t>(nu);
        if (grid[ng] < 0 || visited[ng]) continue;
        const OrientedPoint& q = points[static_cast<std::size_t>(grid[ng])];
        if (q.n.dot(n) < cos_max || std::abs(n.dot(q.p - mean)) > tol) continue;
        visited[ng] = true;
        members.push_back(static_cast<std::size_t>(grid[ng]));
        queue.push_back(ng);
        sum_p += q.p;
        sum_n += q.n;
      }
    }
    regions.push_back(members);
  }
  return MergeCoplanar(std::move(regions), points, grid, gw, gh, tol, least);
}

// The pixel step at which neighbouring depth pixels lie about `spacing` apart: the footprint
// of a pixel at the median measured depth (sampled sparsely), between 1 and 4.
int PixelStep(const DepthFrame& frame, float spacing) {
  std::vector<float> z;
  for (std::size_t i = 0; i < frame.depth.depth.size(); i += 97) {
    const float d = frame.depth.depth[i];
    if (d > 0 && std::isfinite(d)) z.push_back(d);
  }
  if (z.empty()) return 1;
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  const double footprint = z[z.size() / 2] / frame.K.fx;
  return std::clamp(static_cast<int>(spacing / footprint), 1, 4);
}

// Whether q lies on the plane through plane.p along plane.n: within `voxel` of it, with an
// agreeing normal.
bool OnPlane(const OrientedPoint& plane, const OrientedPoint& q, float voxel) {
  return std::abs(plane.n.dot(q.p - plane.p)) < voxel && plane.n.dot(q.n) > 0.95f;
}

// The plane that holds more than 40% of `points` (a floor or a table), if one does: RANSAC
// over 200 seeded trials, a plane through a point along its normal (OnPlane). The trials run
// on two threads; of equally good ones the first wins, as when they ran one after another.
std::optional<OrientedPoint> DominantPlane(const std::vector<OrientedPoint>& points, float voxel) {
  if (points.size() < 100) return std::nullopt;
  constexpr int kTrials = 200;
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  std::array<std::size_t, kTrials> seeds;
  for (std::size_t& seed : seeds) {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    seed = state % points.size();
  }
  std::array<std::size_t, kTrials> counts;
  const auto trials = [&](int begin, int end) {
    for (int t = begin; t < end; ++t) {
      std::size_t count = 0;
      for (const auto& q : points) count += OnPlane(points[seeds[t]], q, voxel);
      counts[t] = count;
    }
  };
  std::thread other(trials, kTrials / 2, kTrials);
  trials(0, kTrials / 2);
  other.join();
  const auto best = std::max_element(counts.begin(), counts.end());  // The first of the best.
  if (*best * 10 < points.size() * 4) return std::nullopt;
  return points[seeds[static_cast<std::size_t>(best - counts.begin())]];
}

std::vector<OrientedPoint> WithoutPlane(std::vector<OrientedPoint> points, const OrientedPoint& plane, float voxel) {
  points.erase(std::remove_if(points.begin(), points.end(), [&](const OrientedPoint& q) { return OnPlane(plane, q, voxel); }),
               points.end());
  return points;
}

Eigen::Isometry3f Exp(const Eigen::Matrix<double, 6, 1>& x) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  const Eigen::Vector3d w = x.head<3>();
  const double angle = w.norm();
  if (angle > 1e-12) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix().cast<float>();
  T.translation() = x.tail<3>().cast<float>();
  return T;
}

}  // namespace

int PoseEstimator::Impl::AddPlaneTerms(const SceneView& s, const Eigen::Isometry3f& X, float radius, std::size_t stride,
                                       Eigen::Matrix<double, 6, 6>& A, Eigen::Matrix<double, 6, 1>& b) const {
  const DepthFrame& frame = *s.frame;
  const geometry::PinholeIntrinsics& K = frame.K;
  // Huber threshold of the residual, x the correspondence radius.
  constexpr double kHuber = 0.25;
  int pairs = 0;
  for (std::size_t i = 0; i < dense_model.size(); i += stride) {
    const Eigen::Vector3f p = X * dense_model[i].p;
    const Eigen::Vector3f n_model = X.linear() * dense_model[i].n;
    if (n_model.dot(p) >= 0 || !(p.z() > 0)) continue;  // Faces away from the camera, or behind it.
    // Hidden behind what the sensor saw (a neighbour lying over it, or the model's own
    // front): its nearest scene point would be the occluder's.
    const Eigen::Vector2d uv = K.Project(p.cast<double>());
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u >= 0 && v >= 0 && u < K.width && v < K.height) {
      const float d = frame.depth.at(u, v);
      if (d > 0 && d < p.z() - radius - s.band) continue;
    }
    const int j = s.fine_hash->Nearest(p, radius);
    if (j < 0) continue;
    const OrientedPoint& q = (*s.fine)[static_cast<std::size_t>(j)];
    if (q.n.dot(n_model) < 0.5f) continue;
    // Symmetric point-to-plane (Rusinkiewicz 2019): the plane's normal is the mean of the
    // model's (exact) and the scene's (from depth differences, off at edges and in noise).
    const Eigen::Vector3d pd = p.cast<double>(), nd = (q.n + n_model).normalized().cast<double>();
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = pd.cross(nd);
    J.tail<3>() = nd;
    const double r = (pd - q.p.cast<double>()).dot(nd);
    // Huber weights: a few correspondences on a neighbour do not drag the pose.
    const double w = std::abs(r) > kHuber * radius ? kHuber * radius / std::abs(r) : 1.0;
    A += w * J * J.transpose();
    b -= w * J * r;
    ++pairs;
  }
  return pairs;
}

namespace {

// f(i) for every i in [0, n), on this thread and a second one, each taking the next index;
// no new index is taken once `stop` says so.
template <typename F>
void OnTwoThreads(std::size_t n, const spec::StopCondition& stop, F f) {
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < n && !stop.ShouldStop(); i = next++) f(i);
  };
  std::thread second(work);
  work();
  second.join();
}

// Applies the solution of A x = b to X, as ICP does. False when the system is singular (X
// unchanged) or the step was too small to go on.
bool Step(const Eigen::Matrix<double, 6, 6>& A, const Eigen::Matrix<double, 6, 1>& b, Eigen::Isometry3f& X) {
  const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
  if (!x.allFinite()) return false;
  X = Exp(x) * X;
  return !(x.head<3>().norm() < 1e-5 && x.tail<3>().norm() < 1e-6);
}

}  // namespace

bool PoseEstimator::Impl::IcpStep(const SceneView& s, float radius, std::size_t stride, Eigen::Isometry3f& X) const {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  return AddPlaneTerms(s, X, radius, stride, A, b) >= 12 && Step(A, b, X);
}

Eigen::Isometry3f PoseEstimator::Impl::Settle(const SceneView& s, Eigen::Isometry3f X) const {
  for (int it = 0; it < params.settle_iterations && IcpStep(s, 0.5f * voxel, 4, X); ++it) {
  }
  return X;
}

Eigen::Isometry3f PoseEstimator::Impl::Icp(const SceneView& s, Eigen::Isometry3f X, int iterations) const {
  for (int it = 0; it < iterations; ++it) {
    const float radius = std::max(0.5f * voxel, 2.0f * voxel * (1.0f - static_cast<float>(it) / iterations));
    // Coarse to fine: every 16th dense sample while the radius is wide, every 8th in the second
    // half. 750 random samples leave a box's in-plane pose loose by about a millimetre, enough
    // for obj_25's twin test to side with the wrong twin; 1500 all the way cost twice the ICP.
    const std::size_t stride = 2 * it < iterations ? 16 : 8;
    if (!IcpStep(s, radius, stride, X)) break;
  }
  return X;
}

std::vector<OutlineMatch> PoseEstimator::Impl::OutlineMatches(const SceneView& s, const Eigen::Isometry3f& X,
                                                              const Rendering& r) const {
  const DepthFrame& frame = *s.frame;
  const geometry::PinholeIntrinsics& K = frame.K;
  const float band = s.band;
  constexpr int kReach = 6;  // Pixels each way: ICP leaves a confirmed pose's outline within ~2 mm.
  std::vector<OutlineMatch> out;
  if (r.z.empty()) return out;
  const auto z_at = [&](int u, int v) { return r.At(u, v); };
  const auto covered = [&](int u, int v) { return std::isfinite(z_at(u, v)) ? 1.0f : 0.0f; };
  const auto measured = [&](int u, int v) {  // 0: no measurement.
    if (u < 0 || v < 0 || u >= K.width || v >= K.height) return 0.0f;
    const float d = frame.depth.at(u, v);
    return d > 0 && std::isfinite(d) ? d : 0.0f;
  };
  const Eigen::Isometry3f X_OS = X.inverse();
  for (int v = r.v0; v < r.v1; ++v) {
    for (int u = r.u0; u < r.u1; ++u) {
      const float z = z_at(u, v);
      if (!std::isfinite(z)) continue;
      if (covered(u - 1, v) + covered(u + 1, v) + covered(u, v - 1) + covered(u, v + 1) == 4) continue;
      // The outline's outward normal: against the coverage's gradient (Sobel).
      const float gu = (covered(u + 1, v - 1) + 2 * covered(u + 1, v) + covered(u + 1, v + 1)) -
                       (covered(u - 1, v - 1) + 2 * covered(u - 1, v) + covered(u - 1, v + 1));
      const float gv = (covered(u - 1, v + 1) + 2 * covered(u, v + 1) + covered(u + 1, v + 1)) -
                       (covered(u - 1, v - 1) + 2 * covered(u, v - 1) + covered(u + 1, v - 1));
      Eigen::Vector2f n(-gu, -gv);
      if (n.norm() < 1e-3f) continue;
      n.normalize();
      // Walk along the pixel axis nearest the normal.
      const int du = std::abs(n.x()) >= std::abs(n.y()) ? (n.x() > 0 ? 1 : -1) : 0;
      const int dv = du == 0 ? (n.y() > 0 ? 1 : -1) : 0;
      if (covered(u + du, v + dv) > 0) continue;
      // The model's depth slope across the edge, to follow a slanted face beyond it.
      const float z_in = z_at(u - du, v - dv);
      const float slope = std::isfinite(z_in) && std::abs(z - z_in) < band ? z - z_in : 0.0f;
      const float d0 = measured(u, v);
      if (d0 == 0) continue;
      int offset = 0;
      bool found = false;
      if (std::abs(d0 - z) <= band) {
        // The part is seen here: its outline is where the measured depth falls behind it.
        for (int k = 1; k <= kReach; ++k) {
          const float d = measured(u + k * du, v + k * dv);
          const float zk = z + static_cast<float>(k) * slope;
          if (d == 0) break;         // Unmeasured (the projector's shadow): cannot tell.
          if (d < zk - band) break;  // A nearer part beyond: its outline, not this one's.
          if (d > zk + band) {
            offset = k - 1;
            found = true;
            break;
          }
        }
      } else if (d0 > z + band) {
        // Seen through: the outline lies inside the rendering.
        for (int k = 1; k <= kReach; ++k) {
          const float zk = z_at(u - k * du, v - k * dv);
          const float d = measured(u - k * du, v - k * dv);
          if (!std::isfinite(zk) || d == 0 || d < zk - band) break;
          if (std::abs(d - zk) <= band) {
            offset = -k;
            found = true;
            break;
          }
        }
      }
      if (!found) continue;
      // An axis step of `offset` pixels is offset x |n . axis| along the normal.
      const float along = std::abs(du != 0 ? n.x() : n.y());
      out.push_back({X_OS * K.Unproject(u, v, z).cast<float>(), n,
                     Eigen::Vector2f(static_cast<float>(u), static_cast<float>(v)), static_cast<float>(offset) * along});
    }
  }
  return out;
}

Eigen::Isometry3f PoseEstimator::Impl::AlignOutline(const SceneView& s, Eigen::Isometry3f X, const Rendering& r) const {
  const std::vector<OutlineMatch> matches = OutlineMatches(s, X, r);
  if (matches.size() < 12) return X;
  const geometry::PinholeIntrinsics& K = s.frame->K;
  for (int it = 0; it < params.outline_iterations; ++it) {
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    if (AddPlaneTerms(s, X, 0.5f * voxel, 8, A, b) < 12) break;
    // The outline: each matched model point's image position, along the outline's normal, to
    // the measured outline; in metres at the point's depth (pixels x z / fx), one weight per
    // match like a plane pair's, Huber beyond a pixel.
    for (const OutlineMatch& e : matches) {
      const Eigen::Vector3d P = (X * e.p).cast<double>();
      if (!(P.z() > 0)) continue;
      const double z = P.z(), scale = z / K.fx;
      const Eigen::Vector2d uv = K.Project(P);
      const Eigen::Vector2d n = e.n.cast<double>();
      const double res = scale * (n.dot(uv - e.uv.cast<double>()) - e.offset);
      const Eigen::Vector3d a = scale * (n.x() * K.fx / z * Eigen::Vector3d(1, 0, -P.x() / z) +
                                         n.y() * K.fy / z * Eigen::Vector3d(0, 1, -P.y() / z));
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = P.cross(a);
      J.tail<3>() = a;
      const double w = std::abs(res) > scale ? scale / std::abs(res) : 1.0;
      A += w * J * J.transpose();
      b -= w * J * res;
    }
    if (!Step(A, b, X)) break;
  }
  return X;
}

void PoseEstimator::Impl::Polish(const SceneView& s, Detection& d, const Rendering& r) const {
  const double before = d.surface * d.outline;
  if (params.outline_iterations == 0 || !(before > 0)) return;
  const Eigen::Isometry3f X = d.X_SO.cast<float>();
  const Eigen::Isometry3f Y = AlignOutline(s, X, r);
  if (!Y.matrix().allFinite()) return;
  const Detection aligned = Verify(s, Y, d.votes).det;
  const double after = aligned.surface * aligned.outline;
  if (!(after >= before)) return;
  // The twin test's and the place search's doubt stays.
  const double doubt = d.confidence / before;
  d.X_SO = aligned.X_SO;
  d.surface = aligned.surface;
  d.outline = aligned.outline;
  d.confidence = std::min(1.0, after * doubt);
}

Verified PoseEstimator::Impl::Verify(const SceneView& s, const Eigen::Isometry3f& X, const Rendering& rendering,
                                     int votes) const {
  const DepthFrame& frame = *s.frame;
  const geometry::PinholeIntrinsics& K = frame.K;
  const float band = s.band;
  Verified out;
  std::vector<std::int32_t>& explained_px = out.explained;
  // Verification: render the model's depth at this pose (Render), then compare the
  // interior of that silhouette (pixels whose four neighbours are covered too, so edges
  // blurred by pixel rounding do not count) with the measured depth.
  int facing = 0, inliers = 0, through = 0;
  int edge_supported = 0, edge_flush = 0;
  {
    const std::vector<float>& zbuf = rendering.z;
    const int u0 = rendering.u0, v0 = rendering.v0, u1 = rendering.u1, v1 = rendering.v1;
    const int bw = u1 - u0;
    const auto covered = [&](int u, int v) {
      return u >= u0 && v >= v0 && u < u1 && v < v1 &&
             std::isfinite(zbuf[static_cast<std::size_t>(v - v0) * bw + (u - u0)]);
    };
    for (int v = v0; v < v1; ++v) {
      for (int u = u0; u < u1; ++u) {
        if (!covered(u, v)) continue;
        if (!covered(u - 1, v) || !covered(u + 1, v) || !covered(u, v - 1) || !covered(u, v + 1)) {
          // A silhouette pixel: a real part stands out of what is around it. Look outward for
          // the measured depth beyond the edge: across it, where the neighbour is not the
          // model's (not along it: pixels along a slanted edge lie a fraction of a pixel
          // outside it), from two pixels out to `reach`. Supported when the scene lies behind
          // the model anywhere within reach; flush when it is flush with the model all the way
          // out (a face laid into a plane). A pose off by a pixel or two has the part itself
          // just beyond its edge, then whatever is beyond the part: when that is unmeasured
          // (the projector's shadow beside a raised edge) the edge is not judged.
          const float z = zbuf[static_cast<std::size_t>(v - v0) * bw + (u - u0)];
          const int reach = std::clamp(static_cast<int>(band * static_cast<float>(K.fx) / z + 0.5f), 3, 8);
          for (const auto& [du, dv] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
            if (covered(u + du, v + dv)) continue;
            enum { kNothing, kFlush, kSupported, kOccluded } seen = kNothing;
            int last_flush = 0;
            for (int k = 2; k <= reach && seen != kSupported && seen != kOccluded; ++k) {
              const int ou = u + k * du, ov = v + k * dv;
              if (ou < 0 || ov < 0 || ou >= K.width || ov >= K.height || covered(ou, ov)) break;
              const float d = frame.depth.at(ou, ov);
              if (!(d > 0) || !std::isfinite(d)) continue;
              if (d > z + band) {
                seen = kSupported;
              } else if (std::abs(d - z) <= band) {
                seen = kFlush;
                last_flush = k;
              } else {
                seen = kOccluded;  // A nearer surface beyond the edge: cannot be judged.
              }
            }
            if (seen == kFlush && last_flush < reach - 1) seen = kNothing;
            if (seen == kNothing) continue;
            edge_supported += seen == kSupported;
            edge_flush += seen == kFlush;
            break;
          }
          continue;
        }
        const float z = zbuf[static_cast<std::size_t>(v - v0) * bw + (u - u0)];
        // Only where the model's own rendering is smooth: at its inner depth steps (holes,
        // slots, overhangs) pixel rounding alone makes model and sensor disagree.
        const auto zat = [&](int uu, int vv) { return zbuf[static_cast<std::size_t>(vv - v0) * bw + (uu - u0)]; };
        if (std::abs(zat(u - 1, v) - z) > band || std::abs(zat(u + 1, v) - z) > band ||
            std::abs(zat(u, v - 1) - z) > band || std::abs(zat(u, v + 1) - z) > band) {
          continue;
        }
        ++facing;
        const float d = frame.depth.at(u, v);
        if (!(d > 0) || !std::isfinite(d)) {
          continue;  // Unmeasured: confirms nothing (see surface below).
        }
        if (std::abs(d - z) <= band) {
          ++inliers;
          explained_px.push_back(v * K.width + u);
        } else if (d > z + band) {
          ++through;
        }
      }
    }
  }
  Detection& det = out.det;
  det.X_SO = X.cast<double>();
  // Float products drift off orthonormality (~1e-4): project back onto a rotation.
  det.X_SO.linear() = Eigen::Quaterniond(det.X_SO.linear()).normalized().toRotationMatrix();
  det.votes = votes;
  // Of all the silhouette's interior, measured or not. A pose laid over pixels where nothing
  // was measured claims a part where the sensor saw none: on 30 obj_25 bins, parts standing on
  // end were reported lying flat, their upper face over the measured end face and the part's
  // own projector shadow, and scored as high as the truth when the share was taken of the
  // measured pixels only (427 of 499 found then, 438 now).
  const double surface = facing > 0 ? std::clamp(static_cast<double>(inliers - through) / facing, 0.0, 1.0) : 0.0;
  // A pose whose outline continues flush into the surrounding surface (a face of the model
  // laid into a plane, as on an empty bin floor) is not a part standing out of the scene.
  // Where hardly any of the edge can be judged (the scene beyond it occluded by nearer parts,
  // or unmeasured in the projector's shadow), the missing evidence counts as undecided (one
  // half) rather than as against: below kEdgeEvidence judged pixels it is made up with
  // halves.
  constexpr int kEdgeEvidence = 20;
  const int edges = edge_supported + edge_flush;
  const double outline = edges >= kEdgeEvidence ? static_cast<double>(edge_supported) / edges
                                                : (edge_supported + 0.5 * (kEdgeEvidence - edges)) / kEdgeEvidence;
  det.confidence = surface * outline;
  det.surface = surface;
  det.outline = outline;
  return out;
}

bool PoseEstimator::Impl::Lit(const SceneView& s, const Rendering& r, int u, int v) const {
  const DepthFrame& frame = *s.frame;
  if (!frame.projector_S) return false;
  const geometry::PinholeIntrinsics& K = frame.K;
  const auto z_at = [&](int uu, int vv) { return r.At(uu, vv); };
  const float z = z_at(u, v);
  const float band = s.band;
  // Planar here, two pixels each way (so not at the outline, a crease, a step or a facet's
  // edge, where the sensor loses surfaces a pixel's normal cannot tell of), and its normal
  // from those pixels.
  constexpr int kHalf = 2;
  const float zl = z_at(u - kHalf, v), zr = z_at(u + kHalf, v), zu = z_at(u, v - kHalf), zd = z_at(u, v + kHalf);
  for (const float n : {zl, zr, zu, zd, z_at(u - 1, v), z_at(u + 1, v), z_at(u, v - 1), z_at(u, v + 1)}) {
    if (!std::isfinite(n) || std::abs(n - z) > band) return false;
  }
  constexpr float kFlat = 0.0005f;  // m: second difference over the two pixels each way.
  if (std::abs(zl + zr - 2 * z) > kFlat || std::abs(zu + zd - 2 * z) > kFlat) return false;
  const Eigen::Vector3d p = K.Unproject(u, v, z);
  const Eigen::Vector3d dx = K.Unproject(u + kHalf, v, zr) - K.Unproject(u - kHalf, v, zl);
  const Eigen::Vector3d dy = K.Unproject(u, v + kHalf, zd) - K.Unproject(u, v - kHalf, zu);
  Eigen::Vector3d n = dx.cross(dy);
  if (!(n.norm() > 0)) return false;
  n.normalize();
  if (n.dot(p) > 0) n = -n;
  // Sensors lose surfaces seen at a slant (the synthetic one beyond 75 degrees): well within.
  constexpr double kMaxIncidence = 60.0 * M_PI / 180.0;
  if (-n.dot(p.normalized()) < std::cos(kMaxIncidence)) return false;
  const Eigen::Vector3d L = *frame.projector_S - p;
  if (n.dot(L.normalized()) < std::cos(kMaxIncidence)) return false;
  // Along the ray to the projector, two pixels at a time in the image (an occluder narrower than
  // that is a speck), until it is nearer the camera than anything measured.
  double t = 0;
  for (int step = 0; step < 1024; ++step) {
    const Eigen::Vector3d q = p + t * L;
    // Advance about two pixels: the image speed of q along the ray.
    const double du = K.fx * (L.x() * q.z() - q.x() * L.z()) / (q.z() * q.z());
    const double dv = K.fy * (L.y() * q.z() - q.y() * L.z()) / (q.z() * q.z());
    const double speed = std::max(std::abs(du), std::abs(dv));
    if (!(speed > 1e-6)) return false;
    t += 2.0 / speed;
    if (t >= 1.0) return true;
    const Eigen::Vector3d w = p + t * L;
    if (w.z() < s.nearest - band) return true;
    const Eigen::Vector2d uv = K.Project(w);
    const int iu = static_cast<int>(std::lround(uv.x())), iv = static_cast<int>(std::lround(uv.y()));
    if (iu < 0 || iv < 0 || iu >= K.width || iv >= K.height) return false;  // Cannot tell.
    const float d = frame.depth.at(iu, iv);
    if (d > 0 && std::isfinite(d) && d < w.z() - band) return false;
    const float m = z_at(iu, iv);
    if (std::isfinite(m) && m < w.z() - band) return false;
  }
  return false;
}

std::pair<int, int> PoseEstimator::Impl::TwinEvidence(const SceneView& s, const Rendering& A, const Rendering& B) const {
  const DepthFrame& frame = *s.frame;
  const float band = s.band;
  int score_a = 0, score_b = 0;
  for (int v = std::min(A.v0, B.v0); v < std::max(A.v1, B.v1); ++v) {
    for (int u = std::min(A.u0, B.u0); u < std::max(A.u1, B.u1); ++u) {
      const float a = A.At(u, v), b = B.At(u, v);
      if (!std::isfinite(a) && !std::isfinite(b)) continue;
      if (std::isfinite(a) && std::isfinite(b) && std::abs(a - b) <= band) continue;
      const float d = frame.depth.at(u, v);
      if (!(d > 0) || !std::isfinite(d)) {
        // Unmeasured: against a pose whose surface here the sensor would have measured.
        if (std::isfinite(a) && Lit(s, A, u, v)) --score_a;
        if (std::isfinite(b) && Lit(s, B, u, v)) --score_b;
        continue;
      }
      const auto agrees = [&](float z) { return !std::isfinite(z) ? 0 : std::abs(d - z) <= band ? 1 : d > z + band ? -1 : 0; };
      score_a += agrees(a);
      score_b += agrees(b);
    }
  }
  return std::pair{score_a, score_b};
}

namespace {
// How certain the evidence (keep, flip) of TwinEvidence makes the decision: 1 above a margin of
// one half of the evidence, 0.5 at none.
double EvidenceCertainty(int keep, int flip) {
  const double margin = std::abs(keep - flip) / std::max(1.0, std::abs(keep) + std::abs(static_cast<double>(flip)));
  return std::min(1.0, 0.5 + margin);
}
}  // namespace

bool PoseEstimator::Impl::PreferSecond(const SceneView& s, const Rendering& a, const Rendering& b, double& certainty) const {
  const auto [keep, flip] = TwinEvidence(s, a, b);
  certainty = EvidenceCertainty(keep, flip);
  return flip > keep;
}

double PoseEstimator::Impl::Look(const DepthFrame& frame, const Eigen::Isometry3f& X, float tol) const {
  int facing = 0, near = 0, through = 0;
  for (std::size_t i = 0; i < dense_model.size(); i += 16) {
    const Eigen::Vector3f p = X * dense_model[i].p;
    if ((X.linear() * dense_model[i].n).dot(p) >= 0 || p.z() <= 0) continue;
    const Eigen::Vector2d uv = frame.K.Project(p.cast<double>());
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    ++facing;
    if (u < 0 || v < 0 || u >= frame.K.width || v >= frame.K.height) continue;
    const float d = frame.depth.at(u, v);
    if (!(d > 0) || !std::isfinite(d)) continue;
    if (std::abs(d - p.z()) < tol) {
      ++near;
    } else if (d > p.z() + tol) {
      ++through;
    }
  }
  return facing > 0 ? static_cast<double>(near - through) / facing : 0.0;
}

PoseEstimator::Impl::Place PoseEstimator::Impl::PlaceOf(const SceneView& s, const Eigen::Isometry3f& X) const {
  return {X, Look(*s.frame, X, PlaceTolerance(s)), Look(*s.frame, X, s.band)};
}

Verified PoseEstimator::Impl::Try(const SceneView& s, const Eigen::Isometry3f& X0, const Place& place) const {
  constexpr double kAfter = 0.6;  // The screen after ICP, at the band (Promising is before).
  const Eigen::Isometry3f X = Icp(s, X0, params.icp_iterations);
  if ((X.translation() - place.X.translation()).norm() > params.nms_ratio * diameter ||
      RotationAngle(X.linear(), place.X.linear()) < params.cluster_rotation_deg * M_PI / 180.0 ||
      Look(*s.frame, X, s.band) < kAfter * place.look_band) {
    return {};
  }
  // Past the screens: settled before the contest judges it.
  const Eigen::Isometry3f Y = Settle(s, X);
  Rendering r = Render(Y, s.frame->K);
  Verified v = Verify(s, Y, r, 0);
  v.rendering = std::move(r);
  return v;
}

bool PoseEstimator::Impl::Contest(const SceneView& s, Verified& v, std::vector<Verified>& tried) const {
  // A pose that explains far less of the scene than the kept one (its surface term) is no
  // contender: the evidence where two poses differ can side with one that misses most of the
  // part. The outline term does not screen: a part lying against a neighbour of its own height
  // is flush there, so its true pose can score half the outline of a wrong one (on the obj_25
  // development bins, a part 84% visible at 0.31 against its wrong turn's 0.68).
  constexpr double kContender = 0.6;
  // On 3725 scene 8, part 21 (95% visible), the true pose from a face start lost to its twin by
  // -3 against -1 and was reported turned; that is the kept pose's seat to lose, not the
  // contender's to take. Development bins 471 -> 473 of 499, seed 3725 746 -> 747 of 830.
  constexpr int kLeastEvidence = 10;
  const double other = params.cluster_rotation_deg * M_PI / 180.0;
  std::vector<Verified*> contenders;
  for (Verified& t : tried) {
    // Screened out, slid to a neighbour or back to v's pose (Try, at v's place), or off the image.
    if (t.rendering.z.empty()) continue;
    if (t.det.surface < kContender * v.det.surface) continue;
    contenders.push_back(&t);
  }
  if (contenders.empty()) return false;
  std::stable_sort(contenders.begin(), contenders.end(),
                   [](const Verified* a, const Verified* b) { return a->det.confidence > b->det.confidence; });
  const Rendering* best = &v.rendering;
  Eigen::Matrix3f R_best = v.det.X_SO.linear().cast<float>();
  Verified* winner = nullptr;
  double certainty = 1.0;
  for (Verified* t : contenders) {
    const Eigen::Matrix3f R = t->det.X_SO.linear().cast<float>();
    if (RotationAngle(R_best, R) < other) continue;  // The same pose, found again.
    // A contender wins by kLeastEvidence pixels at least: evidence of a few pixels is none
    // (twins that differ only where both are hidden; -1 against -3 would be a clear margin).
    const auto [keep, flip] = TwinEvidence(s, *best, t->rendering);
    if (flip - keep < kLeastEvidence) continue;
    winner = t;
    best = &t->rendering;
    R_best = R;
    certainty = EvidenceCertainty(keep, flip);
  }
  if (winner == nullptr) return false;
  const int votes = v.det.votes;
  v = std::move(*winner);
  v.det.votes = votes;
  v.det.confidence *= certainty;
  return true;
}

Verified PoseEstimator::Impl::RefineAndVerify(const SceneView& s, const Eigen::Isometry3f& X0, int votes) const {
  const Impl& m = *this;
  Eigen::Isometry3f X = Icp(s, X0, m.params.icp_iterations);
  // A pose the twin test will judge is settled first, as its twin is.
  if (!m.twins.empty()) X = Settle(s, X);
  // Each pose is rendered once, for its verification and its twin evidence.
  Rendering rendering = Render(X, s.frame->K);
  Verified best = Verify(s, X, rendering, votes);
  Eigen::Isometry3f X_best = X;
  double certainty = 1.0;
  for (const Eigen::Isometry3f& S : m.twins) {
    // A pose this poorly confirmed is not reported whichever twin it is.
    if (best.det.confidence < 0.3) break;
    const Eigen::Isometry3f X_twin = Settle(s, Icp(s, X_best * S, 4));
    Rendering twin = Render(X_twin, s.frame->K);
    double clear = 1.0;
    if (PreferSecond(s, rendering, twin, clear)) {
      best = Verify(s, X_twin, twin, votes);
      X_best = X_twin;
      rendering = std::move(twin);
    }
    // Which twin it is, is part of how certain the pose is: a narrow decision costs
    // confidence (full above a margin of one half).
    certainty = std::min(certainty, clear);
  }
  best.det.confidence *= certainty;
  best.rendering = std::move(rendering);
  return best;
}

std::vector<OrientedPoint> PoseEstimator::Impl::ScenePoints(const DepthFrame& frame) const {
  return SceneFromDepth(frame, 0.25f * voxel + 0.002f, PixelStep(frame, FineVoxel()));
}

namespace {

void CheckFrame(const DepthFrame& frame) {
  frame.K.Validate();
  if (frame.depth.width != frame.K.width || frame.depth.height != frame.K.height ||
      frame.depth.depth.size() != static_cast<std::size_t>(frame.K.width) * frame.K.height) {
    throw GeometryError("pose estimation: depth image and intrinsics differ in size");
  }
  if (frame.projector_S && !frame.projector_S->allFinite()) {
    throw GeometryError("pose estimation: the projector position is not finite");
  }
}

}  // namespace

Detection PoseEstimator::Evaluate(const DepthFrame& frame, const Eigen::Isometry3d& X_SO, bool refine) const {
  const Impl& m = *impl_;
  CheckFrame(frame);
  if (!X_SO.matrix().allFinite()) throw GeometryError("pose estimation: the pose to evaluate is not finite");
  const std::vector<OrientedPoint> fine = VoxelDownsample(m.ScenePoints(frame), m.FineVoxel());
  const SpatialHash fine_hash = m.FineIndex(fine);
  const SceneView view{&frame, &fine, &fine_hash, m.Band(), Nearest(frame)};
  const Eigen::Isometry3f X = X_SO.cast<float>();
  if (!refine) return m.Verify(view, X, 0).det;
  Verified v = m.RefineAndVerify(view, X, 0);
  if (v.det.surface * v.det.outline < m.params.turn_test_confidence) {
    std::vector<Verified> tried;
    const Impl::Place place = m.PlaceOf(view, v.det.X_SO.cast<float>());
    for (const Eigen::Isometry3f& X0 : m.TurnStarts(view, place)) tried.push_back(m.Try(view, X0, place));
    (void)m.Contest(view, v, tried);
  }
  m.Polish(view, v.det, v.rendering);
  return v.det;
}

std::vector<Detection> PoseEstimator::Detect(const DepthFrame& frame, int top_k,
                                             const spec::StopCondition& stop,
                                             DetectStats* stats) const {
  const Impl& m = *impl_;
  CheckFrame(frame);
  if (top_k <= 0 || m.model.empty()) return {};
  const float diameter = static_cast<float>(m.diameter);
  const auto t_start = std::chrono::steady_clock::now();
  const auto ms = [&] { return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count(); };
  // Scene: oriented points, fine for ICP and verification, voxelised for voting.
  // Sampled about as densely as the finest use below needs (the ICP and verification cloud).
  const std::vector<OrientedPoint> raw = m.ScenePoints(frame);
  if (raw.size() < 10) return {};
  // The fine cloud and its index, on a second thread while this one prepares the voting cloud
  // and the outline (the future waits on every way out).
  std::vector<OrientedPoint> fine;
  std::optional<SpatialHash> fine_hash;
  std::future<void> fine_ready = std::async(std::launch::async, [&] {
    fine = VoxelDownsample(raw, m.FineVoxel());
    fine_hash.emplace(m.FineIndex(fine));
  });
  // Voting runs on the scene without its dominant plane, when one plane holds most of it (a
  // floor or table around few parts): coplanar pairs never vote, but every floor point would
  // still be paired with its neighbours. A large remaining scene (a full bin) then votes on
  // points sampled scene_sampling_factor coarser: the feature bins stay the model's, and a
  // true pose still gets hundreds of votes, at less than half the pairs.
  // The plane is found once, at the finer voting voxel.
  float vote_voxel = m.voxel;
  std::vector<OrientedPoint> scene = VoxelDownsample(raw, vote_voxel);
  const std::optional<OrientedPoint> plane = DominantPlane(scene, m.voxel);
  if (plane) scene = WithoutPlane(std::move(scene), *plane, m.voxel);
  if (scene.size() > 4000) {
    vote_voxel = static_cast<float>(m.params.scene_sampling_factor) * m.voxel;
    scene = VoxelDownsample(raw, vote_voxel);
    if (plane) scene = WithoutPlane(std::move(scene), *plane, m.voxel);
  }
  DetectStats local_stats;
  local_stats.scene_points = scene.size();
  if (scene.size() < 3) return {};
  // The outline, for surface-to-boundary votes, sampled like the voting cloud.
  std::vector<OrientedPoint> boundary;
  if (!m.edge_offsets.empty() && m.params.boundary_jump_ratio > 0) {
    boundary = SceneBoundary(frame, PixelStep(frame, m.FineVoxel()),
                             static_cast<float>(m.params.boundary_jump_ratio) * diameter, vote_voxel);
  }
  local_stats.boundary_points = boundary.size();
  const SpatialHash scene_hash(Positions(scene), diameter / 2);
  const SpatialHash boundary_hash(Positions(boundary), diameter / 2);
  fine_ready.get();
  const SceneView view{&frame, &fine, &*fine_hash, m.Band(), Nearest(frame)};
  local_stats.prepare_ms = ms();
  // A feature that more model pairs share than there are model points (two perpendicular faces
  // of a box, seen from anywhere on them) says little about where on the model a reference
  // lies, and its votes bury the rarer features' (on 30 obj_25 bins they would cast 47% of the
  // votes; skipping them took recall from 76% to 79%).
  const std::uint32_t common = m.params.common_feature_ratio > 0
                                   ? static_cast<std::uint32_t>(m.params.common_feature_ratio * static_cast<double>(m.model.size()))
                                   : std::numeric_limits<std::uint32_t>::max();
  // ---- Voting.
  std::vector<std::size_t> first_references;
  // Every n-th point votes, but at least ~300 do: a small scene needs all the votes it has.
  const std::size_t stride = std::clamp<std::size_t>(scene.size() / 300, 1,
                                                     static_cast<std::size_t>(m.params.reference_stride));
  for (std::size_t i = 0; i < scene.size(); i += stride) {
    first_references.push_back(i);
  }
  const auto& K = frame.K;
  // Every pass appends its refined detections and the pixels each explains.
  std::vector<Detection> all_detections;
  std::vector<Hypothesis> all_hypotheses;  // Of every pass, for the place search.
  std::vector<std::vector<std::int32_t>> all_explained;
  std::vector<Rendering> all_renderings;  // For the place search's contest and the polish.
  const auto add = [&](Verified&& v) {
    all_detections.push_back(v.det);
    all_explained.push_back(std::move(v.explained));
    all_renderings.push_back(std::move(v.rendering));
  };
  const auto run_pass = [&](const std::vector<std::size_t>& references, std::size_t to_refine) {
    const double t_pass = ms();
    std::vector<Hypothesis> hypotheses;
    std::mutex mutex;
    std::atomic<std::size_t> next{0};
    const auto vote = [&] {
      const std::size_t n_alpha = static_cast<std::size_t>(m.alpha_bins);
      const std::size_t cells = m.model.size() * n_alpha;
      std::vector<std::int32_t> accumulator(cells, 0);
      const std::size_t max_peaks = static_cast<std::size_t>(m.params.max_peaks_per_reference);
      std::vector<std::pair<std::int32_t, std::size_t>> peaks;  // (support, cell), best first.
      const float inv_step = 1.0f / m.angle_step;
      const float pi = static_cast<float>(M_PI);
      std::vector<Hypothesis> local;
      for (std::size_t r = next++; r < references.size(); r = next++) {
        if (stop.ShouldStop()) break;
        const OrientedPoint& sr = scene[references[r]];
        const Eigen::Isometry3f Ts = LocalFrame(sr);
        // The votes of the pair (sr, si) under `key` of a table: one per entry, to the entry's
        // model reference at the rotation angle that carries the model pair onto the scene's.
        // No branch per vote: the accumulator is scanned for its peaks afterwards, which costs
        // less than keeping a list of the cells voted for (a third of the votes are a cell's
        // first, an unpredictable branch).
        const auto cast = [&](const std::vector<std::uint32_t>& offsets, const std::vector<PairEntry>& entries,
                              std::uint32_t key, const OrientedPoint& si) {
          if (key + 1 >= offsets.size()) return;
          const std::uint32_t begin = offsets[key], end = offsets[key + 1];
          if (begin == end || end - begin > common) return;
          const Eigen::Vector3f q = Ts * si.p;
          const float alpha_s = std::atan2(q.z(), q.y());
          for (std::uint32_t k = begin; k < end; ++k) {
            const PairEntry& e = entries[k];
            float alpha = alpha_s - e.alpha;
            alpha += alpha < -pi ? 2 * pi : 0.0f;
            alpha -= alpha >= pi ? 2 * pi : 0.0f;
            const int bin = std::min(static_cast<int>((alpha + pi) * inv_step), m.alpha_bins - 1);
            ++accumulator[static_cast<std::size_t>(e.reference) * n_alpha + static_cast<std::size_t>(bin)];
          }
        };
        scene_hash.ForEachWithin(sr.p, diameter, [&](int i) {
          const OrientedPoint& si = scene[static_cast<std::size_t>(i)];
          bool ok = false;
          const std::uint32_t key = m.Key(sr, si, ok);
          if (ok) cast(m.offsets, m.entries, key, si);
        });
        boundary_hash.ForEachWithin(sr.p, diameter, [&](int i) {
          const OrientedPoint& bi = boundary[static_cast<std::size_t>(i)];
          bool ok = false;
          const std::uint32_t key = m.Key<true>(sr, bi, ok);
          if (ok) cast(m.edge_offsets, m.edge_entries, key, bi);
        });
        // The strongest peaks become pose candidates. Vote spreading, done at the peaks rather
        // than per vote (half the accumulator writes): a voted cell's support is its votes plus
        // its stronger neighbour's over the rotation angle. Ties go to the lower cell.
        // A row whose largest count is c holds no support above 2c: rows that cannot beat the
        // weakest peak kept are passed over after one (vectorised) maximum, and each row is
        // cleared for the next reference while it is in the cache.
        peaks.clear();
        for (std::size_t row = 0; row < cells; row += n_alpha) {
          std::int32_t* a = accumulator.data() + row;
          std::int32_t most = 0;
          for (std::size_t k = 0; k < n_alpha; ++k) most = std::max(most, a[k]);
          if (most == 0) continue;
          if (peaks.size() == max_peaks && 2 * most <= peaks.back().first) {
            std::fill(a, a + n_alpha, 0);
            continue;
          }
          for (std::size_t k = 0; k < n_alpha; ++k) {
            if (a[k] == 0) continue;
            const std::int32_t support = a[k] + std::max(a[k == 0 ? n_alpha - 1 : k - 1], a[k + 1 == n_alpha ? 0 : k + 1]);
            if (peaks.size() == max_peaks && support <= peaks.back().first) continue;
            auto at = std::upper_bound(peaks.begin(), peaks.end(), support,
                                       [](std::int32_t s, const auto& p) { return s > p.first; });
            peaks.insert(at, {support, row + k});
            if (peaks.size() > max_peaks) peaks.pop_back();
          }
          std::fill(a, a + n_alpha, 0);
        }
        std::uint32_t rank = 0;
        for (const auto& [votes, cell] : peaks) {
          if (votes < 3) break;
          const std::size_t mr = cell / n_alpha;
          const float alpha = (static_cast<float>(cell % n_alpha) + 0.5f) * m.angle_step - static_cast<float>(M_PI);
          const Eigen::Isometry3f X = Ts.inverse() * Eigen::AngleAxisf(alpha, Eigen::Vector3f::UnitX()) * m.model_frames[mr];
          local.push_back({X, votes, static_cast<std::uint32_t>(r * max_peaks) + rank++});
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      hypotheses.insert(hypotheses.end(), local.begin(), local.end());
    };
    {
      std::thread second(vote);
      vote();
      second.join();
    }
    // The two threads took the references in whatever order they came: put the hypotheses back
    // in the references' order, so that ties (in the clustering, in the place search's looks)
    // fall the same way in every run.
    std::sort(hypotheses.begin(), hypotheses.end(),
              [](const Hypothesis& a, const Hypothesis& b) { return a.order < b.order; });
    local_stats.references += references.size();
    local_stats.hypotheses += hypotheses.size();
    all_hypotheses.insert(all_hypotheses.end(), hypotheses.begin(), hypotheses.end());
    local_stats.vote_ms += ms() - t_pass;
    const double t_refine = ms();
    // ---- Pose clustering (greedy, strongest first).
    std::sort(hypotheses.begin(), hypotheses.end(), [](const Hypothesis& a, const Hypothesis& b) {
      if (a.votes != b.votes) return a.votes > b.votes;
      if (a.X_SO.translation().x() != b.X_SO.translation().x()) return a.X_SO.translation().x() < b.X_SO.translation().x();
      return a.order < b.order;
    });
    struct Cluster {
      Eigen::Isometry3f X;
      int votes;
    };
    std::vector<Cluster> clusters;
    const float t_thr = static_cast<float>(m.params.cluster_translation_ratio * m.diameter);
    const double r_thr = m.params.cluster_rotation_deg * M_PI / 180.0;
    for (const auto& h : hypotheses) {
      bool merged = false;
      for (auto& c : clusters) {
        if (SamePose(c.X, h.X_SO, t_thr, r_thr)) {
          c.votes += h.votes;
          merged = true;
          break;
        }
      }
      if (!merged) clusters.push_back({h.X_SO, h.votes});
      if (clusters.size() > 2000) break;
    }
    std::sort(clusters.begin(), clusters.end(), [](const Cluster& a, const Cluster& b) { return a.votes > b.votes; });
    // Votes rank clusters poorly in a full bin (a large face collects votes for every pose that
    // puts a model face on it). So the strongest clusters by votes get a quick look first: the
    // share of (every 16th, camera-facing) model points that land near the measured depth, less
    // those the sensor sees through; the refined ones are the best by that look.
    {
      const std::size_t looked = std::min(clusters.size(), to_refine * 6);
      clusters.resize(looked);
      const float tol = std::max(0.1f * diameter, 2.0f * m.voxel);
      std::vector<double> look(clusters.size(), 0.0);
      OnTwoThreads(clusters.size(), spec::StopCondition{}, [&](std::size_t c) { look[c] = m.Look(frame, clusters[c].X, tol); });
      std::vector<std::size_t> by_look(clusters.size());
      std::iota(by_look.begin(), by_look.end(), 0);
      std::stable_sort(by_look.begin(), by_look.end(), [&](std::size_t a, std::size_t b) {
        return std::max(look[a], 0.0) * clusters[a].votes > std::max(look[b], 0.0) * clusters[b].votes;
      });
      std::vector<Cluster> sorted;
      for (std::size_t i : by_look) sorted.push_back(clusters[i]);
      clusters = std::move(sorted);
    }
    // The best clusters, but at most clusters_per_place of them at one place (within the NMS
    // radius): in a full bin the best few hundred clusters are mostly rotations of the same few
    // parts, and refining all of them finds the same parts again.
    {
      const float place = static_cast<float>(m.params.nms_ratio * m.diameter);
      std::vector<Cluster> chosen;
      for (const Cluster& c : clusters) {
        if (chosen.size() >= to_refine) break;
        const auto crowd = std::count_if(chosen.begin(), chosen.end(), [&](const Cluster& k) {
          return (k.X.translation() - c.X.translation()).norm() < place;
        });
        if (crowd < m.params.clusters_per_place) chosen.push_back(c);
      }
      clusters = std::move(chosen);
    }

    // ---- Refinement (point-to-plane ICP) and verification, per cluster.
    // Per cluster, the detection and the pixels (v * width + u) its rendering explains:
    // measured within the band.
    std::vector<Verified> refined(clusters.size());
    OnTwoThreads(clusters.size(), stop, [&](std::size_t c) {
      refined[c] = m.RefineAndVerify(view, clusters[c].X, clusters[c].votes);
    });
    local_stats.clusters += clusters.size();
    local_stats.refine_ms += ms() - t_refine;
    for (Verified& v : refined) add(std::move(v));
  };
  // ---- Non-maximum suppression, best first: by instance position (the same part found twice,
  // whatever the rotation, so symmetric twins too), and by measured surface (a pixel shows one
  // surface, so a pose whose confirmed pixels are mostly a better detection's is that part
  // misplaced, or a phantom straddling parts).
  std::vector<Detection> kept;
  std::vector<std::size_t> kept_index;  // Of all_detections.
  std::vector<bool> claimed;
  std::vector<bool> found_claimed;  // The pixels of the detections from found_confidence up.
  std::size_t found = 0;
  const auto suppress = [&] {
    std::vector<std::size_t> order(all_detections.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      if (all_detections[a].confidence != all_detections[b].confidence) return all_detections[a].confidence > all_detections[b].confidence;
      return all_detections[a].votes > all_detections[b].votes;
    });
    kept.clear();
    kept_index.clear();
    claimed.assign(static_cast<std::size_t>(K.width) * K.height, false);
    found_claimed.assign(claimed.size(), false);
    found = 0;
    const double nms = m.params.nms_ratio * m.diameter;
    for (std::size_t i : order) {
      const Detection& d = all_detections[i];
      if (d.confidence <= 0) continue;
      const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const Detection& k) {
        return (k.X_SO.translation() - d.X_SO.translation()).norm() < nms;
      });
      if (duplicate) continue;
      const auto taken = std::count_if(all_explained[i].begin(), all_explained[i].end(),
                                       [&](std::int32_t px) { return claimed[static_cast<std::size_t>(px)]; });
      if (static_cast<double>(taken) > m.params.max_shared_surface * static_cast<double>(all_explained[i].size())) continue;
      for (std::int32_t px : all_explained[i]) claimed[static_cast<std::size_t>(px)] = true;
      // Found: a part is there (surface x outline; the twin test's doubt is about which way
      // round it lies, not whether it is there).
      if (d.surface * d.outline >= m.params.found_confidence) {
        ++found;
        for (std::int32_t px : all_explained[i]) found_claimed[static_cast<std::size_t>(px)] = true;
      }
      kept.push_back(d);
      kept_index.push_back(i);
      if (static_cast<int>(kept.size()) >= top_k) break;
    }
  };
  // More results asked, more clusters refined: each found part costs about two (one lost to a
  // wrong pose at the same place).
  run_pass(first_references, static_cast<std::size_t>(std::max(m.params.clusters_to_refine, m.params.clusters_per_result * top_k)));
  suppress();
  // Fewer parts than asked for found (from found_confidence up): a second pass votes from the
  // scene points that no such detection explains, five times as densely, and refines for the
  // parts still missing. In a full bin the first pass's references are spread over every part;
  // the second puts them where parts were missed.
  for (int pass = 1; pass <= m.params.extra_passes && !stop.ShouldStop(); ++pass) {
    const std::size_t missing = static_cast<std::size_t>(top_k) - std::min(found, static_cast<std::size_t>(top_k));
    if (missing == 0) break;
    std::vector<std::size_t> unexplained;
    for (std::size_t i = 0; i < scene.size(); ++i) {
      const Eigen::Vector2d uv = K.Project(scene[i].p.cast<double>());
      const long u = std::lround(uv.x()), v = std::lround(uv.y());
      if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
      if (!found_claimed[static_cast<std::size_t>(v) * K.width + static_cast<std::size_t>(u)]) unexplained.push_back(i);
    }
    const std::size_t dense = std::max<std::size_t>(1, stride / 5);
    std::vector<std::size_t> again;
    // Each pass starts at another offset, so that it does not repeat the last one's points.
    for (std::size_t k = static_cast<std::size_t>(pass - 1) % dense; k < unexplained.size(); k += dense) again.push_back(unexplained[k]);
    if (again.size() < 10) break;
    run_pass(again, std::max<std::size_t>(20, static_cast<std::size_t>(m.params.clusters_per_result) * missing));
    suppress();
  }
  // ---- Face starts. A box-like part standing on end shows the camera one planar face: its
  // pairs never vote (Key), and its outline, a rectangle, votes as much for a lying part's face.
  // On 30 obj_25 development bins (seed 6025), every part asked, 27 of the 61 parts missed stood
  // on end (their long axis within 25 degrees of the line of sight): of the 90 that did, 27
  // were missed; of the other 409, 34. So while fewer parts than asked are found, every planar
  // region of the scene that no near-certain detection (from turn_test_confidence) mostly
  // explains gets the model laid onto it by each face of its size (FaceStarts). Each start
  // takes four ICP steps and the quick look at the band; the two best of each region, and at
  // most face_starts_per_result per part asked, best first, are refined and verified as new
  // detections, and the suppression runs again.
  const std::size_t still_missing = static_cast<std::size_t>(top_k) - std::min(found, static_cast<std::size_t>(top_k));
  if (m.params.face_starts_per_result > 0 && still_missing > 0 && !m.faces.empty() && !stop.ShouldStop()) {
    std::vector<bool> sure(static_cast<std::size_t>(K.width) * K.height, false);
    for (std::size_t k = 0; k < kept.size(); ++k) {
      if (kept[k].surface * kept[k].outline < m.params.turn_test_confidence) continue;
      for (std::int32_t px : all_explained[kept_index[k]]) sure[static_cast<std::size_t>(px)] = true;
    }
    // Normals at the voting voxel: the fine cloud's, a pixel or two apart, are too noisy to grow
    // planes over.
    const int step = PixelStep(frame, m.voxel);
    const std::vector<OrientedPoint> coarse = SceneFromDepth(frame, 0.25f * m.voxel + 0.002f, step);
    struct FaceStart {
      Eigen::Isometry3f X;
      std::size_t region;
      double look = 0;
    };
    std::vector<FaceStart> face_starts;
    std::size_t regions = 0;
    // The starts on one region (none when it fits no face, or when it is mostly sure).
    const auto lay = [&](const std::vector<std::size_t>& members) {
      std::vector<Eigen::Vector3f> points;
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      std::size_t on_sure = 0;
      for (std::size_t i : members) {
        points.push_back(coarse[i].p);
        n += coarse[i].n;
        const Eigen::Vector2d uv = K.Project(coarse[i].p.cast<double>());
        const std::size_t px =
            static_cast<std::size_t>(std::lround(uv.y())) * K.width + static_cast<std::size_t>(std::lround(uv.x()));
        on_sure += sure[px];
      }
      if (2 * on_sure > members.size()) return std::vector<Eigen::Isometry3f>{};
      return m.FaceStarts(FitRegion(points, n.normalized()));
    };
    constexpr std::size_t kLeast = 10;
    for (const CoplanarGroup& group : PlanarRegions(coarse, K, step, view.band, kLeast)) {
      // Merged and as grown: merging mends a face that growing split, but can also join a face
      // to a neighbour's coplanar one (d6025 scene 20 part 29: 39.4 x 37.6 mm, which fits
      // another face of obj_25 instead; as grown, 37.0 x 31.9, the end face it is). Each is
      // its own region.
      std::vector<std::vector<Eigen::Isometry3f>> laid{lay(group.points)};
      for (const std::vector<std::size_t>& part : group.parts) {
        if (part.size() >= kLeast) laid.push_back(lay(part));
      }
      for (const std::vector<Eigen::Isometry3f>& starts : laid) {
        if (starts.empty()) continue;
        for (const Eigen::Isometry3f& X : starts) face_starts.push_back({X, regions});
        ++regions;
      }
    }
    OnTwoThreads(face_starts.size(), stop, [&](std::size_t k) {
      face_starts[k].X = m.Icp(view, face_starts[k].X, 4);
      face_starts[k].look = m.Look(frame, face_starts[k].X, view.band);
    });
    std::stable_sort(face_starts.begin(), face_starts.end(),
                     [](const FaceStart& a, const FaceStart& b) { return a.look > b.look; });
    std::vector<int> per_region(regions, 0);
    std::vector<Eigen::Isometry3f> chosen;
    const std::size_t most =
        static_cast<std::size_t>(m.params.face_starts_per_result) * static_cast<std::size_t>(top_k);
    for (const FaceStart& f : face_starts) {
      if (chosen.size() >= most) break;
      if (per_region[f.region]++ < 2) chosen.push_back(f.X);
    }
    std::vector<Verified> refined(chosen.size());
    OnTwoThreads(chosen.size(), stop, [&](std::size_t k) { refined[k] = m.RefineAndVerify(view, chosen[k], 0); });
    for (Verified& v : refined) add(std::move(v));
    local_stats.face_starts = chosen.size();
    if (!chosen.empty()) suppress();
  }
  // ---- The place search. A part can be kept at the right place in a wrong pose that explains
  // nearly as much as the right one: a box-like part in a wrong turn of its box (on 30 obj_25
  // bins, most misses were such), or a pose whose cluster took in the right hypotheses and kept
  // its own (the greedy clustering joins poses 30 degrees apart). Each kept detection that is
  // not near certain is tried, refined, in every turn of the box (each moved to where the
  // turned model overlays the model, where a detection of the wrong turn converged) and from
  // the place_candidates hypotheses at its place that look best (Look, to 0.05 x diameter),
  // one per cluster; Contest decides among them by the pixels where they differ. Then the
  // suppression runs again: another pose explains other pixels.
  if (m.params.turn_test_confidence > 0 && !stop.ShouldStop()) {
    const double place = m.params.nms_ratio * m.diameter;
    const float t_thr = static_cast<float>(m.params.cluster_translation_ratio * m.diameter);
    const double r_thr = m.params.cluster_rotation_deg * M_PI / 180.0;
    const float tol = m.PlaceTolerance(view);
    struct Start {
      std::size_t place;  // Of `searched`.
      Eigen::Isometry3f X;
    };
    std::vector<Start> starts;
    std::vector<std::size_t> searched;
    std::vector<Impl::Place> places;  // Of `searched`.
    for (std::size_t i : kept_index) {
      const Detection& d = all_detections[i];
      if (!(d.surface * d.outline < m.params.turn_test_confidence)) continue;
      searched.push_back(i);
      const Eigen::Isometry3f X = d.X_SO.cast<float>();
      places.push_back(m.PlaceOf(view, X));
      for (const Eigen::Isometry3f& X0 : m.TurnStarts(view, places.back())) starts.push_back({searched.size() - 1, X0});
      if (m.params.place_candidates == 0) continue;
      std::vector<std::pair<double, std::size_t>> at_place;  // (look, hypothesis)
      for (std::size_t h = 0; h < all_hypotheses.size(); ++h) {
        if ((all_hypotheses[h].X_SO.translation() - X.translation()).norm() < place) at_place.push_back({0.0, h});
      }
      for (auto& [look, h] : at_place) look = m.Look(frame, all_hypotheses[h].X_SO, tol);
      std::stable_sort(at_place.begin(), at_place.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      std::vector<Eigen::Isometry3f> chosen{X};  // The kept pose's cluster is refined already.
      for (const auto& [look, h] : at_place) {
        // Best first: once one is not Promising, none after it is.
        if (static_cast<int>(chosen.size()) > m.params.place_candidates || !Impl::Promising(look, places.back())) break;
        const Eigen::Isometry3f& Y = all_hypotheses[h].X_SO;
        const bool seen = std::any_of(chosen.begin(), chosen.end(),
                                      [&](const Eigen::Isometry3f& C) { return SamePose(C, Y, t_thr, r_thr); });
        if (seen) continue;
        chosen.push_back(Y);
        starts.push_back({searched.size() - 1, Y});
      }
    }
    std::vector<Verified> tried(starts.size());
    OnTwoThreads(starts.size(), stop, [&](std::size_t t) { tried[t] = m.Try(view, starts[t].X, places[starts[t].place]); });
    std::size_t changed = 0;
    std::vector<Eigen::Isometry3f> losers;  // The poses Contest replaced...
    std::vector<std::size_t> replaced;      // ...at these detections.
    if (!stop.ShouldStop()) {
      std::size_t t = 0;
      for (std::size_t k = 0; k < searched.size(); ++k) {
        const std::size_t i = searched[k];
        std::vector<Verified> here;
        for (; t < starts.size() && starts[t].place == k; ++t) here.push_back(std::move(tried[t]));
        Verified v{all_detections[i], std::move(all_explained[i]), std::move(all_renderings[i])};
        const Eigen::Isometry3f lost = all_detections[i].X_SO.cast<float>();
        if (m.Contest(view, v, here)) {
          ++changed;
          losers.push_back(lost);
          replaced.push_back(i);
        }
        all_detections[i] = v.det;
        all_explained[i] = std::move(v.explained);
        all_renderings[i] = std::move(v.rendering);
      }
    }
    // A pose that lost the contest at its place loses it wherever else it was found: another
    // cluster refined to the same pose (within the clustering's thresholds) would otherwise
    // outrank the winner at the next suppression and push it out as a duplicate.
    for (std::size_t j = 0; j < all_detections.size(); ++j) {
      if (std::find(replaced.begin(), replaced.end(), j) != replaced.end()) continue;
      Detection& d = all_detections[j];
      const Eigen::Isometry3f X = d.X_SO.cast<float>();
      const bool lost_already = std::any_of(losers.begin(), losers.end(),
                                            [&](const Eigen::Isometry3f& L) { return SamePose(X, L, t_thr, r_thr); });
      if (lost_already) d.confidence = 0;
    }
    local_stats.turn_tests = searched.size();
    local_stats.turned = changed;
    if (changed > 0) suppress();
  }
  // The reported poses, aligned to the measured outline (two threads).
  if (m.params.outline_iterations > 0 && !stop.ShouldStop()) {
    OnTwoThreads(kept.size(), stop, [&](std::size_t k) { m.Polish(view, kept[k], all_renderings[kept_index[k]]); });
    // Aligned, a detection is confirmed at least as well as before, perhaps better than one
    // ranked above it: best first again.
    std::stable_sort(kept.begin(), kept.end(),
                     [](const Detection& a, const Detection& b) { return a.confidence > b.confidence; });
  }
  if (stats != nullptr) *stats = local_stats;
  return kept;
}

}  // namespace binpick::perception

