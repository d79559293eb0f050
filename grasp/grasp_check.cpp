#include "binpick/grasp/grasp_check.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <unordered_map>

#include "binpick/grasp/internal/fcl_mesh.h"
#include "binpick/module/spec/error.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"

namespace binpick::grasp {
namespace {

using spec::SpecError;

// Points bucketed in cubes of `cell` over their bounds: a dense cell array with each cell's
// points stored contiguously (points sorted by cell), so a query is array indexing. The cell
// grows when the bounds would need more than ~2 million cells (a cloud reaching far walls).
class Grid {
 public:
  Grid() = default;
  Grid(std::vector<Eigen::Vector3f> points, float cell) : cell_(cell) {
    if (points.empty()) return;
    Eigen::AlignedBox3f bounds;
    for (const auto& p : points) bounds.extend(p);
    lo_ = bounds.min();
    const Eigen::Vector3f size = bounds.sizes();
    const double cells = static_cast<double>(size.x() / cell_ + 1) * (size.y() / cell_ + 1) * (size.z() / cell_ + 1);
    if (cells > 2e6) cell_ *= static_cast<float>(std::cbrt(cells / 2e6)) * 1.01f;
    for (int a = 0; a < 3; ++a) dims_[a] = static_cast<int>(size[a] / cell_) + 1;
    std::vector<std::uint32_t> cell_of(points.size());
    offsets_.assign(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2] + 1, 0);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3i c = Cell(points[i]);
      cell_of[i] = static_cast<std::uint32_t>(Index(c));
      ++offsets_[cell_of[i] + 1];
    }
    for (std::size_t c = 1; c < offsets_.size(); ++c) offsets_[c] += offsets_[c - 1];
    points_.resize(points.size());
    std::vector<std::uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (std::size_t i = 0; i < points.size(); ++i) points_[fill[cell_of[i]]++] = points[i];
  }
  // Calls fn(point) for every point in the cells overlapping the box [lo, hi].
  template <class Fn>
  void ForEachNear(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, Fn&& fn) const {
    if (points_.empty()) return;
    Eigen::Vector3i a = Cell(lo), b = Cell(hi);
    for (int k = 0; k < 3; ++k) {
      a[k] = std::max(a[k], 0);
      b[k] = std::min(b[k], dims_[k] - 1);
      if (a[k] > b[k]) return;
    }
    for (int x = a.x(); x <= b.x(); ++x) {
      for (int y = a.y(); y <= b.y(); ++y) {
        const std::size_t row = Index({x, y, 0});
        for (std::size_t c = row + static_cast<std::size_t>(a.z()); c <= row + static_cast<std::size_t>(b.z()); ++c) {
          for (std::uint32_t i = offsets_[c]; i < offsets_[c + 1]; ++i) fn(points_[i]);
        }
      }
    }
  }
  [[nodiscard]] const std::vector<Eigen::Vector3f>& points() const { return points_; }

 private:
  [[nodiscard]] Eigen::Vector3i Cell(const Eigen::Vector3f& p) const {
    // Clamped far outside so that the int conversion never overflows; callers clamp to dims_.
    const Eigen::Vector3f q = ((p - lo_) / cell_).cwiseMax(-1e6f).cwiseMin(1e6f);
    return {static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())), static_cast<int>(std::floor(q.z()))};
  }
  [[nodiscard]] std::size_t Index(const Eigen::Vector3i& c) const {
    return (static_cast<std::size_t>(c.x()) * dims_[1] + static_cast<std::size_t>(c.y())) * dims_[2] +
           static_cast<std::size_t>(c.z());
  }
  std::vector<Eigen::Vector3f> points_;  // Sorted by cell.
  float cell_ = 0.01f;
  Eigen::Vector3f lo_ = Eigen::Vector3f::Zero();
  int dims_[3] = {0, 0, 0};
  std::vector<std::uint32_t> offsets_;   // Cell c's points: [offsets_[c], offsets_[c + 1]).
};

}  // namespace

namespace detail {  // Not anonymous: GraspChecker::Shape holds boxes.

// An oriented box: centre and axes in S (and the inverse, for the distance test), half sizes.
struct Obb {
  Eigen::Isometry3f X_SB;
  Eigen::Vector3f half;
  Eigen::Isometry3f X_BS;
};

// Distance from p to the box (0 inside).
static float Distance(const Obb& box, const Eigen::Vector3f& p_S) {
  const Eigen::Vector3f q = (box.X_BS * p_S).cwiseAbs() - box.half;
  return q.cwiseMax(0.0f).norm();
}

static Obb ToObb(const GripperBox& b) {
  const Eigen::Isometry3f X_SB = b.X_AB.cast<float>();
  return {X_SB, (0.5 * b.size).cast<float>(), X_SB.inverse()};
}

}  // namespace detail

