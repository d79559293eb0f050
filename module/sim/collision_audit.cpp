#include "binpick/module/sim/collision_audit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

#include "binpick/datasets/scenes.h"
#include "binpick/geometry/mesh.h"

namespace binpick::sim {

namespace {

using V = Eigen::Vector3d;
using Tri = std::array<V, 3>;

// Separating-axis test of two triangles: their normals, the nine edge cross products and the
// six in-plane edge normals (for coplanar pairs). Touching counts as crossing.
bool TrianglesCross(const Tri& a, const Tri& b) {
  const auto separated = [&](const V& axis) {
    const double n2 = axis.squaredNorm();
    if (n2 < 1e-24) return false;
    double a0 = std::numeric_limits<double>::infinity(), a1 = -a0, b0 = a0, b1 = -a0;
    for (const V& p : a) {
      const double d = axis.dot(p);
      a0 = std::min(a0, d);
      a1 = std::max(a1, d);
    }
    for (const V& p : b) {
      const double d = axis.dot(p);
      b0 = std::min(b0, d);
      b1 = std::max(b1, d);
    }
    const double eps = 1e-12 * std::sqrt(n2);
    return a1 < b0 - eps || b1 < a0 - eps;
  };
  const V ea[3] = {a[1] - a[0], a[2] - a[1], a[0] - a[2]};
  const V eb[3] = {b[1] - b[0], b[2] - b[1], b[0] - b[2]};
  const V na = ea[0].cross(ea[1]), nb = eb[0].cross(eb[1]);
  if (separated(na) || separated(nb)) return false;
  for (const V& x : ea) {
    for (const V& y : eb) {
      if (separated(x.cross(y))) return false;
    }
  }
  for (const V& x : ea) {
    if (separated(na.cross(x))) return false;
  }
  for (const V& y : eb) {
    if (separated(nb.cross(y))) return false;
  }
  return true;
}

// Closest points of segments p0-p1 and q0-q1: the squared distance (Ericson, 5.1.9).
double SegmentSegment2(const V& p0, const V& p1, const V& q0, const V& q1) {
  const V d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= 1e-18 && e <= 1e-18) return r.squaredNorm();
  if (a <= 1e-18) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-18) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).squaredNorm();
}

// Squared distance of a point to a triangle (Ericson, 5.1.5).
double PointTriangle2(const V& p, const Tri& t) {
  const V ab = t[1] - t[0], ac = t[2] - t[0], ap = p - t[0];
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const V bp = p - t[1];
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (t[0] + d1 / (d1 - d3) * ab)).squaredNorm();
  const V cp = p - t[2];
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (t[0] + d2 / (d2 - d6) * ac)).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (t[1] + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (t[2] - t[1]))).squaredNorm();
  }
  const double denom = 1 / (va + vb + vc);
  return (p - (t[0] + ab * (vb * denom) + ac * (vc * denom))).squaredNorm();
}

// Whether segment p0-p1 pierces the triangle.
bool SegmentPierces(const V& p0, const V& p1, const Tri& t) {
  const V n = (t[1] - t[0]).cross(t[2] - t[0]);
  const double d0 = n.dot(p0 - t[0]), d1 = n.dot(p1 - t[0]);
  if ((d0 > 0 && d1 > 0) || (d0 < 0 && d1 < 0) || d0 == d1) return false;
  const V x = p0 + (d0 / (d0 - d1)) * (p1 - p0);
  for (int i = 0; i < 3; ++i) {
    if (n.dot((t[(i + 1) % 3] - t[i]).cross(x - t[i])) < 0) return false;
  }
  return true;
}

double SegmentTriangle2(const V& p0, const V& p1, const Tri& t) {
  if (SegmentPierces(p0, p1, t)) return 0;
  double d = std::min(PointTriangle2(p0, t), PointTriangle2(p1, t));
  for (int i = 0; i < 3; ++i) d = std::min(d, SegmentSegment2(p0, p1, t[i], t[(i + 1) % 3]));
  return d;
}

// The box of `b` (in B's frame) in A's frame, through X_AB.
Eigen::AlignedBox3d Moved(const Eigen::AlignedBox3d& b, const Eigen::Isometry3d& X_AB) {
  const V c = X_AB * b.center();
  const V h = X_AB.linear().cwiseAbs() * (0.5 * b.sizes());
  return {c - h, c + h};
}

