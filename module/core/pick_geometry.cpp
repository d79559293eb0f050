#include "binpick/module/core/pick_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <tuple>

#include "binpick/module/spec/crs.h"
#include "binpick/planning/cell.h"
#include "binpick/planning/joint_planner.h"

namespace binpick::module {

namespace {

// The box's outside grown by `margin`, and upward by 15 cm more: what stands in it may reach
// above its rim.
Eigen::AlignedBox3d OuterBox(const planning::OpenBox& box, double margin) {
  const Eigen::Vector3d half(box.outer_size_m.x() / 2, box.outer_size_m.y() / 2, 0);
  Eigen::AlignedBox3d out(box.center - half, box.center + half + Eigen::Vector3d(0, 0, box.outer_size_m.z()));
  out.min().array() -= margin;
  out.max().array() += margin;
  out.max().z() += 0.15;
  return out;
}

// Where a container's contents are: inside its walls by `inset` (a measured wall is the wall),
// from `inset` above its floor up to `top`.
Eigen::AlignedBox3d Inside(const planning::OpenBox& box, double inset, double top) {
  const Eigen::Vector3d half(box.outer_size_m.x() / 2 - box.wall_m - inset, box.outer_size_m.y() / 2 - box.wall_m - inset, 0);
  Eigen::AlignedBox3d out(box.center - half, box.center + half);
  out.min().z() = box.center.z() + box.floor_m + inset;
  out.max().z() = top;
  return out;
}

// A work zone inside the container's outer box (outside it obstacles are what they are),
// reaching from below its floor to the top of what may stand in it.
Eigen::AlignedBox3d ContainerColumn(Eigen::AlignedBox3d zone, const planning::OpenBox& box, double margin) {
  const Eigen::AlignedBox3d outer = OuterBox(box, margin);
  zone.min().z() = outer.min().z();
  zone.max().z() = outer.max().z();
  return zone.intersection(outer);
}

}  // namespace

std::vector<std::pair<Eigen::Vector3d, double>> ObstacleVoxels(const spec::WsRecognitionResult& result,
                                                               const ModuleCell& cell, double margin_m, double voxel_m,
                                                               const std::vector<Eigen::AlignedBox3d>& work_zones) {
  const planning::PlanningCell& pc = cell.cell;
  const Eigen::AlignedBox3d bin = OuterBox(pc.bin, margin_m), tray = OuterBox(pc.tray, margin_m);
  const Eigen::AlignedBox3d bin_inside = Inside(pc.bin, voxel_m, bin.max().z());
  const Eigen::AlignedBox3d tray_inside = Inside(pc.tray, voxel_m, tray.max().z());
  const double table_top = pc.table.center.z() + pc.table.size.z() / 2;
  const Eigen::Vector2d table_lo = pc.table.center.head<2>() - pc.table.size.head<2>() / 2;
  const Eigen::Vector2d table_hi = pc.table.center.head<2>() + pc.table.size.head<2>() / 2;
  const auto in_zone = [&](const Eigen::Vector3d& x) {
    return std::any_of(work_zones.begin(), work_zones.end(), [&](const Eigen::AlignedBox3d& z) { return z.contains(x); });
  };
  std::set<std::tuple<long, long, long>> seen;
  std::vector<std::pair<Eigen::Vector3d, double>> out;
  const auto add = [&](const Eigen::Vector3d& x) {
    if (in_zone(x)) return;
    const auto key = std::make_tuple(static_cast<long>(std::floor(x.x() / voxel_m)), static_cast<long>(std::floor(x.y() / voxel_m)),
                                     static_cast<long>(std::floor(x.z() / voxel_m)));
    if (seen.insert(key).second) {
      out.emplace_back((Eigen::Vector3d(std::get<0>(key), std::get<1>(key), std::get<2>(key)) + Eigen::Vector3d::Constant(0.5)) * voxel_m,
                       voxel_m);
    }
  };
  for (const auto& info : result.obstacles) {
    const auto* point = std::get_if<spec::PointInfo>(&info);
    if (point == nullptr) continue;
    const Eigen::Vector3d p = cell.X_W_ws_sensor * spec::ToVector3(point->position);
    if (!p.allFinite() || in_zone(p)) continue;
    // In a container: its contents are obstacles (the parts around the one being picked, those
    // already set down), its own walls and floor are not (the cell model has them exactly).
    const bool in_bin = bin.contains(p), in_tray = tray.contains(p);
    if (in_bin || in_tray) {
      if ((in_bin && bin_inside.contains(p)) || (in_tray && tray_inside.contains(p))) add(p);
      continue;
    }
    const bool over_table = (p.head<2>().array() >= table_lo.array()).all() && (p.head<2>().array() <= table_hi.array()).all();
    if (over_table && p.z() < table_top + margin_m) continue;
    // What lies behind a measured surface, seen from the sensor, is unknown: it counts as
    // occupied along the ray, down to the table top (a pillar seen from above is all pillar).
    const Eigen::Vector3d ray = (p - cell.X_W_ws_sensor.translation()).normalized();
    for (Eigen::Vector3d x = p;; x += voxel_m * ray) {
      add(x);
      const bool on_table = (x.head<2>().array() >= table_lo.array()).all() && (x.head<2>().array() <= table_hi.array()).all();
      if (!over_table || !on_table || ray.z() >= 0 || x.z() < table_top + voxel_m || bin.contains(x) || tray.contains(x)) break;
    }
  }
  return out;
}

Eigen::AlignedBox3d GraspZone(const planning::PlanningCell& cell, const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO,
                              const Eigen::Isometry3d& X_OG, double opening_m, double approach_m, double margin_m) {
  Eigen::AlignedBox3d zone;
  for (const auto& v : mesh.vertices) zone.extend(X_WO * v);
  const Eigen::Isometry3d X_WT = X_WO * X_OG * TcpOffset(cell.gripper).inverse();
  const std::vector<planning::ToolBox> tool =
      planning::GripperTool(cell.gripper, cell.gripper.kind == grasp::GripperKind::kParallel ? opening_m : 0.0);
  for (const Eigen::Isometry3d& X : {X_WT, planning::AlongToolZ(X_WT, -approach_m)}) {
    for (const auto& b : tool) {
      for (int i = 0; i < 8; ++i) {
        zone.extend(X * b.X_TB * (0.5 * Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1).cwiseProduct(b.size)));
      }
    }
  }
  zone.min().array() -= margin_m;
  zone.max().array() += margin_m;
  return ContainerColumn(zone, cell.bin, margin_m);
}

