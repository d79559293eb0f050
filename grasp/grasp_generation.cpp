#include "binpick/grasp/grasp_generation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>


#include "binpick/grasp/internal/fcl_mesh.h"
#include "binpick/module/spec/error.h"

namespace binpick::grasp {
namespace {

using spec::SpecError;

// The part as an FCL BVH, built once per generation.
class PartCollider {
 public:
  explicit PartCollider(const geometry::TriangleMesh& part) : object_(internal::MeshObject(part, Eigen::Isometry3d::Identity())) {}
  // Whether a box of `size` centred at X_OB (box frame in the part frame) touches the part.
  [[nodiscard]] bool Touches(const Eigen::Vector3d& size, const Eigen::Isometry3d& X_OB) const {
    return internal::BoxTouches(*object_, size, X_OB);
  }

 private:
  std::unique_ptr<fcl::CollisionObjectd> object_;
};

bool OpenTouches(const PartCollider& part, const ParallelGripper& g, const Eigen::Isometry3d& X_OG, double opening) {
  for (const GripperBox& box : OpenGripperBoxes(g, X_OG, opening)) {
    if (part.Touches(box.size, box.X_AB)) return true;
  }
  return false;
}

// A frame with z = approach and x = closing (or any direction normal to z for suction).
Eigen::Matrix3d Frame(const Eigen::Vector3d& x, const Eigen::Vector3d& z) {
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

Eigen::Vector3d AnyNormal(const Eigen::Vector3d& z) {
  const Eigen::Vector3d a = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return (a - a.dot(z) * z).normalized();
}

// Whether grasp `g` is within the spacing of one already kept with the same axes.
bool NearKept(const std::vector<RegisteredGrasp>& kept, const Eigen::Isometry3d& X, double spacing) {
  const double same = std::cos(10 * M_PI / 180);
  return std::any_of(kept.begin(), kept.end(), [&](const RegisteredGrasp& k) {
    return (k.X_OG.translation() - X.translation()).norm() < spacing &&
           std::abs(k.X_OG.linear().col(0).dot(X.linear().col(0))) > same &&
           k.X_OG.linear().col(2).dot(X.linear().col(2)) > same;
  });
}

// n directions spread evenly over the unit sphere (a Fibonacci lattice).
std::vector<Eigen::Vector3d> SphereDirections(int n) {
  std::vector<Eigen::Vector3d> out;
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - (2 * i + 1) / static_cast<double>(n);
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    out.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return out;
}

}  // namespace

// Moller-Trumbore over every triangle: parts have thousands, and a grasp asks for 18 rays.
std::pair<double, Eigen::Vector3d> RayCast(const geometry::TriangleMesh& mesh, const Eigen::Vector3d& o,
                                        const Eigen::Vector3d& d, double max_t) {
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d e1 = mesh.vertices[static_cast<std::size_t>(t[1])] - a;
    const Eigen::Vector3d e2 = mesh.vertices[static_cast<std::size_t>(t[2])] - a;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-15) continue;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const double hit = e2.dot(q) / det;
    if (hit > 1e-9 && hit <= max_t && hit < best) {
      best = hit;
      normal = e1.cross(e2).normalized();
    }
  }
  return {best, normal};
}

std::array<FingerContact, 2> ClosingContacts(const geometry::TriangleMesh& part, const ParallelGripper& g,
                                             const Eigen::Isometry3d& X_OG, double opening) {
  std::array<FingerContact, 2> out;
  const Eigen::Vector3d x = X_OG.linear().col(0), y = X_OG.linear().col(1), z = X_OG.linear().col(2);
  for (int f = 0; f < 2; ++f) {
    const double side = f == 0 ? -1.0 : 1.0;
    const Eigen::Vector3d push = -side * x;
    double first = std::numeric_limits<double>::infinity();
    for (const double dy : {-0.4, 0.0, 0.4}) {
      for (const double dz : {-0.4, 0.0, 0.4}) {
        const Eigen::Vector3d start = X_OG.translation() + side * 0.5 * opening * x + dy * g.finger_width_m * y +
                                      dz * g.pad_length_m * z;
        const auto [t, n] = RayCast(part, start, push, opening - g.min_opening_m);
        if (t < first) {
          first = t;
          out[static_cast<std::size_t>(f)] = {true, start + t * push, n, t};
        }
      }
    }
  }
  return out;
}

bool ContactsHold(const std::array<FingerContact, 2>& contacts, const Eigen::Isometry3d& X_OG, double friction) {
  const double cos_cone = std::cos(std::atan(friction));
  for (int f = 0; f < 2; ++f) {
    const FingerContact& c = contacts[static_cast<std::size_t>(f)];
    if (!c.touched) return false;
    const Eigen::Vector3d push = (f == 0 ? 1.0 : -1.0) * X_OG.linear().col(0);
    // The finger pushes against the surface, inside the cone about its inward normal.
    if (std::abs(c.normal_O.dot(push)) < cos_cone) return false;
  }
  return true;
}