using detail::Distance;
using detail::Obb;
using detail::ToObb;

// What the check needs of a gripper kind: its collision boxes at a pose (the first `measured`
// of them are where the clearance is measured), how far it may stop short of the registered
// TCP, and whether the grasp still holds when it does.
struct GraspChecker::Shape {
  std::function<std::vector<Obb>(const Eigen::Isometry3d& X_SG, double opening)> boxes;
  std::size_t measured = 0;
  std::size_t must_be_seen = 0;  // The first boxes at the grasp that must lie in seen space...
  std::size_t seen_or_target = 0;  // ...and the next ones in seen space or the target's shadow.
  std::vector<double> backs{0.0};
  std::function<bool(const Eigen::Isometry3d& X_OG, double opening)> holds_after_back;
  // Whether the grasp (part frame) still holds on the part placed at a twin pose; unset: not
  // tested.
  std::function<bool(const Eigen::Isometry3d& X_OG, double opening)> holds_on_twin;
  // Set for grippers whose grasps may be turned about the closing line: whether the grasp so
  // turned leaves the part clear and holds it (part frame).
  std::function<bool(const Eigen::Isometry3d& X_OG, double opening, const PartCollision& part)> holds_turned;
};

struct GraspChecker::Impl {
  GraspCheckParams params;
  Eigen::Vector3d opening_S;
  Grid scene;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacles;
  const GraspabilityMap* map = nullptr;
  const geometry::PinholeIntrinsics* K = nullptr;
  // Built from a depth image: the image, to tell space the camera sees from space behind what
  // it sees.
  geometry::DepthImage depth;
  geometry::PinholeIntrinsics depth_K;
  int thin_step = 1;

