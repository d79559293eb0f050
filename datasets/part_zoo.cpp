#include "binpick/datasets/part_zoo.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <utility>

#include "binpick/geometry/iso_surface.h"
#include "binpick/module/spec/error.h"

namespace binpick::datasets {

namespace {

using spec::SpecError;
using V3 = Eigen::Vector3d;
using V2 = Eigen::Vector2d;
using Sdf = std::function<double(const V3&)>;
using Loop = std::vector<V2>;

// ---- Signed distances (negative inside; exact, or a lower bound where combined by max). ----

double Box(const V3& p, const V3& centre, const V3& half) {
  const V3 q = (p - centre).cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

// A 2-D distance d (negative inside) extruded between z0 and z1.
double Extruded(double d, double z, double z0, double z1) {
  const V2 w(d, std::max(z0 - z, z - z1));
  return w.cwiseMax(0.0).norm() + std::min(w.maxCoeff(), 0.0);
}

double SegmentDistance(const V2& p, const V2& a, const V2& b) {
  const V2 ab = b - a;
  if (ab.squaredNorm() < 1e-18) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - a - t * ab).norm();
}

// Loops of a region (its outline and holes, in any orientation): inside by the even-odd rule.
double Polygon(const V2& p, const std::vector<Loop>& loops) {
  double d = std::numeric_limits<double>::infinity();
  bool inside = false;
  for (const Loop& loop : loops) {
    for (std::size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
      const V2& a = loop[j];
      const V2& b = loop[i];
      d = std::min(d, SegmentDistance(p, a, b));
      if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y())) inside = !inside;
    }
  }
  return inside ? -d : d;
}

Loop Circle(const V2& c, double r, int n = 64) {
  Loop out;
  for (int i = 0; i < n; ++i) out.emplace_back(c + r * V2(std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n)));
  return out;
}

// A stadium (slot) of length `length` (centre to centre plus the width) and width `width` along x.
Loop Stadium(const V2& c, double length, double width, int n = 24) {
  Loop out;
  const double r = 0.5 * width, half = 0.5 * std::max(0.0, length - width);
  for (int i = 0; i <= n; ++i) out.emplace_back(c + V2(half, 0) + r * V2(std::cos(-M_PI / 2 + M_PI * i / n), std::sin(-M_PI / 2 + M_PI * i / n)));
  for (int i = 0; i <= n; ++i) out.emplace_back(c + V2(-half, 0) + r * V2(std::cos(M_PI / 2 + M_PI * i / n), std::sin(M_PI / 2 + M_PI * i / n)));
  return out;
}

Loop RoundedRectangle(double length, double width, double r, int n = 8) {
  Loop out;
  r = std::min({r, 0.5 * length, 0.5 * width});
  const double hx = 0.5 * length - r, hy = 0.5 * width - r;
  const V2 corners[4] = {{hx, -hy}, {hx, hy}, {-hx, hy}, {-hx, -hy}};
  for (int c = 0; c < 4; ++c) {
    for (int i = 0; i <= n; ++i) {
      const double a = -M_PI / 2 + c * M_PI / 2 + (M_PI / 2) * i / n;
      out.emplace_back(corners[c] + r * V2(std::cos(a), std::sin(a)));
    }
  }
  return out;
}

// A loop (counter-clockwise) with its convex corners cut by `c` along both edges.
Loop Chamfered(const Loop& loop, double c) {
  if (c <= 0) return loop;
  Loop out;
  const std::size_t n = loop.size();
  for (std::size_t i = 0; i < n; ++i) {
    const V2& prev = loop[(i + n - 1) % n];
    const V2& p = loop[i];
    const V2& next = loop[(i + 1) % n];
    const V2 a = prev - p, b = next - p;
    const bool convex = a.x() * b.y() - a.y() * b.x() < 0;  // A left turn of the outline.
    const double cut = std::min({c, 0.45 * a.norm(), 0.45 * b.norm()});
    if (!convex || cut <= 0) {
      out.push_back(p);
      continue;
    }
    out.push_back(p + cut * a.normalized());
    out.push_back(p + cut * b.normalized());
  }
  return out;
}

// A section in (r, z), r >= 0, from the axis round to the axis, revolved about z. Its points on
// the axis are left out and the rest mirrored to negative r, so that the axis lies inside the
// region (a point on it is not on an edge).
Sdf Revolved(const Loop& half) {
  Loop full;
  for (const V2& v : half) {
    if (v.x() > 0) full.push_back(v);
  }
  for (std::size_t i = full.size(); i-- > 0;) full.emplace_back(-full[i].x(), full[i].y());
  const std::vector<Loop> loops{full};
  return [loops](const V3& p) { return Polygon(V2(std::hypot(p.x(), p.y()), p.z()), loops); };
}