void GraspGenerationParams::Validate() const {
  const auto bad = [](const char* field, const std::string& what) { throw SpecError(field, what); };
  if (samples < 10 || samples > 200000) bad("samples", "must be in [10, 200000]");
  if (!(friction > 0 && std::isfinite(friction))) bad("friction", "must be positive");
  if (approaches < 1 || approaches > 360) bad("approaches", "must be in [1, 360]");
  if (max_grasps < 0) bad("max_grasps", "must be >= 0");
  if (directions < 1 || directions > 10000) bad("directions", "must be in [1, 10000]");
  if (!(min_spacing_m >= 0 && std::isfinite(min_spacing_m))) bad("min_spacing_m", "must be >= 0");
}

bool OpenGripperTouches(const geometry::TriangleMesh& part, const ParallelGripper& gripper,
                        const Eigen::Isometry3d& X_OG, double opening_m) {
  return OpenTouches(PartCollider(part), gripper, X_OG, opening_m);
}

std::vector<RegisteredGrasp> GenerateGrasps(const geometry::TriangleMesh& part, const ParallelGripper& g,
                                            const GraspGenerationParams& p) {
  p.Validate();
  g.Validate();
  const geometry::PointCloud s = geometry::SampleSurface(part, static_cast<std::size_t>(p.samples), p.seed);
  const double cos_cone = std::cos(std::atan(p.friction));
  const double widest = g.stroke_m - 2 * g.clearance_m;
  // Per sample, the most antipodal partner that fits the stroke.
  struct Pair {
    std::size_t i, j;
    double quality;
  };
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3d pi = s.points[i].cast<double>(), ni = s.normals[i].cast<double>();
    double best = -1;
    std::size_t best_j = 0;
    for (std::size_t j = 0; j < s.size(); ++j) {
      const Eigen::Vector3d d = s.points[j].cast<double>() - pi;
      const double length = d.norm();
      if (length < std::max(1e-4, g.min_opening_m) || length > widest) continue;
      const Eigen::Vector3d u = d / length;
      // The finger at p pushes along u, the one at q along -u: each within its cone about the
      // inward normal (-n).
      const double at_p = -u.dot(ni), at_q = u.dot(s.normals[j].cast<double>());
      const double worst = std::min(at_p, at_q);
      if (worst >= cos_cone && worst > best) {
        best = worst;
        best_j = j;
      }
    }
    if (best >= 0) pairs.push_back({i, best_j, (best - cos_cone) / (1 - cos_cone)});
  }
  std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.quality > b.quality; });
  // Every closing line with `approaches` directions about it is a candidate; each goes to the
  // cell of its approach direction (part frame), and cells give grasps in turns, best quality
  // first. A part lies in the bin in any pose, and only grasps approaching from above are
  // usable there, so the set must cover every approach rather than hold the best closing line
  // from eight sides.
  struct Candidate {
    Eigen::Isometry3d X_OG;
    double fit, quality;
    double depth;  // How far the TCP lies past the part's top, seen along the approach.
  };
  const std::vector<Eigen::Vector3d> cells = SphereDirections(p.directions);
  std::vector<std::vector<Candidate>> by_cell(cells.size());
  for (const Pair& pair : pairs) {
    const Eigen::Vector3d a = s.points[pair.i].cast<double>(), b = s.points[pair.j].cast<double>();
    const Eigen::Vector3d x = (b - a).normalized();
    const Eigen::Vector3d y0 = AnyNormal(x);
    for (int k = 0; k < p.approaches; ++k) {
      const double angle = 2 * M_PI * k / p.approaches;
      const Eigen::Vector3d z = std::cos(angle) * y0 + std::sin(angle) * x.cross(y0);
      Candidate c{Eigen::Isometry3d::Identity(), std::max((b - a).norm() + 2 * g.clearance_m, g.min_opening_m), pair.quality, 0};
      c.X_OG.linear() = Frame(x, z);
      c.X_OG.translation() = 0.5 * (a + b);
      double top = std::numeric_limits<double>::infinity();
      for (const auto& q : s.points) top = std::min(top, z.dot(q.cast<double>()));
      c.depth = z.dot(c.X_OG.translation()) - top;
      std::size_t best = 0;
      for (std::size_t d = 1; d < cells.size(); ++d) {
        if (cells[d].dot(z) > cells[best].dot(z)) best = d;
      }
      by_cell[best].push_back(c);
    }
  }
  // In each cell, the best closing lines first (quality in tenths), and among equals the
  // shallowest: fingers that reach least far past the part's top meet least of what lies
  // beside and beneath it in a bin.
  for (auto& cell : by_cell) {
    std::stable_sort(cell.begin(), cell.end(), [](const Candidate& a, const Candidate& b) {
      const int qa = static_cast<int>(std::floor(a.quality * 10 + 1e-9)), qb = static_cast<int>(std::floor(b.quality * 10 + 1e-9));
      return qa != qb ? qa > qb : a.depth < b.depth;
    });
  }
  const PartCollider collider(part);
  std::vector<RegisteredGrasp> out;
  std::vector<std::size_t> next(cells.size(), 0);
  std::vector<int> misses(cells.size(), 0);
  // A cell whose candidates keep failing (the open gripper inside the part from that side) is
  // closed after this many in a row, so that generation time stays bounded.
  constexpr int kMissesToClose = 24;
  bool any = true;
  while (any && static_cast<int>(out.size()) < p.max_grasps) {
    any = false;
    for (std::size_t d = 0; d < cells.size() && static_cast<int>(out.size()) < p.max_grasps; ++d) {
      // The cell's next candidate that passes.
      while (next[d] < by_cell[d].size() && misses[d] < kMissesToClose) {
        const Candidate& c = by_cell[d][next[d]++];
        any = true;
        if (NearKept(out, c.X_OG, p.min_spacing_m)) continue;
        bool kept = false;
        // Opened just enough, else as wide as it goes.
        for (const double opening : {c.fit, g.stroke_m}) {
          if (!OpenTouches(collider, g, c.X_OG, opening)) {
            if (ContactsHold(ClosingContacts(part, g, c.X_OG, opening), c.X_OG, p.friction)) {
              out.push_back({c.X_OG, opening, c.quality});
              kept = true;
            }
            break;
          }
        }
        if (kept) {
          misses[d] = 0;
          break;
        }
        ++misses[d];
      }
    }
  }
  return out;
}