// Whether the segment comes within r of the box.
bool SegmentNearBox(const V& p0, const V& p1, const Eigen::AlignedBox3d& box, double r) {
  const V lo = box.min().array() - r, hi = box.max().array() + r;
  const V d = p1 - p0;
  double t0 = 0, t1 = 1;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (p0[a] < lo[a] || p0[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - p0[a]) / d[a], tb = (hi[a] - p0[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

MeshTree::MeshTree(const geometry::TriangleMesh& mesh) : v_(mesh.vertices) {
  for (const auto& t : mesh.triangles) t_.emplace_back(static_cast<int>(t[0]), static_cast<int>(t[1]), static_cast<int>(t[2]));
  if (!t_.empty()) Build(0, static_cast<int>(t_.size()));
}

int MeshTree::Build(int first, int count) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  Eigen::AlignedBox3d box;
  for (int i = first; i < first + count; ++i) {
    for (int k = 0; k < 3; ++k) box.extend(v_[static_cast<std::size_t>(t_[static_cast<std::size_t>(i)][k])]);
  }
  nodes_[static_cast<std::size_t>(index)].box = box;
  if (count <= 4) {
    nodes_[static_cast<std::size_t>(index)].first = first;
    nodes_[static_cast<std::size_t>(index)].count = count;
    return index;
  }
  int axis = 0;
  box.sizes().maxCoeff(&axis);
  const auto centroid = [&](const Eigen::Vector3i& t) {
    return v_[static_cast<std::size_t>(t[0])][axis] + v_[static_cast<std::size_t>(t[1])][axis] + v_[static_cast<std::size_t>(t[2])][axis];
  };
  const int half = count / 2;
  std::nth_element(t_.begin() + first, t_.begin() + first + half, t_.begin() + first + count,
                   [&](const Eigen::Vector3i& a, const Eigen::Vector3i& b) { return centroid(a) < centroid(b); });
  const int left = Build(first, half);
  const int right = Build(first + half, count - half);
  nodes_[static_cast<std::size_t>(index)].left = left;
  nodes_[static_cast<std::size_t>(index)].right = right;
  return index;
}

Eigen::AlignedBox3d MeshTree::WorldBox(const Eigen::Isometry3d& X_WM) const {
  if (nodes_.empty()) return {};
  return Moved(nodes_.front().box, X_WM);
}

bool MeshTree::Intersect(const MeshTree& a, const Eigen::Isometry3d& X_WA, const MeshTree& b, const Eigen::Isometry3d& X_WB) {
  if (a.nodes_.empty() || b.nodes_.empty()) return false;
  const Eigen::Isometry3d X_AB = X_WA.inverse() * X_WB;
  std::vector<std::pair<int, int>> stack = {{0, 0}};
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    const Node& na = a.nodes_[static_cast<std::size_t>(i)];
    const Node& nb = b.nodes_[static_cast<std::size_t>(j)];
    if (!na.box.intersects(Moved(nb.box, X_AB))) continue;
    const bool leaf_a = na.left < 0, leaf_b = nb.left < 0;
    if (leaf_a && leaf_b) {
      for (int p = na.first; p < na.first + na.count; ++p) {
        const auto& ta = a.t_[static_cast<std::size_t>(p)];
        const Tri A{a.v_[static_cast<std::size_t>(ta[0])], a.v_[static_cast<std::size_t>(ta[1])], a.v_[static_cast<std::size_t>(ta[2])]};
        for (int q = nb.first; q < nb.first + nb.count; ++q) {
          const auto& tb = b.t_[static_cast<std::size_t>(q)];
          const Tri B{X_AB * b.v_[static_cast<std::size_t>(tb[0])], X_AB * b.v_[static_cast<std::size_t>(tb[1])],
                      X_AB * b.v_[static_cast<std::size_t>(tb[2])]};
          if (TrianglesCross(A, B)) return true;
        }
      }
      continue;
    }
    // Descend the larger (or the inner) node.
    if (leaf_b || (!leaf_a && na.box.sizes().maxCoeff() >= nb.box.sizes().maxCoeff())) {
      stack.emplace_back(na.left, j);
      stack.emplace_back(na.right, j);
    } else {
      stack.emplace_back(i, nb.left);
      stack.emplace_back(i, nb.right);
    }
  }
  return false;
}

bool MeshTree::TouchesCapsule(const Eigen::Isometry3d& X_WM, const datasets::Capsule& capsule) const {
  if (nodes_.empty()) return false;
  const Eigen::Isometry3d X_MW = X_WM.inverse();
  const V p0 = X_MW * capsule.a, p1 = X_MW * capsule.b;
  const double r = capsule.radius;
  std::vector<int> stack = {0};
  while (!stack.empty()) {
    const Node& n = nodes_[static_cast<std::size_t>(stack.back())];
    stack.pop_back();
    if (!SegmentNearBox(p0, p1, n.box, r)) continue;
    if (n.left >= 0) {
      stack.push_back(n.left);
      stack.push_back(n.right);
      continue;
    }
    for (int p = n.first; p < n.first + n.count; ++p) {
      const auto& t = t_[static_cast<std::size_t>(p)];
      const Tri T{v_[static_cast<std::size_t>(t[0])], v_[static_cast<std::size_t>(t[1])], v_[static_cast<std::size_t>(t[2])]};
      if (SegmentTriangle2(p0, p1, T) <= r * r) return true;
    }
  }
  return false;
}

// ---------------------------------------------------------------------------------------------

CollisionAudit::CollisionAudit(const planning::RobotModel& model, const planning::KinematicChain& chain,
                               const Eigen::Isometry3d& X_WB, const grasp::Gripper& gripper)
    : chain_(chain), X_WB_(X_WB), gripper_(gripper) {
  const auto& names = chain.link_names();
  std::map<std::string, std::shared_ptr<const MeshTree>> meshes;
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (const planning::CollisionShape& s : model.link(names[i]).collision) {
      std::shared_ptr<const MeshTree> tree;
      Eigen::Isometry3d X_LG = s.X_LG;
      if (s.kind == planning::CollisionShape::Kind::kMesh) {
        geometry::TriangleMesh m = geometry::LoadMesh(s.mesh_path, geometry::LengthUnit::kMetre);
        for (auto& v : m.vertices) v = v.cwiseProduct(s.mesh_scale);
        tree = std::make_shared<MeshTree>(m);
      } else if (s.kind == planning::CollisionShape::Kind::kBox) {
        tree = std::make_shared<MeshTree>(datasets::BoxMesh(s.size));
      } else if (s.kind == planning::CollisionShape::Kind::kSphere) {
        tree = std::make_shared<MeshTree>(datasets::BoxMesh(Eigen::Vector3d::Constant(2 * s.size.x())));
      } else {
        tree = std::make_shared<MeshTree>(datasets::BoxMesh(Eigen::Vector3d(2 * s.size.x(), 2 * s.size.x(), s.size.y())));
      }
      links_.push_back({names[i], tree, i, X_LG});
    }
  }
  // The gripper's boxes move with the opening but keep their sizes: one tree each.
  std::vector<grasp::GripperBox> boxes;
  if (gripper_.kind == grasp::GripperKind::kParallel) {
    boxes = grasp::OpenGripperBoxes(gripper_.parallel, Eigen::Isometry3d::Identity(), gripper_.parallel.stroke_m);
  } else {
    boxes = {grasp::SuctionCupBox(gripper_.suction, Eigen::Isometry3d::Identity()),
             grasp::SuctionBodyBox(gripper_.suction, Eigen::Isometry3d::Identity())};
  }
  for (const auto& b : boxes) gripper_trees_.push_back(std::make_shared<MeshTree>(datasets::BoxMesh(b.size)));
}

void CollisionAudit::SetWorld(std::vector<AuditObject> objects) {
  objects_ = std::move(objects);
  object_boxes_.clear();
  for (const auto& o : objects_) object_boxes_.push_back(o.tree->WorldBox(o.X_WO));
}

void CollisionAudit::SetPerson(std::vector<datasets::Capsule> body) { person_ = std::move(body); }

void CollisionAudit::SetHeld(std::shared_ptr<const MeshTree> part, const Eigen::Isometry3d& X_TO, std::set<std::string> grazed_ok) {
  held_ = std::move(part);
  X_TO_ = X_TO;
  grazed_ok_ = std::move(grazed_ok);
}

Eigen::Isometry3d CollisionAudit::Flange(const Eigen::VectorXd& q) const { return X_WB_ * chain_.Forward(q); }

Eigen::Isometry3d CollisionAudit::Tcp(const Eigen::VectorXd& q) const {
  return Flange(q) * (gripper_.kind == grasp::GripperKind::kParallel ? gripper_.parallel.X_FG : gripper_.suction.X_FG);
}

std::set<std::string> CollisionAudit::Crossing(const MeshTree& part, const Eigen::Isometry3d& X_WO) const {
  std::set<std::string> out;
  const Eigen::AlignedBox3d box = part.WorldBox(X_WO);
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    if (box.intersects(object_boxes_[i]) && MeshTree::Intersect(part, X_WO, *objects_[i].tree, objects_[i].X_WO)) out.insert(objects_[i].name);
  }
  return out;
}