// Polynomial smooth minimum (fillets of radius about k where two solids meet).
double SmoothMin(double a, double b, double k) {
  const double h = std::clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);
  return b + (a - b) * h - k * h * (1 - h);
}

// A cylinder of radius r about the axis through c along unit u, from s0 to s1 along it.
double Cylinder(const V3& p, const V3& c, const V3& u, double r, double s0, double s1) {
  const V3 d = p - c;
  const double s = d.dot(u);
  return Extruded((d - s * u).norm() - r, s, s0, s1);
}

// ---- Parameters. ----

struct Params {
  const PartSpec& spec;
  std::map<std::string, double> values;
  // A size that must be positive (or at least `least`).
  double Positive(const std::string& key, double least = 0) const {
    const double v = values.at(key);
    if (!(v > least)) throw SpecError(spec.family + "." + key, "must be more than " + std::to_string(least) + " mm, got " + std::to_string(v));
    return v;
  }
  double NonNegative(const std::string& key) const {
    const double v = values.at(key);
    if (!(v >= 0)) throw SpecError(spec.family + "." + key, "must be at least 0, got " + std::to_string(v));
    return v;
  }
  int Count(const std::string& key, int least, int most) const {
    const double v = values.at(key);
    if (!(v >= least && v <= most && v == std::floor(v))) {
      throw SpecError(spec.family + "." + key, "must be a whole number in [" + std::to_string(least) + ", " + std::to_string(most) + "], got " + std::to_string(v));
    }
    return static_cast<int>(v);
  }
  void Require(bool ok, const std::string& key, const std::string& why) const {
    if (!ok) throw SpecError(spec.family + "." + key, why);
  }
};

struct Family {
  const char* name;
  std::vector<std::pair<const char*, double>> defaults;
  std::vector<std::string> variants;
};

const std::vector<Family>& Families() {
  static const std::vector<Family> kFamilies{
      {"plate", {{"length", 80}, {"width", 50}, {"thickness", 4}, {"holes", 3}, {"hole_d", 8}, {"slot", 0}, {"corner_r", 4}}, {}},
      {"bracket", {{"a", 60}, {"b", 40}, {"c", 30}, {"width", 30}, {"thickness", 2}, {"bend_r", 2}, {"hole_d", 6}}, {"L", "U", "Z"}},
      {"shaft", {{"d1", 20}, {"l1", 30}, {"d2", 14}, {"l2", 25}, {"d3", 0}, {"l3", 0}, {"chamfer", 1}}, {}},
      {"washer", {{"outer_d", 30}, {"inner_d", 17}, {"thickness", 3}}, {}},
      {"tube", {{"outer_d", 25}, {"inner_d", 19}, {"length", 50}}, {}},
      {"elbow", {{"outer_d", 25}, {"inner_d", 19}, {"bend_r", 40}, {"angle", 90}}, {}},
      {"nut", {{"across_flats", 19}, {"thickness", 10}, {"bore_d", 10.2}}, {}},
      {"bolt", {{"across_flats", 13}, {"head", 5.3}, {"d", 8}, {"length", 40}}, {}},
      {"profile", {{"height", 30}, {"width", 30}, {"web", 4}, {"flange", 4}, {"length", 80}, {"chamfer", 0.5}}, {"T", "L", "U", "H"}},
      {"gear", {{"teeth", 24}, {"module", 2}, {"thickness", 10}, {"bore_d", 10}}, {}},
      {"block", {{"length", 70}, {"width", 50}, {"height", 25}, {"bosses", 2}, {"boss_d", 16}, {"boss_h", 10}, {"bore_d", 8}, {"fillet", 3}}, {}},
  };
  return kFamilies;
}

const Family& FamilyOf(const std::string& name) {
  for (const Family& f : Families()) {
    if (name == f.name) return f;
  }
  std::string known;
  for (const Family& f : Families()) known += (known.empty() ? "" : ", ") + std::string(f.name);
  throw SpecError("family", "unknown family \"" + name + "\" (known: " + known + ")");
}

Params Read(const PartSpec& spec) {
  const Family& family = FamilyOf(spec.family);
  Params p{spec, {}};
  for (const auto& [key, value] : family.defaults) p.values[key] = value;
  for (const auto& [key, value] : spec.params) {
    if (p.values.count(key) == 0) {
      std::string known;
      for (const auto& d : family.defaults) known += (known.empty() ? "" : ", ") + std::string(d.first);
      throw SpecError(spec.family + "." + key, "unknown parameter (the family has: " + known + ")");
    }
    if (!std::isfinite(value)) throw SpecError(spec.family + "." + key, "must be finite");
    p.values[key] = value;
  }
  if (!family.variants.empty() && !spec.variant.empty() &&
      std::find(family.variants.begin(), family.variants.end(), spec.variant) == family.variants.end()) {
    std::string known;
    for (const auto& v : family.variants) known += (known.empty() ? "" : ", ") + v;
    throw SpecError(spec.family + ".variant", "unknown variant \"" + spec.variant + "\" (known: " + known + ")");
  }
  if (family.variants.empty() && !spec.variant.empty()) throw SpecError(spec.family + ".variant", "the family has no variants");
  return p;
}

