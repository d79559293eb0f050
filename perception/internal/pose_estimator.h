#pragma once
// The pose estimator's internals, shared by its stages (perception/pose_estimation/*.cpp):
// the model (PoseEstimator::Impl), the oriented points and renderings the stages pass each
// other, and the free functions of each stage. Not installed; nothing outside the estimator
// includes it.

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/geometry/depth_image.h"
#include "binpick/perception/internal/spatial_hash.h"
#include "binpick/perception/pose_estimation.h"

namespace binpick::perception {
namespace internal {

struct OrientedPoint {
  Eigen::Vector3f p;
  Eigen::Vector3f n;  // Unit.
};

// Points gathered from a hash map, in a deterministic order regardless of the map's.
void SortByPosition(std::vector<OrientedPoint>& points);
// Averages points and normals per voxel. The points are sorted by cell (a hash map of cells
// cost five times as much on a 50k-point scene) and summed in input order within each.
std::vector<OrientedPoint> VoxelDownsample(const std::vector<OrientedPoint>& in, float cell);
std::vector<Eigen::Vector3f> Positions(const std::vector<OrientedPoint>& points);
// The rigid map taking p to the origin and n onto +x.
Eigen::Isometry3f LocalFrame(const OrientedPoint& op);
double RotationAngle(const Eigen::Matrix3f& a, const Eigen::Matrix3f& b);
// Whether a and b are one pose to the pose clustering: centres within t_thr (m), rotations
// within r_thr (rad).
bool SamePose(const Eigen::Isometry3f& a, const Eigen::Isometry3f& b, float t_thr, double r_thr);
// The rigid motion of the twist x = (rotation vector, translation), as ICP steps apply it.
Eigen::Isometry3f Exp(const Eigen::Matrix<double, 6, 1>& x);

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
float Nearest(const DepthFrame& frame);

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

// The turn test's turns (box_turns.cpp).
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
PlanarRegion FitRegion(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& n);
// The model's planar faces of at least 2% of its surface samples (z: the outward normal), most
// samples first: greedily, the plane through a sample that gathers most of the samples not yet
// in a face, those within 5 degrees of its normal and 0.005 x `diameter` of it. Seeds are every 64th sample
// and counted over every 4th (a face of 2% holds several seeds; every seed on a plane gathers
// the same samples), since the faces are derived at every build and every load from the cache.
std::vector<PlanarRegion> ModelFaces(const std::vector<OrientedPoint>& dense, double diameter);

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

struct Hypothesis {
  Eigen::Isometry3f X_SO;
  int votes;
  std::uint32_t order;  // Reference x peaks + peak: the same order whichever thread voted.
};

// A planar region of PlanarRegions: its points (indices) and, when it was merged, the grown
// regions it was merged from (their points; empty when it was grown whole).
struct CoplanarGroup {
  std::vector<std::size_t> points;
  std::vector<std::vector<std::size_t>> parts;
};

// The planar regions among `points` (SceneFromDepth's, on the pixel grid of `step`), each with
// its points' indices (and those of the regions it was merged from): grown from each point not
// yet in one over its four grid neighbours, taking those whose normal is within 15 degrees of the region's mean normal and that lie within `tol` of
// the plane through the region's mean; then neighbouring regions are merged while their union
// fits a plane to 0.3 x `tol` RMS and, for two of at least 10 points, their own planes lie within
// 10 degrees. Growing alone splits a face: its first points' noisy normals tilt the plane it
// grows against. On obj_25's end faces (3725, scene 36 part 16, say) it left bands of half the
// face whose least-area rectangle lay 46 degrees off the face's; merged, the whole face, and a
// face start within 1.3 degrees. Regions of fewer than `least` points are left out.
std::vector<CoplanarGroup> PlanarRegions(const std::vector<OrientedPoint>& points, const geometry::PinholeIntrinsics& K,
                                         int step, float tol, std::size_t least);

// Normals of an organised depth image from central differences `step` pixels apart, facing
// the camera, on every step-th pixel of every step-th row (in blocks of rows, one per thread).
std::vector<OrientedPoint> SceneFromDepth(const DepthFrame& frame, float max_jump_per_pixel, int step);
// The outline points of an organised depth image: pixels on the step grid (cropped to the
// region of interest) whose measured neighbour `step` pixels away, or the first measured one
// within eight steps (a projector's shadow lies beside raised edges), lies more than
// `min_jump` behind. One per `cell` voxel, at the mean of its points, with the outline's direction (n)
// from the principal axis of the outline points within `cell`; cells where the outline is not
// a line (corners, speckle) are left out.
std::vector<OrientedPoint> SceneBoundary(const DepthFrame& frame, int step, float min_jump, float cell);
// The pixel step at which neighbouring depth pixels lie about `spacing` apart: the footprint
// of a pixel at the median measured depth (sampled sparsely), between 1 and 4.
int PixelStep(const DepthFrame& frame, float spacing);
// The plane that holds more than 40% of `points` (a floor or a table), if one does: RANSAC
// over 200 seeded trials, a plane through a point along its normal. The trials run in
// parallel; of equally good ones the first wins, as when they ran one after another.
std::optional<OrientedPoint> DominantPlane(const std::vector<OrientedPoint>& points, float voxel);
// `points` without those on `plane` (within `voxel`, with an agreeing normal).
std::vector<OrientedPoint> WithoutPlane(std::vector<OrientedPoint> points, const OrientedPoint& plane, float voxel);
// Throws GeometryError unless the frame's image and intrinsics agree and its projector is finite.
void CheckFrame(const DepthFrame& frame);
// How certain the evidence (keep, flip) of TwinEvidence makes the decision: 1 above a margin of
// one half of the evidence, 0.5 at none.
double EvidenceCertainty(int keep, int flip);

}  // namespace internal

using namespace internal;  // The estimator's stages share these names; only they include this header.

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
  // Before ICP; Try screens again after it. The two screens keep the parts the search finds
  // and cut most of its cost.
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

}  // namespace binpick::perception
