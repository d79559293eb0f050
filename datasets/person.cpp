#include "binpick/datasets/person.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "binpick/geometry/errors.h"

namespace binpick::datasets {

namespace {

// The closest point to p on segment a-b.
Eigen::Vector3d ClosestOnSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0) return a;
  return a + std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) * ab;
}

// A frame whose z runs along a-b.
Eigen::Isometry3d AxisFrame(const Capsule& c) {
  Eigen::Vector3d z = c.b - c.a;
  const double len = z.norm();
  z = len > 0 ? Eigen::Vector3d(z / len) : Eigen::Vector3d::UnitZ();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix();
  X.translation() = c.a;
  return X;
}

double Halton(int index, int base) {
  double f = 1, r = 0;
  for (int i = index; i > 0; i /= base) {
    f /= base;
    r += f * (i % base);
  }
  return r;
}

}  // namespace

bool Capsule::Contains(const Eigen::Vector3d& p) const { return (p - ClosestOnSegment(a, b, p)).norm() <= radius; }

geometry::TriangleMesh CapsuleMesh(const Capsule& c, int segments) {
  segments = std::max(segments, 6);
  const int rings = std::max(2, segments / 4);  // Latitude rings per hemisphere (poles apart).
  const double length = (c.b - c.a).norm();
  const Eigen::Isometry3d X = AxisFrame(c);
  geometry::TriangleMesh m;
  // Rings from the bottom pole's neighbour to the top pole's: bottom hemisphere, then top.
  std::vector<std::pair<double, double>> latitudes;  // (z of the ring centre, ring radius)
  for (int i = 1; i <= rings; ++i) {
    const double phi = -M_PI / 2 + M_PI / 2 * i / rings;
    latitudes.emplace_back(c.radius * std::sin(phi), c.radius * std::cos(phi));
  }
  for (int i = 0; i < rings; ++i) {
    const double phi = M_PI / 2 * i / rings;
    latitudes.emplace_back(length + c.radius * std::sin(phi), c.radius * std::cos(phi));
  }
  m.vertices.push_back(X * Eigen::Vector3d(0, 0, -c.radius));  // Bottom pole.
  for (const auto& [z, r] : latitudes) {
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      m.vertices.push_back(X * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z));
    }
  }
  m.vertices.push_back(X * Eigen::Vector3d(0, 0, length + c.radius));  // Top pole.
  const int top = static_cast<int>(m.vertices.size()) - 1;
  const int ring_count = static_cast<int>(latitudes.size());
  auto at = [&](int ring, int s) { return 1 + ring * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) {
    m.triangles.emplace_back(0, at(0, s + 1), at(0, s));
    m.triangles.emplace_back(top, at(ring_count - 1, s), at(ring_count - 1, s + 1));
  }
  for (int r = 0; r + 1 < ring_count; ++r) {
    for (int s = 0; s < segments; ++s) {
      m.triangles.emplace_back(at(r, s), at(r, s + 1), at(r + 1, s + 1));
      m.triangles.emplace_back(at(r, s), at(r + 1, s + 1), at(r + 1, s));
    }
  }
  // Outward winding, whichever way the rings went.
  for (Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3d& p0 = m.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d& p1 = m.vertices[static_cast<std::size_t>(t[1])];
    const Eigen::Vector3d& p2 = m.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3d centroid = (p0 + p1 + p2) / 3;
    if ((p1 - p0).cross(p2 - p0).dot(centroid - ClosestOnSegment(c.a, c.b, centroid)) < 0) std::swap(t[1], t[2]);
  }
  return m;
}

WalkingPerson::WalkingPerson(std::vector<Eigen::Vector2d> path_xy, double speed_mps, double height_m)
    : path_(std::move(path_xy)), speed_(speed_mps), height_(height_m) {
  if (path_.size() < 2) throw geometry::GeometryError("", "a walking path needs at least two waypoints");
  if (!(std::isfinite(speed_) && speed_ > 0)) throw geometry::GeometryError("", "walking speed must be positive");
  if (!(std::isfinite(height_) && height_ > 0.5 && height_ < 2.5)) {
    throw geometry::GeometryError("", "a person's height must be in (0.5, 2.5) m");
  }
  cumulative_.push_back(0);
  for (std::size_t i = 0; i < path_.size(); ++i) {
    if (!path_[i].allFinite()) throw geometry::GeometryError("", "waypoint " + std::to_string(i) + " is not finite");
    if (i > 0) cumulative_.push_back(cumulative_.back() + (path_[i] - path_[i - 1]).norm());
  }
  length_ = cumulative_.back();
  if (length_ <= 0) throw geometry::GeometryError("", "the walking path has zero length");
}