// A part: its distance (mm in, mm out), its bounds (mm) and its thinnest feature (mm).
struct Solid {
  Sdf f;
  Eigen::AlignedBox3d bounds;
  double thinnest = 1;
};

Solid Plate(const Params& p) {
  const double L = p.Positive("length"), W = p.Positive("width"), T = p.Positive("thickness");
  const int holes = p.Count("holes", 0, 20);
  const double hd = p.NonNegative("hole_d"), slot = p.NonNegative("slot"), cr = p.NonNegative("corner_r");
  p.Require(holes == 0 || (hd > 0 && hd < 0.8 * W), "hole_d", "must be positive and under 80% of the width for holes");
  p.Require(slot == 0 || (hd > 0 && slot < 0.8 * L), "slot", "needs hole_d (its width) and must be under 80% of the length");
  std::vector<Loop> loops{RoundedRectangle(L, W, cr)};
  const double pitch = L / (holes + 1);
  p.Require(holes == 0 || pitch > 1.2 * hd, "holes", "do not fit along the length at that hole_d");
  for (int i = 0; i < holes; ++i) {
    const V2 c(-0.5 * L + pitch * (i + 1), 0);
    if (slot > 0 && i == holes / 2) loops.push_back(Stadium(c, slot, hd));
    else loops.push_back(Circle(c, 0.5 * hd));
  }
  if (slot > 0 && holes == 0) loops.push_back(Stadium(V2::Zero(), slot, hd));
  return {[loops, T](const V3& q) { return Extruded(Polygon(q.head<2>(), loops), q.z(), -0.5 * T, 0.5 * T); },
          Eigen::AlignedBox3d(V3(-0.5 * L, -0.5 * W, -0.5 * T), V3(0.5 * L, 0.5 * W, 0.5 * T)), std::min(T, hd > 0 ? hd : T)};
}

// Bent sheet: the centre line of its section (x, z) as straight runs and bends, extruded along
// y; a hole through the middle of every run long enough for it.
Solid Bracket(const Params& p) {
  const double a = p.Positive("a"), b = p.Positive("b"), c = p.Positive("c"), W = p.Positive("width");
  const double T = p.Positive("thickness"), R = p.NonNegative("bend_r"), hd = p.NonNegative("hole_d");
  const std::string variant = p.spec.variant.empty() ? "L" : p.spec.variant;
  p.Require(hd < 0.7 * W, "hole_d", "must be under 70% of the width");
  // Runs: length; then a bend by +/-90 degrees.
  std::vector<double> runs;
  std::vector<int> turns;
  if (variant == "L") runs = {a, b}, turns = {1};
  else if (variant == "U") runs = {b, a, b}, turns = {1, 1};
  else runs = {a, b, c}, turns = {1, -1};
  struct Piece {
    bool straight;
    V2 start, dir;    // Straight: from start along dir for len.
    double len;
    V2 centre;        // Bend: about centre, radius rc, from angle a0 over sweep (signed).
    double rc, a0, sweep;
  };
  std::vector<Piece> pieces;
  V2 at(0, 0), dir(1, 0);
  const double rc = R + 0.5 * T;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    pieces.push_back({true, at, dir, runs[i], {}, 0, 0, 0});
    at += runs[i] * dir;
    if (i < turns.size()) {
      const double s = turns[i];
      const V2 left(-dir.y(), dir.x());
      const V2 centre = at + s * rc * left;
      const V2 from = at - centre;
      const double a0 = std::atan2(from.y(), from.x());
      pieces.push_back({false, {}, {}, 0, centre, rc, a0, s * M_PI / 2});
      const double a1 = a0 + s * M_PI / 2;
      at = centre + rc * V2(std::cos(a1), std::sin(a1));
      dir = V2(-s * std::sin(a1), s * std::cos(a1));
    }
  }
  const double half_t = 0.5 * T;
  const auto section = [pieces, half_t](const V2& q) {
    double d = std::numeric_limits<double>::infinity();
    for (const Piece& s : pieces) {
      if (s.straight) {
        const V2 local(( q - s.start).dot(s.dir), (q - s.start).dot(V2(-s.dir.y(), s.dir.x())));
        const V2 w = V2(std::abs(local.x() - 0.5 * s.len) - 0.5 * s.len, std::abs(local.y()) - half_t);
        d = std::min(d, w.cwiseMax(0.0).norm() + std::min(w.maxCoeff(), 0.0));
      } else {
        const V2 r = q - s.centre;
        const double ring = std::abs(r.norm() - s.rc) - half_t;
        // Inside the bend's wedge: the ring; outside it, the bend adds nothing the runs do not.
        const double lo = std::min(s.a0, s.a0 + s.sweep), hi = std::max(s.a0, s.a0 + s.sweep);
        double ang = std::atan2(r.y(), r.x());
        while (ang < lo) ang += 2 * M_PI;
        while (ang > lo + 2 * M_PI) ang -= 2 * M_PI;
        if (ang <= hi) d = std::min(d, ring);
      }
    }
    return d;
  };
  // Bounds of the section, from sampled points of the centre line grown by half the thickness.
  Eigen::AlignedBox2d box2;
  for (const Piece& s : pieces) {
    for (int k = 0; k <= 16; ++k) {
      const double t = k / 16.0;
      const V2 q = s.straight ? V2(s.start + t * s.len * s.dir)
                              : V2(s.centre + s.rc * V2(std::cos(s.a0 + t * s.sweep), std::sin(s.a0 + t * s.sweep)));
      box2.extend(q);
    }
  }
  box2.min() -= V2::Constant(half_t);
  box2.max() += V2::Constant(half_t);
  std::vector<std::pair<V3, V3>> holes;  // Centre and axis, (x, y, z) with the section in x-z.
  if (hd > 0) {
    for (const Piece& s : pieces) {
      if (!s.straight || s.len < 2.5 * hd) continue;
      const V2 m = s.start + 0.5 * s.len * s.dir, n(-s.dir.y(), s.dir.x());
      holes.emplace_back(V3(m.x(), 0, m.y()), V3(n.x(), 0, n.y()));
    }
  }
  const double hr = 0.5 * hd;
  return {[section, W, holes, hr, T](const V3& q) {
            double d = Extruded(section(V2(q.x(), q.z())), q.y(), -0.5 * W, 0.5 * W);
            for (const auto& [centre, axis] : holes) d = std::max(d, -Cylinder(q, centre, axis, hr, -T, T));
            return d;
          },
          Eigen::AlignedBox3d(V3(box2.min().x(), -0.5 * W, box2.min().y()), V3(box2.max().x(), 0.5 * W, box2.max().y())), T};
}