std::optional<CollisionAudit::Finding> CollisionAudit::Check(const Eigen::VectorXd& q) const {
  struct Moving {
    std::string name;
    const MeshTree* tree;
    Eigen::Isometry3d X;
    bool held;
  };
  std::vector<Moving> moving;
  const std::vector<Eigen::Isometry3d> poses = chain_.LinkPoses(q);
  for (const Body& b : links_) moving.push_back({b.name, b.tree.get(), X_WB_ * poses[b.link] * b.X_LG, false});
  const Eigen::Isometry3d X_WG = Tcp(q);
  std::vector<grasp::GripperBox> boxes;
  if (gripper_.kind == grasp::GripperKind::kParallel) {
    boxes = grasp::OpenGripperBoxes(gripper_.parallel, X_WG * Eigen::Translation3d(shift_m_, 0, 0),
                                    std::max(opening_m_, gripper_.parallel.min_opening_m));
    // The palm does not move with the fingers.
    boxes[2] = grasp::OpenGripperBoxes(gripper_.parallel, X_WG, gripper_.parallel.stroke_m)[2];
  } else {
    boxes = {grasp::SuctionCupBox(gripper_.suction, X_WG), grasp::SuctionBodyBox(gripper_.suction, X_WG)};
  }
  static const char* kNames[] = {"finger_left", "finger_right", "gripper_palm"};
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    moving.push_back({gripper_.kind == grasp::GripperKind::kParallel ? kNames[std::min<std::size_t>(i, 2)] : (i == 0 ? "suction_cup" : "suction_body"),
                      gripper_trees_[i].get(), boxes[i].X_AB, false});
  }
  if (held_) moving.push_back({"held_part", held_.get(), Flange(q) * X_TO_, true});
  std::optional<Finding> graze;  // Reported only when nothing else touches.
  for (const Moving& m : moving) {
    const Eigen::AlignedBox3d box = m.tree->WorldBox(m.X);
    for (std::size_t i = 0; i < objects_.size(); ++i) {
      const AuditObject& o = objects_[i];
      if (!links_.empty() && m.name == links_.front().name && o.name == "table") continue;  // The arm stands on the table.
      if (!box.intersects(object_boxes_[i])) continue;
      if (m.held && grazed_ok_.count(o.name) > 0) {
        if (!graze && MeshTree::Intersect(*m.tree, m.X, *o.tree, o.X_WO)) graze = Finding{m.name, o.name, true};
        continue;
      }
      if (MeshTree::Intersect(*m.tree, m.X, *o.tree, o.X_WO)) return Finding{m.name, o.name, false};
    }
    for (const auto& c : person_) {
      Eigen::AlignedBox3d cb(c.a.cwiseMin(c.b), c.a.cwiseMax(c.b));
      cb.min().array() -= c.radius;
      cb.max().array() += c.radius;
      if (box.intersects(cb) && m.tree->TouchesCapsule(m.X, c)) return Finding{m.name, "person", false};
    }
  }
  return graze;
}

}  // namespace binpick::sim