Eigen::AlignedBox3d PlaceZone(const planning::PlanningCell& cell, const Eigen::AlignedBox3d& place_box, double margin_m) {
  Eigen::AlignedBox3d zone = place_box;
  zone.min().array() -= margin_m;
  zone.max().array() += margin_m;
  Eigen::AlignedBox3d column = ContainerColumn(zone, cell.tray, margin_m);
  column.max().z() = std::min(column.max().z(), zone.max().z());
  return column;
}

Eigen::AlignedBox3d CandidateBoxWorld(const spec::DischargeCandidate& candidate, const Eigen::Isometry3d& X_WS) {
  const Eigen::Vector3d a = spec::ToVector3(candidate.area.start), b = spec::ToVector3(candidate.area.end);
  Eigen::AlignedBox3d out;
  for (int i = 0; i < 8; ++i) {
    out.extend(X_WS * Eigen::Vector3d(i & 1 ? a.x() : b.x(), i & 2 ? a.y() : b.y(), i & 4 ? a.z() : b.z()));
  }
  return out;
}

Eigen::Isometry3d TcpOffset(const grasp::Gripper& gripper) {
  return gripper.kind == grasp::GripperKind::kParallel ? gripper.parallel.X_FG : gripper.suction.X_FG;
}

double OpeningFor(const ModuleWorkType& type, const Eigen::Isometry3d& X_OG, const grasp::Gripper& gripper) {
  if (gripper.kind != grasp::GripperKind::kParallel) return 0;
  double best = std::numeric_limits<double>::infinity(), opening = gripper.parallel.stroke_m;
  for (const auto& [X, o] : type.grasp_openings) {
    // The closing line decides the opening, not the roll about it (work detection may turn a
    // grasp about its closing line to come straight through the bin's opening).
    const double along = std::min(1.0, std::abs(X.linear().col(0).dot(X_OG.linear().col(0))));
    const double d = (X.translation() - X_OG.translation()).norm() + 0.05 * std::acos(along);  // 5 cm per rad.
    if (d < best) {
      best = d;
      opening = o > 0 ? o : gripper.parallel.stroke_m;
    }
  }
  return std::clamp(opening, gripper.parallel.min_opening_m, gripper.parallel.stroke_m);
}