Solid Shaft(const Params& p) {
  const double d1 = p.Positive("d1"), l1 = p.Positive("l1"), d2 = p.NonNegative("d2"), l2 = p.NonNegative("l2");
  const double d3 = p.NonNegative("d3"), l3 = p.NonNegative("l3"), ch = p.NonNegative("chamfer");
  std::vector<std::pair<double, double>> steps{{0.5 * d1, l1}};
  if (d2 > 0 && l2 > 0) steps.emplace_back(0.5 * d2, l2);
  if (d3 > 0 && l3 > 0) steps.emplace_back(0.5 * d3, l3);
  double length = 0, rmax = 0, thinnest = 1e9;
  for (const auto& [r, l] : steps) length += l, rmax = std::max(rmax, r), thinnest = std::min({thinnest, 2 * r, l});
  p.Require(ch < 0.5 * thinnest, "chamfer", "must be under half the thinnest step");
  // The half section (r >= 0), counter-clockwise from the axis at z = 0.
  Loop half{{0, 0}};
  double z = 0;
  half.emplace_back(steps.front().first - ch, 0);
  half.emplace_back(steps.front().first, ch);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const double r = steps[i].first;
    z += steps[i].second;
    const bool last = i + 1 == steps.size();
    const double next_r = last ? 0.0 : steps[i + 1].first;
    if (last) {
      half.emplace_back(r, z - ch);
      half.emplace_back(r - ch, z);
    } else {
      half.emplace_back(r, z);
      half.emplace_back(next_r, z);
    }
  }
  half.emplace_back(0, z);
  const Sdf f = Revolved(half);
  const double mid = 0.5 * length;
  return {[f, mid](const V3& q) { return f(V3(q.x(), q.y(), q.z() + mid)); },
          Eigen::AlignedBox3d(V3(-rmax, -rmax, -mid), V3(rmax, rmax, mid)), thinnest};
}

Solid Ring(double ro, double ri, double length) {
  const Loop half{{ri, -0.5 * length}, {ro, -0.5 * length}, {ro, 0.5 * length}, {ri, 0.5 * length}};
  const std::vector<Loop> loops{half};
  return {[loops](const V3& q) {
            const double r = std::hypot(q.x(), q.y());
            return Polygon(V2(r, q.z()), loops);
          },
          Eigen::AlignedBox3d(V3(-ro, -ro, -0.5 * length), V3(ro, ro, 0.5 * length)), std::min(ro - ri, length)};
}