std::vector<Capsule> WalkingPerson::BodyAt(double t_s) const {
  const double s = std::clamp(t_s, 0.0, duration()) * speed_;
  std::size_t seg = 0;
  while (seg + 2 < path_.size() && cumulative_[seg + 1] < s) ++seg;
  const Eigen::Vector2d dir2 = (path_[seg + 1] - path_[seg]).normalized();
  const double along = std::min(s - cumulative_[seg], (path_[seg + 1] - path_[seg]).norm());
  const Eigen::Vector2d at = path_[seg] + along * dir2;
  const double heading = std::atan2(dir2.y(), dir2.x());
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();  // Body frame: x forward, z up.
  X_WP.translation() = Eigen::Vector3d(at.x(), at.y(), 0);
  X_WP.linear() = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();

  const double H = height_;
  const double phase = 2 * M_PI * s / 1.4;  // One stride (two steps) every 1.4 m.
  std::vector<Capsule> body;
  auto add = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
    body.push_back({X_WP * a, X_WP * b, r});
  };
  // Sagittal swing: a limb hanging down, turned forward by `angle` about the body's y.
  auto down = [](double angle) { return Eigen::Vector3d(std::sin(angle), 0, -std::cos(angle)); };

  add({0, 0, 0.93 * H}, {0, 0, 0.93 * H + 0.01}, 0.055 * H);  // Head.
  add({0, 0, 0.58 * H}, {0, 0, 0.77 * H}, 0.08 * H);           // Torso.
  for (int side : {1, -1}) {
    const double swing = side * 0.45 * std::sin(phase);           // Legs.
    const double knee = 0.35 * std::max(0.0, std::sin(phase + side * M_PI / 2));
    const Eigen::Vector3d hip(0, side * 0.05 * H, 0.53 * H);
    const Eigen::Vector3d knee_at = hip + 0.245 * H * down(swing);
    const Eigen::Vector3d ankle = knee_at + 0.235 * H * down(swing - knee);
    add(hip, knee_at, 0.035 * H);
    add(knee_at, ankle, 0.028 * H);
    const double arm = -side * 0.35 * std::sin(phase);          // Arms swing against the legs.
    const Eigen::Vector3d shoulder(0, side * 0.115 * H, 0.80 * H);
    const Eigen::Vector3d elbow = shoulder + 0.17 * H * down(arm);
    const Eigen::Vector3d wrist = elbow + 0.16 * H * down(arm + 0.3);
    add(shoulder, elbow, 0.026 * H);
    add(elbow, wrist, 0.022 * H);
  }
  return body;
}

std::vector<SceneObject> BodyObjects(const std::vector<Capsule>& body, std::int32_t label) {
  std::vector<SceneObject> out;
  for (const Capsule& c : body) {
    SceneObject o;
    o.mesh = std::make_shared<geometry::TriangleMesh>(CapsuleMesh(c));
    o.label = label;
    out.push_back(std::move(o));
  }
  return out;
}

double VolumeFractionInside(const std::vector<Capsule>& body, const Eigen::AlignedBox3d& box, int samples) {
  double total = 0, inside = 0;
  for (const Capsule& c : body) {
    const double length = (c.b - c.a).norm();
    const double volume = M_PI * c.radius * c.radius * length + 4.0 / 3.0 * M_PI * std::pow(c.radius, 3);
    const Eigen::Isometry3d X = AxisFrame(c);
    int in_capsule = 0, in_box = 0;
    // Halton points in the capsule's bounding box (its own frame), kept when inside it.
    for (int i = 1; in_capsule < samples && i < 4 * samples; ++i) {
      const Eigen::Vector3d local((2 * Halton(i, 2) - 1) * c.radius, (2 * Halton(i, 3) - 1) * c.radius,
                                  -c.radius + Halton(i, 5) * (length + 2 * c.radius));
      const Eigen::Vector3d p = X * local;
      if (!c.Contains(p)) continue;
      ++in_capsule;
      in_box += box.contains(p);
    }
    total += volume;
    if (in_capsule > 0) inside += volume * in_box / in_capsule;
  }
  return total > 0 ? inside / total : 0;
}

}  // namespace binpick::datasets