double TcpPeakSpeed(const planning::KinematicChain& chain, const Eigen::Isometry3d& X_WB, const Eigen::Isometry3d& X_FG,
                    const planning::Trajectory& trajectory) {
  const double dt = 0.005;
  double peak = 0;
  Eigen::Vector3d last = (X_WB * chain.Forward(trajectory.Position(0)) * X_FG).translation();
  for (double t = dt; t <= trajectory.duration() + dt; t += dt) {
    const Eigen::Vector3d p = (X_WB * chain.Forward(trajectory.Position(t)) * X_FG).translation();
    peak = std::max(peak, (p - last).norm() / dt);
    last = p;
  }
  return peak;
}

namespace {

// The flange pointing straight down, its x axis at `yaw` (world).
Eigen::Matrix3d ToolDown(double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();
}

}  // namespace

namespace {

// The held part's vertices and, for a parallel gripper, the corners of the fingers opened to
// `opening_m`, in the flange frame T at the grasp.
struct HeldShape {
  std::vector<Eigen::Vector3d> part_T, fingers_T;
  // The resting face set level at the place (its outward normal in the flange frame), if any.
  std::optional<Eigen::Vector3d> down_T;
  double tilt = 0;
  // The flange's orientation at the place for `yaw`: straight down, tilted so that the resting
  // face points straight down when there is one.
  [[nodiscard]] Eigen::Matrix3d PlaceRotation(double yaw) const {
    const Eigen::Matrix3d R = ToolDown(yaw);
    if (!down_T) return R;
    return Eigen::Quaterniond::FromTwoVectors(R * *down_T, -Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
  }
  // At the flange orientation R (world): the part's box, and the box of everything.
  std::pair<Eigen::AlignedBox3d, Eigen::AlignedBox3d> Boxes(const Eigen::Matrix3d& R) const {
    Eigen::AlignedBox3d part;
    for (const auto& v : part_T) part.extend(R * v);
    Eigen::AlignedBox3d all = part;
    for (const auto& v : fingers_T) all.extend(R * v);
    return {part, all};
  }
};

HeldShape HeldShapeOf(const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_TO, const grasp::Gripper& gripper,
                      double opening_m, const std::vector<geometry::RestingFace>& resting, double max_tilt_rad) {
  HeldShape h;
  h.part_T.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) h.part_T.push_back(X_TO * v);
  // The flange's z points straight down at the place: the face whose normal is nearest to it.
  for (const geometry::RestingFace& f : resting) {
    const Eigen::Vector3d n_T = X_TO.linear() * f.normal;
    const double tilt = std::acos(std::clamp(n_T.z(), -1.0, 1.0));
    if (tilt <= max_tilt_rad + 1e-12 && (!h.down_T || tilt < h.tilt)) {
      h.down_T = n_T;
      h.tilt = tilt;
    }
  }
  if (gripper.kind == grasp::GripperKind::kParallel) {
    const std::vector<grasp::GripperBox> boxes = grasp::OpenGripperBoxes(gripper.parallel, TcpOffset(gripper), opening_m);
    for (int f = 0; f < 2; ++f) {
      for (int i = 0; i < 8; ++i) {
        const Eigen::Vector3d corner = 0.5 * Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1).cwiseProduct(boxes[f].size);
        h.fingers_T.push_back(boxes[f].X_AB * corner);
      }
    }
  }
  return h;
}

}  // namespace

PlacedPart SmallestFootprint(const geometry::TriangleMesh& mesh, const Eigen::Isometry3d& X_WO,
                             const Eigen::Isometry3d& X_OG, const grasp::Gripper& gripper, double opening_m,
                             const std::vector<geometry::RestingFace>& resting, double max_tilt_rad) {
  const Eigen::Isometry3d X_WT = X_WO * X_OG * TcpOffset(gripper).inverse();
  const HeldShape held = HeldShapeOf(mesh, X_WT.inverse() * X_WO, gripper, opening_m, resting, max_tilt_rad);
  PlacedPart best;
  best.tilt_rad = held.tilt;
  double best_area = std::numeric_limits<double>::infinity();
  constexpr int kSteps = 45;  // 2 degree steps over a quarter turn.
  for (int k = 0; k < kSteps; ++k) {
    const double yaw = 0.5 * M_PI * k / kSteps;
    const auto [part, all] = held.Boxes(held.PlaceRotation(yaw));
    const double area = all.sizes().x() * all.sizes().y();
    if (area < best_area - 1e-12) {
      best_area = area;
      best.yaw = yaw;
      best.extent = Eigen::Vector3d(all.sizes().x(), all.sizes().y(), part.sizes().z());
    }
  }
  return best;
}