Solid Washer(const Params& p) {
  const double od = p.Positive("outer_d"), id = p.Positive("inner_d"), t = p.Positive("thickness");
  p.Require(id < od, "inner_d", "must be less than outer_d");
  return Ring(0.5 * od, 0.5 * id, t);
}

Solid Tube(const Params& p) {
  const double od = p.Positive("outer_d"), id = p.Positive("inner_d"), l = p.Positive("length");
  p.Require(id < od, "inner_d", "must be less than outer_d");
  return Ring(0.5 * od, 0.5 * id, l);
}

Solid Elbow(const Params& p) {
  const double ro = 0.5 * p.Positive("outer_d"), ri = 0.5 * p.Positive("inner_d"), R = p.Positive("bend_r");
  const double angle = p.Positive("angle") * M_PI / 180;
  p.Require(ri < ro, "inner_d", "must be less than outer_d");
  p.Require(R > ro, "bend_r", "must be more than half the outer diameter");
  p.Require(angle <= M_PI, "angle", "must be at most 180 degrees");
  // About the z axis in the x-y plane, from the x axis over `angle`.
  const V2 end_normal(-std::sin(angle), std::cos(angle));  // Outward at the end face.
  const auto f = [ro, ri, R, end_normal](const V3& q) {
    const V2 w(std::hypot(q.x(), q.y()) - R, q.z());
    const double tube = std::max(w.norm() - ro, ri - w.norm());
    return std::max({tube, -q.y(), q.x() * end_normal.x() + q.y() * end_normal.y()});
  };
  Eigen::AlignedBox3d box;
  for (int k = 0; k <= 32; ++k) {
    const double a = angle * k / 32;
    const V3 c(R * std::cos(a), R * std::sin(a), 0);
    box.extend(c + V3::Constant(ro));
    box.extend(c - V3::Constant(ro));
  }
  const V3 centre = box.center();
  return {[f, centre](const V3& q) { return f(q + centre); }, Eigen::AlignedBox3d(box.min() - centre, box.max() - centre), ro - ri};
}

Loop Hexagon(double across_flats) {
  Loop hex;
  const double rc = across_flats / std::sqrt(3.0);
  for (int i = 0; i < 6; ++i) hex.emplace_back(rc * std::cos(M_PI / 3 * i), rc * std::sin(M_PI / 3 * i));
  return hex;
}

Solid Nut(const Params& p) {
  const double s = p.Positive("across_flats"), m = p.Positive("thickness"), bore = p.Positive("bore_d");
  p.Require(bore < 0.85 * s, "bore_d", "must be under 85% of across_flats");
  const std::vector<Loop> hex{Hexagon(s)};
  // The 30-degree chamfer of both faces, from a circle of 0.95 across flats: the hexagon within
  // a revolved, chamfered disc.
  const double rc = s / std::sqrt(3.0), r0 = 0.475 * s, ch = std::min((rc - r0) * std::tan(M_PI / 6), 0.3 * m);
  const double rin = rc - ch / std::tan(M_PI / 6);
  const Sdf disc = Revolved({{0, -0.5 * m}, {rin, -0.5 * m}, {rc, -0.5 * m + ch}, {rc, 0.5 * m - ch}, {rin, 0.5 * m}, {0, 0.5 * m}});
  const double br = 0.5 * bore;
  return {[hex, disc, m, br](const V3& q) {
            const double prism = Extruded(Polygon(q.head<2>(), hex), q.z(), -0.5 * m, 0.5 * m);
            return std::max({prism, disc(q), br - std::hypot(q.x(), q.y())});
          },
          Eigen::AlignedBox3d(V3(-rc, -0.5 * s, -0.5 * m), V3(rc, 0.5 * s, 0.5 * m)), std::min(m, 0.5 * (s - bore))};
}

Solid Bolt(const Params& p) {
  const double s = p.Positive("across_flats"), k = p.Positive("head"), d = p.Positive("d"), l = p.Positive("length");
  p.Require(d < 0.9 * s, "d", "must be under 90% of across_flats");
  const std::vector<Loop> hex{Hexagon(s)};
  const double rc = s / std::sqrt(3.0), total = k + l, mid = 0.5 * total, r = 0.5 * d, ch = std::min(0.1 * d, 0.2 * l);
  // The head from z = 0 to k, the shank from k to k + l with a chamfered end.
  const Sdf shank = Revolved({{0, k - 0.01}, {r, k - 0.01}, {r, total - ch}, {r - ch, total}, {0, total}});
  return {[hex, shank, k, mid](const V3& q0) {
            const V3 q(q0.x(), q0.y(), q0.z() + mid);
            return std::min(Extruded(Polygon(q.head<2>(), hex), q.z(), 0, k), shank(q));
          },
          Eigen::AlignedBox3d(V3(-rc, -0.5 * s, -mid), V3(rc, 0.5 * s, mid)), std::min(k, d)};
}