namespace {

bool PatchOnFace(const geometry::TriangleMesh& part, const SuctionGripper& g, const Eigen::Isometry3d& X_OG,
                 double radius) {
  const Eigen::Vector3d x = X_OG.linear().col(0), y = X_OG.linear().col(1), z = X_OG.linear().col(2);
  const double back = 0.005;
  const double cos_normal = std::cos(10 * M_PI / 180);
  for (int ring = 0; ring <= 2; ++ring) {
    const int n = ring == 0 ? 1 : 16;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * k / n;
      const Eigen::Vector3d start =
          X_OG.translation() + 0.5 * ring * radius * (std::cos(a) * x + std::sin(a) * y) - back * z;
      const auto [t, normal] = RayCast(part, start, z, back + 2 * g.flatness_m);
      if (!std::isfinite(t) || std::abs(t - back) > g.flatness_m || std::abs(normal.dot(z)) < cos_normal) return false;
    }
  }
  return true;
}

}  // namespace

std::vector<RegisteredGrasp> GenerateGrasps(const geometry::TriangleMesh& part, const SuctionGripper& g,
                                            const GraspGenerationParams& p) {
  p.Validate();
  g.Validate();
  const geometry::PointCloud s = geometry::SampleSurface(part, static_cast<std::size_t>(p.samples), p.seed);
  const double radius = 0.5 * g.min_flat_patch_m;
  // Samples expected in a flat disc of that radius; a patch over an edge has fewer on its plane.
  const double expected = static_cast<double>(s.size()) * M_PI * radius * radius / part.SurfaceArea();
  const double same_normal = std::cos(10 * M_PI / 180);
  struct Patch {
    std::size_t i;
    double quality;
  };
  std::vector<Patch> patches;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3d pi = s.points[i].cast<double>(), ni = s.normals[i].cast<double>();
    double worst = 0;
    int on_plane = 0;
    bool flat = true;
    for (std::size_t j = 0; j < s.size() && flat; ++j) {
      const Eigen::Vector3d d = s.points[j].cast<double>() - pi;
      if (d.norm() > radius) continue;
      const double signed_off = d.dot(ni);
      if (signed_off < -g.flatness_m) continue;  // Behind the patch (the part's far side): no obstacle.
      const double off = std::abs(signed_off);
      if (off > g.flatness_m || s.normals[j].cast<double>().dot(ni) < same_normal) {
        flat = false;
        break;
      }
      worst = std::max(worst, off);
      ++on_plane;
    }
    if (flat && on_plane >= 0.8 * expected) patches.push_back({i, 1.0 - worst / g.flatness_m});
  }
  std::stable_sort(patches.begin(), patches.end(), [](const Patch& a, const Patch& b) { return a.quality > b.quality; });
  const PartCollider collider(part);
  std::vector<RegisteredGrasp> out;
  for (const Patch& patch : patches) {
    if (static_cast<int>(out.size()) >= p.max_grasps) break;
    const Eigen::Vector3d z = -s.normals[patch.i].cast<double>();  // Approach against the normal.
    Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();
    X_OG.linear() = Frame(AnyNormal(z), z);
    X_OG.translation() = s.points[patch.i].cast<double>();
    if (NearKept(out, X_OG, p.min_spacing_m)) continue;
    // The whole patch on the face: rays along the approach from just in front of it, over the
    // centre and two rings (the patch's rim and half of it), each meeting the part within the
    // flatness of the lip's plane on a face turned to the cup. This catches a patch hanging over
    // an edge, which the samples' count alone lets through by up to a fifth of its area.
    if (!PatchOnFace(part, g, X_OG, radius)) continue;
    // The body above the bellows (z < 0 in G) must clear the part.
    const GripperBox body = SuctionBodyBox(g, X_OG);
    if (collider.Touches(body.size, body.X_AB)) continue;
    out.push_back({X_OG, 0.0, patch.quality});
  }
  return out;
}

}  // namespace binpick::grasp