PickRequestOutcome PickRequestFor(const planning::PlanningCell& cell, const geometry::TriangleMesh& mesh,
                                  const Eigen::Isometry3d& X_WO, const Eigen::Isometry3d& X_OG, double opening_m,
                                  const Eigen::AlignedBox3d& place_box, double place_yaw, double drop_m,
                                  double pre_place_above_z, const Eigen::VectorXd& q_current,
                                  const planning::InverseKinematics& ik, planning::CollisionWorld& world,
                                  const std::vector<geometry::RestingFace>& resting, double max_tilt_rad) {
  PickRequestOutcome out;
  const Eigen::Isometry3d X_FG = TcpOffset(cell.gripper);
  const Eigen::Isometry3d X_BW = world.X_WB().inverse();
  // The grasp turned about the tool's axis to where the gripper looks the same (a half turn
  // for two fingers, quarter turns for a cup): the one the arm reaches from q_current with the
  // least travel of its farthest-moving joint (a motion's time goes with that travel).
  const auto travel = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).cwiseAbs().maxCoeff(); };
  const int turns = cell.gripper.kind == grasp::GripperKind::kParallel ? 2 : 4;
  Eigen::Isometry3d X_WG = X_WO * X_OG;  // TCP at the grasp.
  Eigen::VectorXd q_grasp = q_current;   // The nearest IK solution there (an estimate of where the arm picks).
  double best_travel = std::numeric_limits<double>::infinity();
  for (int turn = 0; turn < turns; ++turn) {
    const Eigen::Isometry3d X = X_WO * X_OG * Eigen::AngleAxisd(2 * M_PI * turn / turns, Eigen::Vector3d::UnitZ());
    const planning::IkResult s = ik.Solve(X_BW * X * X_FG.inverse(), &q_current);
    if (s.solutions.empty() || travel(s.solutions.front(), q_current) >= best_travel - 1e-9) continue;
    best_travel = travel(s.solutions.front(), q_current);
    X_WG = X;
    q_grasp = s.solutions.front();
  }
  const Eigen::Isometry3d X_WT = X_WG * X_FG.inverse();  // Flange at the grasp.
  const Eigen::Isometry3d X_TO = X_WT.inverse() * X_WO;
  planning::PickPlaceRequest r;
  r.q_current = q_current;
  r.X_WG = X_WT;
  r.part = std::make_pair(mesh, X_TO);
  r.tool = planning::GripperTool(cell.gripper, cell.gripper.kind == grasp::GripperKind::kParallel ? opening_m : 0.0);
  if (world.HasObject("tray_floor")) r.place_support = {"tray_floor"};
  for (const planning::CellBox& b : cell.AllBoxes()) {
    if (b.name.rfind("bin_wall", 0) == 0 && world.HasObject(b.name)) r.lift_keep_clear.push_back(b.name);
  }
  const double rim = cell.bin.center.z() + cell.bin.outer_size_m.z();
  const double down = std::max(0.2, -X_WG.linear().col(2).z());
  r.approach_m = std::clamp((rim + 0.03 - X_WG.translation().z()) / down, 0.05, 0.30);
  r.min_approach_m = 0.02;
  r.place_approach_m = std::max(0.05, pre_place_above_z - (place_box.min().z() + drop_m));
  r.place_direction_W = -Eigen::Vector3d::UnitZ();  // Straight down, however the tool is tilted.
  r.retreat_m = 0.08;
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& v : mesh.vertices) lowest = std::min(lowest, (X_WO * v).z());
  r.lift_m = std::max(0.05, rim + 0.08 - lowest);

  // The place: the tool as SmallestFootprint sets it at `place_yaw` or a quarter turn from it, of those whose
  // footprint fits the box and whose place and pre-place have collision-free IK the one the arm
  // reaches from the grasp with the least travel of its farthest-moving joint.
  std::array<double, 4> yaws{};
  for (int turn = 0; turn < 4; ++turn) yaws[turn] = place_yaw + turn * M_PI / 2;
  const HeldShape held = HeldShapeOf(mesh, X_TO, cell.gripper, opening_m, resting, max_tilt_rad);
  // The IK states are checked with the gripper open as it will be when it lets go.
  const std::vector<planning::ToolBox> tool = world.tool();
  if (r.tool) world.SetTool(*r.tool);
  struct RestoreTool {
    planning::CollisionWorld& world;
    const std::vector<planning::ToolBox>& tool;
    ~RestoreTool() { world.SetTool(tool); }
  } restore{world, tool};
  std::string why = "no quarter turn of the part fits the free place";
  double best_place = std::numeric_limits<double>::infinity();
  for (const double yaw : yaws) {
    const Eigen::Matrix3d R = held.PlaceRotation(yaw);
    const auto [part, all] = held.Boxes(R);
    if (all.sizes().x() > place_box.sizes().x() + 1e-6 || all.sizes().y() > place_box.sizes().y() + 1e-6) continue;
    Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
    X_WP.linear() = R;
    X_WP.translation() = Eigen::Vector3d(place_box.center().x() - all.center().x(), place_box.center().y() - all.center().y(),
                                         place_box.min().z() + drop_m - part.min().z());
    bool ok = true;
    double place_travel = 0;
    for (const Eigen::Isometry3d& X : {X_WP, planning::PrePlace(r, X_WP)}) {
      const planning::IkResult s = ik.Solve(X_BW * X, &q_grasp);
      const auto free = std::find_if(s.solutions.begin(), s.solutions.end(), [&](const Eigen::VectorXd& q) { return !world.InCollision(q); });
      ok = ok && free != s.solutions.end();
      if (ok) place_travel = std::max(place_travel, travel(*free, q_grasp));
    }
    if (!ok) {
      why = "no collision-free IK at the place";
      continue;
    }
    if (place_travel >= best_place - 1e-9) continue;
    best_place = place_travel;
    r.X_WP = X_WP;
    out.request = r;
  }
  if (!out.request) out.why = why;
  return out;
}