Solid Profile(const Params& p) {
  const double h = p.Positive("height"), w = p.Positive("width"), tw = p.Positive("web"), tf = p.Positive("flange");
  const double len = p.Positive("length"), ch = p.NonNegative("chamfer");
  const std::string variant = p.spec.variant.empty() ? "T" : p.spec.variant;
  p.Require(tw < w && tf < h, "web", "the web and flange must be thinner than the width and height");
  Loop loop;
  if (variant == "T") loop = {{-0.5 * tw, 0}, {0.5 * tw, 0}, {0.5 * tw, h - tf}, {0.5 * w, h - tf}, {0.5 * w, h}, {-0.5 * w, h}, {-0.5 * w, h - tf}, {-0.5 * tw, h - tf}};
  else if (variant == "L") loop = {{0, 0}, {w, 0}, {w, tf}, {tw, tf}, {tw, h}, {0, h}};
  else if (variant == "U") loop = {{0, 0}, {w, 0}, {w, h}, {w - tw, h}, {w - tw, tf}, {tw, tf}, {tw, h}, {0, h}};
  else {
    p.Require(2 * tf < h, "flange", "two flanges must be thinner than the height");
    loop = {{-0.5 * w, 0}, {0.5 * w, 0}, {0.5 * w, tf}, {0.5 * tw, tf}, {0.5 * tw, h - tf}, {0.5 * w, h - tf}, {0.5 * w, h},
            {-0.5 * w, h}, {-0.5 * w, h - tf}, {-0.5 * tw, h - tf}, {-0.5 * tw, tf}, {-0.5 * w, tf}};
  }
  Eigen::AlignedBox2d box2;
  for (const V2& v : loop) box2.extend(v);
  const V2 c2 = box2.center();
  for (V2& v : loop) v -= c2;
  const std::vector<Loop> loops{Chamfered(loop, ch)};
  // The section in x-y, extruded along z.
  return {[loops, len](const V3& q) { return Extruded(Polygon(q.head<2>(), loops), q.z(), -0.5 * len, 0.5 * len); },
          Eigen::AlignedBox3d(V3(box2.min().x() - c2.x(), box2.min().y() - c2.y(), -0.5 * len),
                              V3(box2.max().x() - c2.x(), box2.max().y() - c2.y(), 0.5 * len)),
          std::min(tw, tf)};
}

Solid Gear(const Params& p) {
  const int z = p.Count("teeth", 6, 200);
  const double m = p.Positive("module"), t = p.Positive("thickness"), bore = p.NonNegative("bore_d");
  const double alpha = 20 * M_PI / 180;
  const double rp = 0.5 * m * z, ra = rp + m, rf = rp - 1.25 * m, rb = rp * std::cos(alpha);
  p.Require(rf > 0.5 * bore + m, "bore_d", "must leave at least a module of rim under the teeth");
  const auto inv = [](double a) { return std::tan(a) - a; };
  // Half the tooth's angular thickness at radius r (involute above the base circle).
  const double psi_p = M_PI / (2.0 * z);
  const auto psi = [&](double r) {
    const double rr = std::max(r, rb);
    return psi_p + inv(alpha) - inv(std::acos(std::min(1.0, rb / rr)));
  };
  Loop outline;
  constexpr int kFlank = 6;
  for (int k = 0; k < z; ++k) {
    const double c = 2 * M_PI * k / z;
    const double lo = std::max(rf, rb);
    std::vector<std::pair<double, double>> flank;  // Radius, half angle.
    flank.emplace_back(rf, psi(lo));
    for (int i = 0; i <= kFlank; ++i) {
      const double r = lo + (ra - lo) * i / kFlank;
      flank.emplace_back(r, psi(r));
    }
    for (const auto& [r, a] : flank) outline.emplace_back(r * std::cos(c - a), r * std::sin(c - a));
    for (auto it = flank.rbegin(); it != flank.rend(); ++it) outline.emplace_back(it->first * std::cos(c + it->second), it->first * std::sin(c + it->second));
  }
  std::vector<Loop> loops{outline};
  if (bore > 0) loops.push_back(Circle(V2::Zero(), 0.5 * bore));
  const double tooth = 2 * rp * psi(rp);
  return {[loops, t](const V3& q) { return Extruded(Polygon(q.head<2>(), loops), q.z(), -0.5 * t, 0.5 * t); },
          Eigen::AlignedBox3d(V3(-ra, -ra, -0.5 * t), V3(ra, ra, 0.5 * t)), std::min(t, tooth)};
}