  // Whether part of the box lies behind the measured surface, where the camera cannot see
  // (under an overhang, in a part's shadow): samples every ~2 mm inside the box, each unseen
  // when its pixel's measured depth is nearer by more than `tolerance`. Unmeasured pixels and
  // samples outside the image count as seen (as the point test treats them).
  // The target's far side as the camera looks through it: per cell of `cell` x `cell` pixels, the
  // deepest of the target's surface samples there (0: none), grown by one cell.
  struct FarSide {
    int cell = 1;
    int u0 = 0, v0 = 0, width = 0, height = 0;  // The cells held: [u0, u0 + width) x [v0, v0 + height).
    std::vector<float> depth;
    [[nodiscard]] float At(int u, int v) const {
      const int cu = u / cell - u0, cv = v / cell - v0;
      return cu >= 0 && cv >= 0 && cu < width && cv < height ? depth[static_cast<std::size_t>(cv) * width + cu] : 0.0f;
    }
  };
  // The target's mesh at X_SO rasterised into the cells its projection covers, keeping each
  // cell's deepest surface.
  [[nodiscard]] FarSide FarSideOf(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO) const {
    FarSide f;
    if (depth.depth.empty()) return f;
    f.cell = thin_step;
    const int all_w = (depth.width + f.cell - 1) / f.cell, all_h = (depth.height + f.cell - 1) / f.cell;
    std::vector<Eigen::Vector3d> uvz(part.vertices.size());
    double lo_u = 1e18, lo_v = 1e18, hi_u = -1e18, hi_v = -1e18;
    for (std::size_t i = 0; i < part.vertices.size(); ++i) {
      const Eigen::Vector3d q = X_SO * part.vertices[i];
      uvz[i] = q.z() > 1e-6 ? Eigen::Vector3d((depth_K.fx * q.x() / q.z() + depth_K.cx) / f.cell,
                                              (depth_K.fy * q.y() / q.z() + depth_K.cy) / f.cell, q.z())
                            : Eigen::Vector3d(0, 0, -1);
      if (uvz[i].z() > 0) {
        lo_u = std::min(lo_u, uvz[i].x());
        lo_v = std::min(lo_v, uvz[i].y());
        hi_u = std::max(hi_u, uvz[i].x());
        hi_v = std::max(hi_v, uvz[i].y());
      }
    }
    // The part's cells and one more each side (for the growing below), inside the image.
    f.u0 = std::clamp(static_cast<int>(std::floor(lo_u)) - 1, 0, all_w);
    f.v0 = std::clamp(static_cast<int>(std::floor(lo_v)) - 1, 0, all_h);
    f.width = std::clamp(static_cast<int>(std::floor(hi_u)) + 2, 0, all_w) - f.u0;
    f.height = std::clamp(static_cast<int>(std::floor(hi_v)) + 2, 0, all_h) - f.v0;
    if (f.width <= 0 || f.height <= 0) {
      f.width = f.height = 0;
      return f;
    }
    for (auto& q : uvz) {
      q.x() -= f.u0;
      q.y() -= f.v0;
    }
    std::vector<float> raw(static_cast<std::size_t>(f.width) * f.height, 0.0f);
    for (const auto& t : part.triangles) {
      const Eigen::Vector3d& a = uvz[static_cast<std::size_t>(t[0])];
      const Eigen::Vector3d& b = uvz[static_cast<std::size_t>(t[1])];
      const Eigen::Vector3d& c = uvz[static_cast<std::size_t>(t[2])];
      if (a.z() <= 0 || b.z() <= 0 || c.z() <= 0) continue;
      // Every cell the triangle touches gets its deepest vertex: conservative towards "inside
      // the target", and no holes between small triangles.
      const int u0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
      const int u1 = std::min(f.width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
      const int v0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
      const int v1 = std::min(f.height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
      if (u1 < u0 || v1 < v0) continue;
      const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
      const float deepest = static_cast<float>(std::max({a.z(), b.z(), c.z()}));
      for (int v = v0; v <= v1; ++v) {
        for (int u = u0; u <= u1; ++u) {
          bool inside = true;
          if (std::abs(det) > 1e-12 && (u1 > u0 || v1 > v0)) {
            // The cell's square overlaps the triangle when its centre is within half a cell of it.
            const double px = u + 0.5, py = v + 0.5;
            const double l1 = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / det;
            const double l2 = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / det;
            const double l3 = 1 - l1 - l2;
            const double slack = 0.75 / std::max(1.0, std::sqrt(std::abs(det)));
            inside = l1 >= -slack && l2 >= -slack && l3 >= -slack;
          }
          if (!inside) continue;
          float& d = raw[static_cast<std::size_t>(v) * f.width + u];
          d = std::max(d, deepest);
        }
      }
    }
    // Grown by a cell (about the scene voxel): pose error and the silhouette's mixed pixels.
    f.depth.assign(raw.size(), 0.0f);
    for (int v = 0; v < f.height; ++v) {
      for (int u = 0; u < f.width; ++u) {
        float m = 0;
        for (int y = std::max(0, v - 1); y <= std::min(f.height - 1, v + 1); ++y) {
          for (int x = std::max(0, u - 1); x <= std::min(f.width - 1, u + 1); ++x) m = std::max(m, raw[static_cast<std::size_t>(y) * f.width + x]);
        }
        f.depth[static_cast<std::size_t>(v) * f.width + u] = m;
      }
    }
    return f;
  }

  // With `target`, a sample hidden behind the measured surface still counts as seen when it is
  // no deeper than the target's far side there: it is inside the target (or touching it), which
  // hides only itself there.
  [[nodiscard]] bool PartlyUnseen(const Obb& box, float tolerance, const FarSide* target = nullptr) const {
    if (depth.depth.empty()) return false;
    constexpr float kStep = 0.002f;
    int n[3];
    for (int a = 0; a < 3; ++a) n[a] = std::max(2, static_cast<int>(std::ceil(2 * box.half[a] / kStep)) + 1);
    for (int i = 0; i < n[0]; ++i) {
      for (int j = 0; j < n[1]; ++j) {
        for (int k = 0; k < n[2]; ++k) {
          const Eigen::Vector3f local(box.half.x() * (2.0f * i / (n[0] - 1) - 1), box.half.y() * (2.0f * j / (n[1] - 1) - 1),
                                      box.half.z() * (2.0f * k / (n[2] - 1) - 1));
          const Eigen::Vector3f q = box.X_SB * local;
          if (!(q.z() > 1e-6f)) continue;
          const int u = static_cast<int>(std::lround(depth_K.fx * q.x() / q.z() + depth_K.cx));
          const int v = static_cast<int>(std::lround(depth_K.fy * q.y() / q.z() + depth_K.cy));
          if (u < 0 || v < 0 || u >= depth.width || v >= depth.height) continue;
          const float d = depth.at(u, v);
          if (!(std::isfinite(d) && d > 0 && d < q.z() - tolerance)) continue;
          if (target != nullptr) {
            const float far = target->At(u, v);
            if (far > 0 && q.z() <= far + tolerance) continue;
          }
          return true;
        }
      }
    }
    return false;
  }

  [[nodiscard]] bool HitsObstacle(const Obb& box) const {
    if (obstacles.empty()) return false;
    const Eigen::Vector3d size = (2 * box.half).cast<double>() + Eigen::Vector3d::Constant(2 * params.margin_m);
    const Eigen::Isometry3d X_SB = box.X_SB.cast<double>();
    // FCL only where the bounds overlap: most boxes are far from every wall.
    const Eigen::Vector3d reach = X_SB.linear().cwiseAbs() * (0.5 * size);
    const Eigen::AlignedBox3d bounds(X_SB.translation() - reach, X_SB.translation() + reach);
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      if (bounds.intersects(obstacle_bounds[i]) && internal::BoxTouches(*obstacles[i], size, X_SB)) return true;
    }
    return false;
  }
  std::vector<Eigen::AlignedBox3d> obstacle_bounds;  // Of each obstacle, in S.
};

void GraspChecker::AddObstacle(const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_SM) {
  if (mesh.triangles.empty()) throw geometry::GeometryError("grasp check: an obstacle mesh is empty");
  impl_->obstacles.push_back(internal::MeshObject(mesh, X_SM));
  impl_->obstacle_bounds.push_back(mesh.Transformed(X_SM).BoundingBox());
}

void GraspChecker::SetMap(const GraspabilityMap& map, const geometry::PinholeIntrinsics& K) {
  if (map.score.size() != static_cast<std::size_t>(map.width) * map.height) {
    throw SpecError("map", "its score has " + std::to_string(map.score.size()) + " values for " +
                               std::to_string(map.width) + " x " + std::to_string(map.height));
  }
  impl_->map = &map;
  impl_->K = &K;
}

void GraspCheckParams::Validate() const {
  const auto bad = [](const char* field, const std::string& what) { throw SpecError(field, what); };
  if (!(pre_grasp_m >= 0 && std::isfinite(pre_grasp_m))) bad("pre_grasp_m", "must be >= 0");
  if (!(approach_cone_deg > 0 && approach_cone_deg <= 180)) bad("approach_cone_deg", "must be in (0, 180]");
  if (!(own_surface_m >= 0 && std::isfinite(own_surface_m))) bad("own_surface_m", "must be >= 0");
  if (!(margin_m >= 0 && std::isfinite(margin_m))) bad("margin_m", "must be >= 0");
  if (!(clearance_full_m > 0 && std::isfinite(clearance_full_m))) bad("clearance_full_m", "must be positive");
  if (!(scene_voxel_m >= 0 && scene_voxel_m <= 0.02)) bad("scene_voxel_m", "must be in [0, 0.02]");
  if (!(friction > 0 && std::isfinite(friction))) bad("friction", "must be positive");
  if (max_grasps < 0) bad("max_grasps", "must be >= 0 (0: all)");
  if (!(seen_tolerance_m >= 0 && std::isfinite(seen_tolerance_m))) bad("seen_tolerance_m", "must be >= 0");
}

struct PartCollision {
  std::unique_ptr<fcl::CollisionObjectd> object;  // The mesh in the part frame.
};

PartSurface::PartSurface(const geometry::TriangleMesh& part, double own_surface) : own_surface_m(own_surface) {
  // Dense enough that the part's own points are within own_surface of a sample.
  const double spacing = std::max(0.5 * own_surface, 1e-4);
  const auto count = static_cast<std::size_t>(std::clamp(part.SurfaceArea() / (spacing * spacing), 500.0, 60000.0));
  points_O = geometry::SampleSurface(part, count, 7).points;
  if (!part.triangles.empty()) {
    auto c = std::make_shared<PartCollision>();
    c->object = internal::MeshObject(part, Eigen::Isometry3d::Identity());
    collision = std::move(c);
  }
}

std::optional<RegisteredGrasp> TurnedAboutAxis(const RegisteredGrasp& grasp, const SymmetryAxis& axis,
                                               const Eigen::Vector3d& toward_O, double min_turn_rad) {
  const Eigen::Vector3d k = axis.direction_O.normalized();
  const Eigen::Vector3d a = grasp.X_OG.linear().col(2);
  const Eigen::Vector3d a_perp = a - a.dot(k) * k;
  if (a_perp.norm() < 1e-6) return std::nullopt;
  // (R(t) a) . toward = const + cos t (a_perp . toward) + sin t ((k x a_perp) . toward).
  const double angle = std::atan2(k.cross(a_perp).dot(toward_O), a_perp.dot(toward_O));
  if (!std::isfinite(angle) || std::abs(angle) < min_turn_rad) return std::nullopt;
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = Eigen::AngleAxisd(angle, k).toRotationMatrix();
  turn.translation() = axis.point_O - turn.linear() * axis.point_O;
  RegisteredGrasp out = grasp;
  out.X_OG = turn * grasp.X_OG;
  return out;
}

std::vector<RegisteredGrasp> WithSymmetries(const std::vector<RegisteredGrasp>& grasps,
                                            const std::vector<Eigen::Isometry3d>& symmetries) {
  std::vector<RegisteredGrasp> out = grasps;
  for (const auto& S : symmetries) {
    for (const auto& g : grasps) out.push_back({S * g.X_OG, g.opening_m, g.quality});
  }
  return out;
}

void GraspChecker::Init(const Eigen::Vector3d& opening_S, const GraspCheckParams& params) {
  params.Validate();
  if (!(opening_S.allFinite() && opening_S.norm() > 1e-9)) throw SpecError("opening_S", "must be a non-zero direction");
  impl_->params = params;
  impl_->opening_S = opening_S.normalized();
}

GraspChecker::GraspChecker(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                           const Eigen::Vector3d& opening_S, const GraspCheckParams& params)
    : impl_(std::make_unique<Impl>()) {
  Init(opening_S, params);
  try {
    K.Validate();
  } catch (const std::exception& e) {
    throw SpecError("K", e.what());
  }
  if (depth.width != K.width || depth.height != K.height ||
      depth.depth.size() != static_cast<std::size_t>(depth.width) * depth.height) {
    throw SpecError("depth", "is " + std::to_string(depth.width) + " x " + std::to_string(depth.height) +
                                 ", the intrinsics " + std::to_string(K.width) + " x " + std::to_string(K.height));
  }
  std::vector<float> sampled;
  for (int v = 0; v < depth.height; v += 16) {
    for (int u = 0; u < depth.width; u += 16) {
      const float z = depth.at(u, v);
      if (std::isfinite(z) && z > 0) sampled.push_back(z);
    }
  }
  int step = 1;
  if (params.scene_voxel_m > 0 && !sampled.empty()) {
    std::nth_element(sampled.begin(), sampled.begin() + static_cast<std::ptrdiff_t>(sampled.size() / 2), sampled.end());
    step = std::clamp(static_cast<int>(params.scene_voxel_m * K.fx / sampled[sampled.size() / 2]), 1, 16);
  }
  impl_->depth = depth;
  impl_->depth_K = K;
  impl_->thin_step = step;
  std::vector<Eigen::Vector3f> points;
  for (int v = 0; v < depth.height; v += step) {
    for (int u = 0; u < depth.width; u += step) {
      const float z = depth.at(u, v);
      if (std::isfinite(z) && z > 0) points.push_back(K.Unproject(u, v, z).cast<float>());
    }
  }
  impl_->scene = Grid(std::move(points), 0.01f);
}

GraspChecker::GraspChecker(const geometry::PointCloud& scene_S, const Eigen::Vector3d& opening_S,
                           const GraspCheckParams& params)
    : impl_(std::make_unique<Impl>()) {
  Init(opening_S, params);
  std::vector<Eigen::Vector3f> points;
  const float voxel = static_cast<float>(params.scene_voxel_m);
  const bool organised = scene_S.height > 1 && static_cast<std::size_t>(scene_S.width) * scene_S.height == scene_S.size();
  if (voxel > 0 && organised) {
    // An organised cloud (a depth image's): every k-th pixel of every k-th row, k chosen from
    // the median spacing of neighbouring pixels so that points are about a voxel apart (k = 2
    // for VGA at 0.6 m, 4 for 1280 x 1024 at 0.75 m), without hashing every point.
    std::vector<float> gaps;
    for (int v = scene_S.height / 8; v < scene_S.height; v += std::max(1, scene_S.height / 8)) {
      for (int u = 0; u + 1 < scene_S.width; u += 7) {
        const Eigen::Vector3f& a = scene_S.points[static_cast<std::size_t>(v) * scene_S.width + u];
        const Eigen::Vector3f& b = scene_S.points[static_cast<std::size_t>(v) * scene_S.width + u + 1];
        if (a.allFinite() && b.allFinite()) gaps.push_back((a - b).norm());
      }
    }
    int step = 2;
    if (!gaps.empty()) {
      std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
      const float gap = gaps[gaps.size() / 2];
      if (gap > 0) step = std::clamp(static_cast<int>(voxel / gap), 1, 16);
    }
    for (int v = 0; v < scene_S.height; v += step) {
      for (int u = 0; u < scene_S.width; u += step) {
        const Eigen::Vector3f& p = scene_S.points[static_cast<std::size_t>(v) * scene_S.width + u];
        if (p.allFinite()) points.push_back(p);
      }
    }
  } else {
    std::unordered_map<std::int64_t, bool> taken;
    for (const auto& p : scene_S.points) {
      if (!p.allFinite()) continue;
      if (voxel > 0) {
        const auto q = [&](float x) { return static_cast<std::int64_t>(std::floor(x / voxel)) & 0x1FFFFF; };
        if (!taken.emplace((q(p.x()) << 42) | (q(p.y()) << 21) | q(p.z()), true).second) continue;
      }
      points.push_back(p);
    }
  }
  impl_->scene = Grid(std::move(points), 0.01f);
}

GraspChecker::~GraspChecker() = default;

namespace {

GraspChecker::Shape ParallelShape(const ParallelGripper& gripper, const geometry::TriangleMesh& part, double friction) {
  gripper.Validate();
  GraspChecker::Shape shape;
  // Boxes 0, 1: the fingers, 2: the palm, 3: what the closing fingers sweep. The clearance is
  // measured around the fingers and the sweep, where pose errors bite; the palm is only tested.
  shape.boxes = [&gripper](const Eigen::Isometry3d& X_SG, double opening) {
    std::vector<Obb> boxes;
    for (const GripperBox& b : OpenGripperBoxes(gripper, X_SG, opening, true)) boxes.push_back(ToObb(b));
    std::swap(boxes[2], boxes[3]);
    return boxes;
  };
  shape.measured = 3;
  shape.must_be_seen = 2;    // The fingers.
  shape.seen_or_target = 1;  // The sweep: it holds the target, which hides only itself.
  // The contacts may lie off the pads' centre: the gripper may stop a quarter pad short of
  // the registered TCP (the contacts stay on the inner three quarters of the pads), which
  // keeps the fingertips off what the part lies on. Stopped short, the pads meet the part
  // elsewhere: their first contacts must still hold.
  shape.backs = {0.0, 0.25 * gripper.pad_length_m};
  shape.holds_after_back = [&gripper, &part, friction](const Eigen::Isometry3d& X_OG, double opening) {
    return ContactsHold(ClosingContacts(part, gripper, X_OG, opening), X_OG, friction);
  };
  shape.holds_on_twin = shape.holds_after_back;  // The pads' first contacts, inside the cones.
  shape.holds_turned = [&gripper, &part, friction](const Eigen::Isometry3d& X_OG, double opening, const PartCollision& c) {
    for (const GripperBox& box : OpenGripperBoxes(gripper, X_OG, opening)) {
      if (internal::BoxTouches(*c.object, box.size, box.X_AB)) return false;
    }
    return ContactsHold(ClosingContacts(part, gripper, X_OG, opening), X_OG, friction);
  };
  return shape;
}

GraspChecker::Shape SuctionShape(const SuctionGripper& gripper) {
  gripper.Validate();
  GraspChecker::Shape shape;
  // Box 0: the cup and bellows (SuctionCupBox); 1: the body.
  shape.boxes = [&gripper](const Eigen::Isometry3d& X_SG, double) {
    return std::vector<Obb>{ToObb(SuctionCupBox(gripper, X_SG)), ToObb(SuctionBodyBox(gripper, X_SG))};
  };
  shape.measured = 1;
  shape.must_be_seen = 1;
  return shape;
}

}  // namespace

std::vector<CheckedGrasp> GraspChecker::Check(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                              double confidence, const std::vector<RegisteredGrasp>& grasps,
                                              const ParallelGripper& gripper, const PartSurface* surface) const {
  return Run(part, X_SO, confidence, grasps, ParallelShape(gripper, part, impl_->params.friction), surface, true);
}

std::vector<CheckedGrasp> GraspChecker::CheckBaseline(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                                      double confidence, const std::vector<RegisteredGrasp>& grasps,
                                                      const ParallelGripper& gripper, const PartSurface* surface) const {
  return Run(part, X_SO, confidence, grasps, ParallelShape(gripper, part, impl_->params.friction), surface, false);
}

std::vector<CheckedGrasp> GraspChecker::Check(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                              double confidence, const std::vector<RegisteredGrasp>& grasps,
                                              const SuctionGripper& gripper, const PartSurface* surface) const {
  return Run(part, X_SO, confidence, grasps, SuctionShape(gripper), surface, true);
}

std::vector<CheckedGrasp> GraspChecker::CheckBaseline(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                                      double confidence, const std::vector<RegisteredGrasp>& grasps,
                                                      const SuctionGripper& gripper, const PartSurface* surface) const {
  return Run(part, X_SO, confidence, grasps, SuctionShape(gripper), surface, false);
}

std::vector<CheckedGrasp> GraspChecker::Run(const geometry::TriangleMesh& part, const Eigen::Isometry3d& X_SO,
                                            double confidence, const std::vector<RegisteredGrasp>& grasps,
                                            const Shape& shape, const PartSurface* surface, bool indexed) const {
  if (!(confidence >= 0 && confidence <= 1)) throw SpecError("confidence", "must be in [0, 1]");
  const GraspCheckParams& p = impl_->params;
  std::vector<CheckedGrasp> out;
  if (grasps.empty() || part.triangles.empty()) return out;
  if (surface != nullptr && surface->own_surface_m != p.own_surface_m) {
    throw SpecError("surface", "drawn for own_surface_m " + std::to_string(surface->own_surface_m) + ", the check uses " +
                                   std::to_string(p.own_surface_m));
  }
  const std::optional<PartSurface> drawn = surface == nullptr ? std::optional<PartSurface>(PartSurface(part, p.own_surface_m))
                                                              : std::nullopt;
  const PartSurface& samples = surface != nullptr ? *surface : *drawn;
  std::vector<Eigen::Vector3f> own;
  own.reserve(samples.points_O.size());
  for (const auto& q : samples.points_O) own.push_back((X_SO.cast<float>() * q));
  const float own_cell = static_cast<float>(std::max(p.own_surface_m, 1e-3));
  const Impl::FarSide far_side = impl_->FarSideOf(part, X_SO);
  const Grid own_grid(std::move(own), own_cell);
  const auto is_own = [&](const Eigen::Vector3f& q) {
    bool found = false;
    const Eigen::Vector3f r = Eigen::Vector3f::Constant(static_cast<float>(p.own_surface_m));
    own_grid.ForEachNear(q - r, q + r, [&](const Eigen::Vector3f& s) {
      found = found || (s - q).norm() <= static_cast<float>(p.own_surface_m);
    });
    return found;
  };
  const double cos_cone = std::cos(p.approach_cone_deg * M_PI / 180.0);
  // The grasps to test: each registered one, and for a parallel gripper the same closing line
  // turned so that the approach comes straight through the opening (once per closing line;
  // not when the registered approach is within kMinTurn of it already).
  struct Entry {
    RegisteredGrasp r;
    bool turned = false;
  };
  std::vector<Entry> entries;
  entries.reserve(2 * grasps.size());
  const bool turn = shape.holds_turned && samples.collision != nullptr;
  constexpr double kMinTurn = 5 * M_PI / 180;
  std::vector<std::size_t> turned_at;
  for (const RegisteredGrasp& g : grasps) {
    entries.push_back({g, false});
    if (!turn) continue;
    const Eigen::Matrix3d R_SG = X_SO.linear() * g.X_OG.linear();
    const Eigen::Vector3d x = R_SG.col(0), o = impl_->opening_S;
    Eigen::Vector3d z = o - o.dot(x) * x;
    if (z.norm() < 1e-6) continue;
    z.normalize();
    if (z.dot(o) < cos_cone || R_SG.col(2).dot(z) > std::cos(kMinTurn)) continue;
    Eigen::Matrix3d R;
    R.col(0) = x;
    R.col(2) = z;
    R.col(1) = z.cross(x);
    RegisteredGrasp t = g;
    t.X_OG.linear() = X_SO.linear().transpose() * R;
    const bool seen_before = std::any_of(turned_at.begin(), turned_at.end(), [&](std::size_t k) {
      const RegisteredGrasp& e = entries[k].r;
      return (e.X_OG.translation() - t.X_OG.translation()).norm() < 1e-3 && e.X_OG.linear().col(0).dot(t.X_OG.linear().col(0)) > 0.9995 &&
             std::abs(e.opening_m - t.opening_m) < 1e-4;
    });
    if (seen_before) continue;
    turned_at.push_back(entries.size());
    entries.push_back({t, true});
  }
  const float margin = static_cast<float>(p.margin_m);
  const float look = static_cast<float>(p.clearance_full_m);
  // Each grasp on its own (the threads share them); the result of grasp i goes to slot i, so the
  // outcome does not depend on the threads' interleaving. Shared state is only read: the scene
  // and own-surface grids, the part mesh, and FCL's obstacles (FCL's collide copies what it
  // mutates, and its dispatch table is a function-local static, initialised once; FCL #224, #253).
  // Per registered grasp, the first of its variants that passes (slot 2 gi + v; v = 0: at the
  // TCP, 1: stopped short).
  std::vector<std::optional<CheckedGrasp>> slots(2 * entries.size());
  ParallelFor(entries.size(), [&](std::size_t gi) {
    const RegisteredGrasp& r = entries[gi].r;
    const Eigen::Isometry3d X_registered = X_SO * r.X_OG;
    const Eigen::Vector3d approach = X_registered.linear().col(2);
    if (approach.dot(impl_->opening_S) < cos_cone) return;  // Not through the bin's opening.
    for (std::size_t variant = 0; variant < shape.backs.size() && variant < 2; ++variant) {
      const double back = shape.backs[variant];
      Eigen::Isometry3d X_SG = X_registered;
      X_SG.translation() -= back * approach;
      Eigen::Isometry3d X_pre = X_SG;
      X_pre.translation() -= p.pre_grasp_m * approach;
      std::vector<Obb> boxes = shape.boxes(X_SG, r.opening_m);
      for (const Obb& b : shape.boxes(X_pre, r.opening_m)) boxes.push_back(b);
      float clearance = look;
      bool hit = false;
      for (std::size_t k = 0; k < boxes.size(); ++k) {
        const Obb& box = boxes[k];
        if (impl_->HitsObstacle(box)) {
          hit = true;
          break;
        }
        // The clearance is measured around the shape's first boxes at the grasp; the others
        // and the pre-grasp are only tested.
        const bool measure = k < shape.measured;
        const float box_look = measure ? look : margin;
        const auto visit = [&](const Eigen::Vector3f& q) {
          if (hit) return;
          const float d = Distance(box, q);
          if (d > margin && (!measure || d >= clearance)) return;
          if (is_own(q)) return;
          if (d <= margin) hit = true;
          if (measure) clearance = std::min(clearance, d);
        };
        if (indexed) {
          // The box's bounds in S, grown by the look-out distance.
          const Eigen::Vector3f reach = box.X_SB.linear().cwiseAbs() * box.half + Eigen::Vector3f::Constant(box_look);
          impl_->scene.ForEachNear(box.X_SB.translation() - reach, box.X_SB.translation() + reach, visit);
        } else {
          for (const Eigen::Vector3f& q : impl_->scene.points()) visit(q);
        }
        if (hit) break;
      }
      if (hit) continue;
      CheckedGrasp c;
      c.X_SG = X_SG;
      c.X_OG = r.X_OG;
      c.X_OG.translation() -= back * r.X_OG.linear().col(2);
      if (back > 0 && !shape.holds_after_back(c.X_OG, r.opening_m)) continue;
      c.opening_m = r.opening_m;
      c.clearance_m = clearance;
      c.map_score = impl_->map != nullptr ? MapScoreAt(*impl_->map, *impl_->K, X_SG) : 1.0;
      c.graspability = confidence * std::min(1.0, static_cast<double>(clearance) / p.clearance_full_m) *
                       0.5 * (r.quality + 1) * 0.5 * (c.map_score + 1);
      slots[gi * 2 + variant] = c;
      break;  // The first variant that passes (the stopped-short one costs a closing on the mesh).
    }
  });
  // What the camera cannot see may hold a part (one lying half under the target, say): the
  // fingers (the cup) must come down through seen space. Tested best first until max_grasps
  // pass.
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (slots[i]) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return slots[a]->graspability > slots[b]->graspability; });
  const float tolerance = static_cast<float>(p.seen_tolerance_m);
  const auto seen = [&](std::size_t slot) {
    const CheckedGrasp& c = *slots[slot];
    if (entries[slot / 2].turned && !shape.holds_turned(c.X_OG, c.opening_m, *samples.collision)) return false;
    // A twin of the detected pose (the part may be it) must be held by the same gripper pose:
    // in the twin's frame the grasp is T^-1 X_OG.
    if (shape.holds_on_twin) {
      for (const Eigen::Isometry3d& T : samples.twins) {
        if (!shape.holds_on_twin(T.inverse() * c.X_OG, c.opening_m)) return false;
      }
    }
    std::vector<Obb> boxes = shape.boxes(c.X_SG, c.opening_m);
    for (std::size_t k = 0; k < shape.must_be_seen + shape.seen_or_target; ++k) {
      // Grown sideways by the margin, as for the point test (not along the approach: a cup's
      // lip sits on the surface).
      Obb grown = boxes[k];
      if (k < shape.must_be_seen) grown.half += Eigen::Vector3f(margin, margin, 0);
      if (impl_->PartlyUnseen(grown, tolerance, k < shape.must_be_seen ? nullptr : &far_side)) return false;
    }
    return true;
  };
  std::vector<char> taken(entries.size(), 0);
  if (p.max_grasps == 0) {
    // All of them: the tests in parallel, then the same selection.
    std::vector<char> ok(slots.size(), 0);
    ParallelFor(order.size(), [&](std::size_t i) { ok[order[i]] = seen(order[i]) ? 1 : 0; });
    for (std::size_t i : order) {
      if (!ok[i] || taken[i / 2]) continue;
      taken[i / 2] = 1;
      out.push_back(*slots[i]);
    }
  } else {
    for (std::size_t i : order) {
      if (taken[i / 2] || !seen(i)) continue;
      taken[i / 2] = 1;
      out.push_back(*slots[i]);
      if (static_cast<int>(out.size()) >= p.max_grasps) break;
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const CheckedGrasp& a, const CheckedGrasp& b) { return a.graspability > b.graspability; });
  return out;
}

}  // namespace binpick::grasp