double HighestAround(const std::vector<std::pair<Eigen::Vector3d, double>>& voxels, const Eigen::AlignedBox3d& box,
                     double reach_m) {
  double top = -std::numeric_limits<double>::infinity();
  for (const auto& [c, edge] : voxels) {
    const bool over = c.x() >= box.min().x() - reach_m && c.x() <= box.max().x() + reach_m &&
                      c.y() >= box.min().y() - reach_m && c.y() <= box.max().y() + reach_m;
    if (over) top = std::max(top, c.z() + 0.5 * edge);
  }
  return top;
}

planning::PickPlacePlan RestOf(const planning::PickPlacePlan& plan, std::size_t k, double t, const Eigen::VectorXd& q_now) {
  planning::PickPlacePlan rest;
  rest.ok = true;
  for (std::size_t i = k; i < plan.segments.size(); ++i) {
    planning::PickPlaceSegment seg = plan.segments[i];
    if (i == k) {
      std::vector<Eigen::VectorXd> path{q_now};
      const auto& times = seg.trajectory.times();
      const auto& wps = seg.trajectory.waypoints();
      for (std::size_t j = 0; j < wps.size(); ++j) {
        if (times[j] > t) path.push_back(wps[j]);
      }
      seg.path = std::move(path);
    }
    rest.segments.push_back(std::move(seg));
  }
  return rest;
}

std::optional<planning::Trajectory> Detour(planning::CellWorld& world, const planning::PickPlaceRequest& request,
                                           const planning::PickPlaceSegment& segment, const Eigen::VectorXd& q_now,
                                           const planning::JointPlannerOptions& planner,
                                           const planning::TimingLimits& timing, const spec::StopCondition& stop) {
  planning::CollisionWorld& w = world.world;
  const std::vector<planning::ToolBox> tool = w.tool();
  if (request.tool) w.SetTool(*request.tool);
  w.SetAttachedPart(segment.holding ? request.part : std::nullopt, segment.part_padding_m);
  std::vector<std::pair<std::string, std::string>> added;
  for (const auto& [a, b] : segment.allowed) {
    if (!w.Allowed(a, b)) {
      w.Allow(a, b);
      added.emplace_back(a, b);
    }
  }
  std::optional<planning::Trajectory> out;
  const planning::JointPlanner jp(w, planner);
  const planning::JointPath p = jp.Plan(q_now, segment.path.back(), stop);
  if (p.status == planning::PlanStatus::kSuccess && planning::DenseCheck(w, p.waypoints, 0.001) >= 0) {
    out = planning::TimeParameterize(world.chain, p.waypoints, timing);
  }
  for (const auto& [a, b] : added) w.Forbid(a, b);
  w.SetAttachedPart(std::nullopt);
  w.SetTool(tool);
  return out;
}

}  // namespace binpick::module