Solid Block(const Params& p) {
  const double L = p.Positive("length"), W = p.Positive("width"), H = p.Positive("height");
  const int n = p.Count("bosses", 0, 8);
  const double bd = p.NonNegative("boss_d"), bh = p.NonNegative("boss_h"), bore = p.NonNegative("bore_d"), k = p.NonNegative("fillet");
  p.Require(n == 0 || (bd > 0 && bh > 0), "boss_d", "bosses need a diameter and a height");
  p.Require(n == 0 || bd * n < 0.9 * L, "bosses", "do not fit along the length");
  p.Require(bore < bd || n == 0, "bore_d", "must be less than boss_d");
  std::vector<V2> centres;
  for (int i = 0; i < n; ++i) centres.emplace_back(-0.5 * L + L * (i + 0.5) / n, 0);
  const double top = 0.5 * H + bh;
  const double mid = 0.5 * bh;  // Centred on the bounds.
  return {[=](const V3& q0) {
            const V3 q(q0.x(), q0.y(), q0.z() + mid);
            const double edge = std::min(0.5 * k, 0.25 * std::min({L, W, H}));
            double d = Box(q, V3::Zero(), V3(0.5 * L - edge, 0.5 * W - edge, 0.5 * H - edge)) - edge;
            for (const V2& c : centres) d = SmoothMin(d, Cylinder(q, V3(c.x(), c.y(), 0), V3::UnitZ(), 0.5 * bd, 0, top), std::max(k, 1e-6));
            for (const V2& c : centres) {
              if (bore > 0) d = std::max(d, -Cylinder(q, V3(c.x(), c.y(), 0), V3::UnitZ(), 0.5 * bore, -H, 2 * top));
            }
            return d;
          },
          Eigen::AlignedBox3d(V3(-0.5 * L, -0.5 * W, -0.5 * H - mid), V3(0.5 * L, 0.5 * W, top - mid)),
          std::min({H, W, n > 0 ? 0.5 * (bd - bore) : H})};
}

Solid SolidOf(const PartSpec& spec) {
  const Params p = Read(spec);
  if (spec.family == "plate") return Plate(p);
  if (spec.family == "bracket") return Bracket(p);
  if (spec.family == "shaft") return Shaft(p);
  if (spec.family == "washer") return Washer(p);
  if (spec.family == "tube") return Tube(p);
  if (spec.family == "elbow") return Elbow(p);
  if (spec.family == "nut") return Nut(p);
  if (spec.family == "bolt") return Bolt(p);
  if (spec.family == "profile") return Profile(p);
  if (spec.family == "gear") return Gear(p);
  return Block(p);
}

// Millimetres per metre.
constexpr double kMm = 1000.0;

double CellMm(const Solid& s) {
  const V3 size = s.bounds.sizes();
  const double area = 2 * (size.x() * size.y() + size.y() * size.z() + size.x() * size.z());
  // About eight triangles per cell of surface (the bounding box's area over-counts a little):
  // a quarter of the thinnest feature, but no finer than keeps a part near 150,000 triangles.
  return std::clamp(std::max(0.25 * s.thinnest, std::sqrt(8 * area / 150000.0)), 0.2, 1.5);
}

}  // namespace

std::vector<std::string> PartFamilies() {
  std::vector<std::string> out;
  for (const Family& f : Families()) out.emplace_back(f.name);
  return out;
}

std::map<std::string, double> FamilyDefaults(const std::string& family) {
  std::map<std::string, double> out;
  for (const auto& [key, value] : FamilyOf(family).defaults) out[key] = value;
  return out;
}

std::vector<std::string> FamilyVariants(const std::string& family) { return FamilyOf(family).variants; }

double PartCell(const PartSpec& spec) { return CellMm(SolidOf(spec)) / kMm; }

geometry::TriangleMesh MakePart(const PartSpec& spec) {
  const Solid s = SolidOf(spec);
  const double cell = CellMm(s);
  geometry::TriangleMesh mesh = geometry::MeshFromDistance(
      s.f, Eigen::AlignedBox3d(s.bounds.min() - V3::Constant(cell), s.bounds.max() + V3::Constant(cell)), cell);
  if (mesh.triangles.empty()) throw SpecError(spec.family, "the parameters leave no solid");
  const V3 centre = mesh.BoundingBox().center();
  for (V3& v : mesh.vertices) v = (v - centre) / kMm;
  return mesh;
}

const std::vector<ZooPart>& PartZoo() {
  static const std::vector<ZooPart> kZoo{
      // Development set.
      {"bracket_l_60", {"bracket", "L", {{"a", 60}, {"b", 40}, {"width", 30}, {"thickness", 2}}}, false, "thin and flat, bent"},
      {"bracket_u_100", {"bracket", "U", {{"a", 100}, {"b", 40}, {"width", 40}, {"thickness", 3}, {"hole_d", 8}}}, false, "thin, bent, near-symmetric"},
      {"plate_holes_80", {"plate", "", {{"length", 80}, {"width", 50}, {"thickness", 4}, {"holes", 3}, {"hole_d", 8}}}, false, "thin and flat, 2-fold symmetric"},
      {"shaft_stepped_70", {"shaft", "", {{"d1", 20}, {"l1", 30}, {"d2", 14}, {"l2", 25}, {"d3", 10}, {"l3", 15}}}, false, "rotationally symmetric"},
      {"washer_30", {"washer", "", {{"outer_d", 30}, {"inner_d", 17}, {"thickness", 3}}}, false, "thin, rotationally symmetric"},
      {"tube_50", {"tube", "", {{"outer_d", 25}, {"inner_d", 19}, {"length", 50}}}, false, "rotationally symmetric, hollow"},
      {"elbow_90", {"elbow", "", {{"outer_d", 25}, {"inner_d", 19}, {"bend_r", 40}, {"angle", 90}}}, false, "curved, hollow"},
      {"nut_m12", {"nut", "", {{"across_flats", 19}, {"thickness", 10}, {"bore_d", 10.2}}}, false, "dihedral symmetry (12)"},
      {"bolt_m8x40", {"bolt", "", {{"across_flats", 13}, {"head", 5.3}, {"d", 8}, {"length", 40}}}, false, "long and thin, 6-fold"},
      {"profile_t_80", {"profile", "T", {{"height", 30}, {"width", 30}, {"web", 4}, {"flange", 4}, {"length", 80}}}, false, "extruded, 2-fold"},
      {"gear_24t_m2", {"gear", "", {{"teeth", 24}, {"module", 2}, {"thickness", 10}, {"bore_d", 10}}}, false, "24-fold, flat"},
      {"block_bosses_70", {"block", "", {{"length", 70}, {"width", 50}, {"height", 25}, {"bosses", 2}, {"boss_d", 16}, {"boss_h", 10}}}, false, "cast, filleted"},
      // Test set.
      {"bracket_z_120", {"bracket", "Z", {{"a", 50}, {"b", 40}, {"c", 50}, {"width", 40}, {"thickness", 2.5}, {"hole_d", 7}}}, true, "thin, bent, 2-fold"},
      {"bracket_l_25", {"bracket", "L", {{"a", 25}, {"b", 15}, {"width", 12}, {"thickness", 1.5}, {"bend_r", 1}, {"hole_d", 4}}}, true, "small, thin"},
      {"plate_slots_250", {"plate", "", {{"length", 250}, {"width", 120}, {"thickness", 3}, {"holes", 5}, {"hole_d", 10}, {"slot", 40}, {"corner_r", 10}}}, true, "large, thin and flat"},
      {"plate_small_20", {"plate", "", {{"length", 20}, {"width", 20}, {"thickness", 2}, {"holes", 1}, {"hole_d", 6}, {"corner_r", 2}}}, true, "small, flat, 4-fold"},
      {"pin_20", {"shaft", "", {{"d1", 8}, {"l1", 4}, {"d2", 5}, {"l2", 16}, {"chamfer", 0.5}}}, true, "small, rotationally symmetric"},
      {"ring_60", {"washer", "", {{"outer_d", 60}, {"inner_d", 40}, {"thickness", 8}}}, true, "rotationally symmetric"},
      {"tube_200", {"tube", "", {{"outer_d", 40}, {"inner_d", 34}, {"length", 200}}}, true, "large, long, hollow"},
      {"elbow_45_60", {"elbow", "", {{"outer_d", 30}, {"inner_d", 22}, {"bend_r", 60}, {"angle", 45}}}, true, "curved, hollow"},
      {"nut_m20", {"nut", "", {{"across_flats", 30}, {"thickness", 16}, {"bore_d", 17.3}}}, true, "dihedral symmetry (12)"},
      {"bolt_m12x80", {"bolt", "", {{"across_flats", 18}, {"head", 7.5}, {"d", 12}, {"length", 80}}}, true, "long, 6-fold"},
      {"profile_h_120", {"profile", "H", {{"height", 40}, {"width", 40}, {"web", 4}, {"flange", 5}, {"length", 120}}}, true, "extruded, 4 symmetries"},
      {"profile_u_60", {"profile", "U", {{"height", 25}, {"width", 40}, {"web", 3}, {"flange", 3}, {"length", 60}}}, true, "extruded, 2-fold"},
      {"gear_36t_m1p5", {"gear", "", {{"teeth", 36}, {"module", 1.5}, {"thickness", 8}, {"bore_d", 12}}}, true, "36-fold, flat"},
      {"block_small_40", {"block", "", {{"length", 40}, {"width", 30}, {"height", 20}, {"bosses", 1}, {"boss_d", 14}, {"boss_h", 8}, {"bore_d", 6}}}, true, "cast, near-symmetric"},
  };
  return kZoo;
}

}  // namespace binpick::datasets
