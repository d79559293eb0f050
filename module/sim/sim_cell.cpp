#include "binpick/module/sim/sim_cell.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "binpick/evaluation/grasp_evaluation.h"
#include "binpick/datasets/scenes.h"
#include "binpick/geometry/resting_faces.h"
#include "binpick/grasp/grasp_generation.h"
#include "binpick/module/sim/collision_audit.h"
#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/error.h"

namespace binpick::sim {

void SimOptions::Validate() const {
  if (parts < 0) throw spec::SpecError("parts", "must be >= 0, got " + std::to_string(parts));
  for (auto [v, name] : {std::pair{dt_s, "dt_s"}, {surroundings_hz, "surroundings_hz"}, {ws_hz, "ws_hz"}, {audit_step_m, "audit_step_m"}}) {
    if (!(std::isfinite(v) && v > 0)) throw spec::SpecError(name, "must be finite and > 0");
  }
  if (dt_s > 0.02) throw spec::SpecError("dt_s", "must be at most 0.02 s");
  if (!std::isfinite(floor_z_m)) throw spec::SpecError("floor_z_m", "must be finite");
}

std::string PartPlaceName(PartPlace place) {
  switch (place) {
    case PartPlace::kBin: return "bin";
    case PartPlace::kHeld: return "held";
    case PartPlace::kTray: return "tray";
    case PartPlace::kOutside: return "outside";
  }
  return "?";
}

namespace {

using datasets::SceneObject;


// A camera looking straight down from `p_W` (image x along world x, image y along world -y).
datasets::Camera LookingDown(datasets::Camera camera, const Eigen::Vector3d& p_W) {
  camera.X_WS = Eigen::Isometry3d::Identity();
  camera.X_WS.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  camera.X_WS.translation() = p_W;
  return camera;
}

Eigen::AlignedBox3d OpenBoxInner(const planning::OpenBox& b) { return b.Inner(); }

}  // namespace

struct SimCell::Impl {
  Impl(planning::PlanningCell c, geometry::TriangleMesh m, SimOptions o);

  planning::PlanningCell cell;
  std::shared_ptr<const geometry::TriangleMesh> part;
  SimOptions options;
  planning::RobotModel model;
  planning::KinematicChain chain;
  datasets::PartCollisionModel collision_model;
  std::vector<datasets::StaticBox> statics;
  std::vector<std::pair<std::string, SceneObject>> cell_objects;  // Name, box mesh at its pose.
  std::shared_ptr<const MeshTree> part_tree;
  std::map<std::string, std::shared_ptr<const MeshTree>> box_trees;
  CollisionAudit audit;

  mutable std::mutex mutex;  // parts, samples, ... against readers on other threads.
  std::vector<SimPart> parts;
  bool bin_dirty = false, audit_dirty = true;
  std::optional<std::size_t> held;
  Eigen::Isometry3d X_TO = Eigen::Isometry3d::Identity();
  int dropped = 0;
  double t = 0;

  // The robot.
  Eigen::VectorXd q;
  std::optional<planning::Trajectory> trajectory;
  double tau = 0, scale = 1, scale_target = 1, scale_rate = 10, user_scale = 1, stop_within = 0.2;
  bool stopped = false, following = true;
  // The gripper.
  double opening = 0;   // Commanded by the last Open.
  double fingers = 0;   // The fingers' separation once the last actuation is done.
  double grip_width = 0;  // Where the fingers stopped on the part held (parallel).
  double actuated_at = 0;  // When the last Open or Close is done.
  bool holding = false;
  double opened_at = 0;  // When the gripper last opened.
  // A suction cup's lip lies on the part it has just let go until the robot lifts it off: that
  // contact, up to the first audited step with no contact at all, is counted with the grazes.
  std::optional<std::string> released_under_cup;

  // Sensors.
  datasets::Camera bin_cam, tray_cam, ws_cam, area_cam;
  datasets::SensorArtefacts Artefacts(std::uint64_t n) const {
    return options.artefacts ? datasets::SensorArtefacts::Typical(options.seed * 1000003 + n) : datasets::SensorArtefacts{};
  }
  std::uint64_t frames = 0;
  std::unique_ptr<subsystems::IntrusionDetector> intrusion;
  std::unique_ptr<subsystems::WsRecognizer> ws;
  std::vector<datasets::SensorFrame> static_area_frames;
  std::size_t static_index = 0;
  double next_area = 0, next_ws = 0, surroundings_off = std::numeric_limits<double>::infinity();
  sensor::StampedDepthFrame last_bin;
  double bin_capture_ms = 0, tray_capture_ms = 0;  // The last captures' simulation (physics, rendering), wall.

  // Events.
  std::mutex events_mutex;  // At() may be called from any thread.
  std::function<void()> sync;
  std::multimap<double, std::function<void()>> events;
  struct Person {
    datasets::WalkingPerson walk;
    double start = 0;
  };
  std::vector<Person> people;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> obstacles;  // Centre, size.

  std::vector<SimSample> samples;
  std::vector<SimCollision> collisions;
  std::vector<SimPersonFrame> person_frames;
  std::vector<std::pair<spec::AreaCategory, Eigen::AlignedBox3d>> intrusion_areas;
  std::optional<std::pair<std::string, std::string>> touching;  // The contact going on.
  double wall_s = 0;
  std::chrono::steady_clock::time_point wall_start = std::chrono::steady_clock::now();

  Eigen::Isometry3d Flange(const Eigen::VectorXd& qq) const { return cell.X_WB * chain.Forward(qq); }
  Eigen::Isometry3d Tcp(const Eigen::VectorXd& qq) const {
    return Flange(qq) * (cell.gripper.kind == grasp::GripperKind::kParallel ? cell.gripper.parallel.X_FG : cell.gripper.suction.X_FG);
  }

  std::vector<datasets::Capsule> Body() const {
    std::vector<datasets::Capsule> body;
    for (const Person& p : people) {
      if (t < p.start || t > p.start + p.walk.duration() + 1e-9) continue;
      for (datasets::Capsule c : p.walk.BodyAt(t - p.start)) {
        c.a.z() += options.floor_z_m;
        c.b.z() += options.floor_z_m;
        body.push_back(c);
      }
    }
    return body;
  }

  std::vector<SceneObject> PartsAt(PartPlace place) const {
    std::vector<SceneObject> out;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (parts[i].place == place) out.push_back({part, parts[i].X_WO, static_cast<std::int32_t>(i)});
    }
    return out;
  }

  void Resettle(PartPlace place) {
    std::vector<std::size_t> index;
    std::vector<Eigen::Isometry3d> start;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (parts[i].place == place) {
        index.push_back(i);
        start.push_back(parts[i].X_WO);
      }
    }
    if (index.empty()) return;
    datasets::PileOptions po;
    po.max_sim_time_s = 3.0;
    const datasets::PileResult r = datasets::SettleParts(*part, collision_model, statics, start, po);
    for (std::size_t k = 0; k < index.size(); ++k) parts[index[k]].X_WO = r.X_WO[k];
    audit_dirty = true;
  }

  void UpdateAuditWorld() {
    if (!audit_dirty) return;
    std::vector<AuditObject> objects;
    for (const auto& [name, o] : cell_objects) objects.push_back({name, box_trees.at(name), o.X_WO});
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (parts[i].place == PartPlace::kHeld) continue;
      objects.push_back({"part_" + std::to_string(i), part_tree, parts[i].X_WO});
    }
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      objects.push_back({"obstacle_" + std::to_string(i), std::make_shared<MeshTree>(datasets::BoxMesh(obstacles[i].second)),
                         Eigen::Isometry3d(Eigen::Translation3d(obstacles[i].first))});
    }
    audit.SetWorld(std::move(objects));
    audit_dirty = false;
  }

  sensor::StampedDepthFrame Render(const datasets::Camera& cam, const std::vector<SceneObject>& scene) {
    const datasets::DepthSensor sensor(scene);
    datasets::SensorFrame frame;
    sensor.Render(cam, Artefacts(++frames), frame, {false, false});
    sensor::StampedDepthFrame out;
    out.depth = std::move(frame.depth);
    out.K = cam.K;
    out.X_WS = cam.X_WS;
    out.stamp = std::chrono::system_clock::now();
    if (options.artefacts) out.projector_S = cam.p_SProjector;
    return out;
  }

  std::vector<SceneObject> CellScene() const {
    std::vector<SceneObject> scene;
    for (const auto& [name, o] : cell_objects) scene.push_back(o);
    return scene;
  }

  sensor::StampedDepthFrame CaptureBin() {
    const auto w0 = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex);
    if (bin_dirty) {
      Resettle(PartPlace::kBin);
      bin_dirty = false;
    }
    std::vector<SceneObject> scene = CellScene();
    for (auto& o : PartsAt(PartPlace::kBin)) scene.push_back(o);
    last_bin = Render(bin_cam, scene);
    bin_capture_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    return last_bin;
  }

  sensor::StampedDepthFrame CaptureTray() {
    const auto w0 = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex);
    SettleReleased();
    std::vector<SceneObject> scene = CellScene();
    for (auto& o : PartsAt(PartPlace::kTray)) scene.push_back(o);
    for (auto& o : PartsAt(PartPlace::kOutside)) scene.push_back(o);
    for (const auto& [c, s] : obstacles) scene.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh(s)), Eigen::Isometry3d(Eigen::Translation3d(c)), -5});
    sensor::StampedDepthFrame frame = Render(tray_cam, scene);
    tray_capture_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    return frame;
  }

  std::vector<SceneObject> AreaScene() const {
    std::vector<SceneObject> scene = CellScene();
    const Eigen::Vector3d floor_size(8, 8, 0.02);
    scene.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh(floor_size)),
                     Eigen::Isometry3d(Eigen::Translation3d(1.0, -0.2, options.floor_z_m - 0.01)), -3});
    return scene;
  }

  void Grasp();
  void Release();
  void SettleReleased();
  void Classify(std::size_t i);  // On the tray or outside, after settling.
  std::vector<std::size_t> released;  // Released parts not yet settled.
  void Step(double dt);
};

SimCell::Impl::Impl(planning::PlanningCell c, geometry::TriangleMesh m, SimOptions o)
    : cell(std::move(c)), part(std::make_shared<const geometry::TriangleMesh>(std::move(m))), options(o),
      model(planning::RobotModel::FromUrdfFile(cell.urdf)), chain(model.Chain(cell.base_link, cell.tip_link)),
      collision_model(datasets::MakeCollisionModel(*part)), part_tree(std::make_shared<MeshTree>(*part)),
      audit(model, chain, cell.X_WB, cell.gripper) {
  // The truth turns about the solid's centre of mass.
  collision_model.centre_of_mass_m = geometry::CentreOfMass(*part);
  for (const planning::CellBox& b : cell.AllBoxes()) {
    const Eigen::Isometry3d X(Eigen::Translation3d(b.center));
    statics.push_back({X, b.size});
    cell_objects.emplace_back(b.name, SceneObject{std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh(b.size)), X, -2});
    box_trees[b.name] = std::make_shared<MeshTree>(datasets::BoxMesh(b.size));
  }
  q = cell.home;
  opening = fingers = cell.gripper.kind == grasp::GripperKind::kParallel ? cell.gripper.parallel.stroke_m : 0;
  audit.SetOpening(opening);
  // The pile, settled in a bin at the origin and moved to the cell's bin.
  if (options.parts > 0) {
    datasets::BinSpec bin;
    bin.outer_size_m = cell.bin.outer_size_m;
    bin.wall_m = cell.bin.wall_m;
    bin.floor_thickness_m = cell.bin.floor_m;
    bin.Validate();
    datasets::PileOptions po;
    po.parts = options.parts;
    po.seed = options.seed;
    const datasets::PileResult pile = datasets::SettlePile(*part, collision_model, bin, po);
    for (const auto& X : pile.X_WO) parts.push_back({Eigen::Translation3d(cell.bin.center) * X, PartPlace::kBin});
  }
  // Cameras: the industrial camera 1 m above the bin's floor, a VGA camera 0.8 m above the
  // tray, a VGA camera 1.7 m over the table for WS, a VGA camera 3 m above the floor in front.
  bin_cam = LookingDown(datasets::CameraPreset("industrial_sxga"), cell.bin.center + Eigen::Vector3d(0, 0, 1.0));
  tray_cam = LookingDown(datasets::CameraPreset("vga"), cell.tray.center + Eigen::Vector3d(0, 0, 0.8));
  ws_cam = LookingDown(datasets::CameraPreset("vga"), Eigen::Vector3d(cell.table.center.x(), cell.table.center.y(), 1.7));
  ws_cam.far_m = 2.5;
  area_cam = LookingDown(datasets::CameraPreset("vga"), Eigen::Vector3d(1.3, -0.2, options.floor_z_m + 3.0));
  area_cam.far_m = 3.5;
  intrusion = std::make_unique<subsystems::IntrusionDetector>(sensor::FixedSensor{"area_camera", area_cam.K, area_cam.X_WS});
  subsystems::WsRecognizerOptions wo;
  wo.map.resolution_m = 0.01;
  wo.max_point_infos = 20000;
  const double top = cell.table.center.z() + cell.table.size.z() / 2;
  Eigen::AlignedBox3d over(Eigen::Vector3d(cell.table.center.x() - cell.table.size.x() / 2, cell.table.center.y() - cell.table.size.y() / 2, top + 0.015),
                           Eigen::Vector3d(cell.table.center.x() + cell.table.size.x() / 2, cell.table.center.y() + cell.table.size.y() / 2, top + 1.2));
  wo.areas = {spec::AreaOfBox(over)};
  wo.points_in_areas_only = true;
  ws = std::make_unique<subsystems::WsRecognizer>(std::vector<sensor::FixedSensor>{{"ws_camera", ws_cam.K, ws_cam.X_WS}}, wo);
  // The area camera learns the empty scene before anything starts.
  {
    const datasets::DepthSensor sensor(AreaScene());
    for (int i = 0; i < 4; ++i) {
      datasets::SensorFrame f;
      sensor.Render(area_cam, Artefacts(++frames), f, {false, false});
      static_area_frames.push_back(std::move(f));
    }
  }
  for (int i = 0; i < 40; ++i) (void)intrusion->ProcessFrame(static_area_frames[static_cast<std::size_t>(i) % 4].depth);
}

void SimCell::Impl::Grasp() {
  holding = false;
  const Eigen::Isometry3d X_WG = Tcp(q);
  std::vector<SceneObject> objects;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].place != PartPlace::kBin) continue;
    objects.push_back({part, parts[i].X_WO, static_cast<std::int32_t>(objects.size())});
    index.push_back(i);
  }
  const std::size_t n_parts = objects.size();
  for (const auto& [name, o] : cell_objects) {
    if (name.rfind("bin", 0) == 0) objects.push_back(o);
  }
  if (n_parts == 0) return;
  const Eigen::Vector3d centre = part->BoundingBox().center();
  std::vector<std::pair<double, std::size_t>> near;
  for (std::size_t k = 0; k < n_parts; ++k) {
    const double d = (objects[k].X_WO * centre - X_WG.translation()).norm();
    if (d < part->Diameter()) near.emplace_back(d, k);
  }
  std::sort(near.begin(), near.end());
  if (near.empty()) return;
  const evaluation::GraspEvaluator evaluator(objects);
  for (std::size_t n = 0; n < near.size() && n < 3; ++n) {
    const std::size_t k = near[n].second;
    const evaluation::GraspOutcome outcome =
        cell.gripper.kind == grasp::GripperKind::kParallel
            ? evaluator.Parallel(k, X_WG, opening, cell.gripper.parallel, 0.5, 0.0)
            : evaluator.Suction(k, X_WG, cell.gripper.suction);
    if (!outcome.success) continue;
    const std::size_t i = index[k];
    held = i;
    holding = true;
    // A suction cup's lip sits on its part by design: its contacts with the part it now holds,
    // since the gripper last opened, are counted apart (with the grazes).
    if (cell.gripper.kind == grasp::GripperKind::kSuction) {
      for (SimCollision& c : collisions) {
        if (c.t >= opened_at && c.a == "suction_cup" && c.b == "part_" + std::to_string(i)) c.graze = true;
      }
    }
    X_TO = Flange(q).inverse() * parts[i].X_WO;
    parts[i].place = PartPlace::kHeld;
    if (cell.gripper.kind == grasp::GripperKind::kParallel) {
      // The fingers stop where they touch the part.
      const auto contacts = grasp::ClosingContacts(*part, cell.gripper.parallel, parts[i].X_WO.inverse() * X_WG, opening);
      const double t0 = contacts[0].travel_m, t1 = contacts[1].travel_m;
      grip_width = std::max(cell.gripper.parallel.min_opening_m, opening - t0 - t1);
      audit.SetOpening(grip_width, 0.5 * (t0 - t1));
    }
    bin_dirty = true;
    audit_dirty = true;
    UpdateAuditWorld();
    // The parts it lay against: their boxes within 5 mm of its own.
    std::set<std::string> against;
    Eigen::AlignedBox3d box = part_tree->WorldBox(parts[i].X_WO);
    box.min().array() -= 0.005;
    box.max().array() += 0.005;
    for (std::size_t j = 0; j < parts.size(); ++j) {
      if (j != i && parts[j].place == PartPlace::kBin && box.intersects(part_tree->WorldBox(parts[j].X_WO))) {
        against.insert("part_" + std::to_string(j));
      }
    }
    audit.SetHeld(part_tree, X_TO, std::move(against));
    return;
  }
}

void SimCell::Impl::Release() {
  if (!held) return;
  const std::size_t i = *held;
  held.reset();
  holding = false;
  audit.SetHeld(nullptr, Eigen::Isometry3d::Identity(), {});
  if (cell.gripper.kind == grasp::GripperKind::kSuction) released_under_cup = "part_" + std::to_string(i);
  parts[i].X_WO = Flange(q) * X_TO;
  parts[i].place = PartPlace::kTray;
  // It falls once the fingers are out of its way: settled before the tray camera's next frame.
  released.push_back(i);
  audit_dirty = true;
}

void SimCell::Impl::SettleReleased() {
  if (released.empty()) return;
  Resettle(PartPlace::kTray);
  for (std::size_t i : released) Classify(i);
  released.clear();
}

void SimCell::Impl::Classify(std::size_t i) {
  const Eigen::AlignedBox3d inner = OpenBoxInner(cell.tray);
  const Eigen::Vector3d c = parts[i].X_WO * part->BoundingBox().center();
  const bool inside = c.x() > inner.min().x() && c.x() < inner.max().x() && c.y() > inner.min().y() && c.y() < inner.max().y() &&
                      c.z() < inner.max().z() + part->Diameter();
  if (!inside) {
    parts[i].place = PartPlace::kOutside;
    ++dropped;
  }
  audit_dirty = true;
}

void SimCell::Impl::Step(double dt) {
  if (sync) sync();
  const auto w0 = std::chrono::steady_clock::now();
  t += dt;
  // The robot along its trajectory, the time scale ramped towards its target.
  const Eigen::VectorXd q_prev = q;
  if (trajectory && following) {
    const double s0 = scale;
    if (scale < scale_target) scale = std::min(scale_target, scale + scale_rate * dt);
    else if (scale > scale_target) scale = std::max(scale_target, scale - scale_rate * dt);
    tau = std::min(trajectory->duration(), tau + 0.5 * (s0 + scale) * dt);
    q = trajectory->Position(tau);
  }
  // Events due.
  for (;;) {
    std::function<void()> action;
    {
      std::lock_guard<std::mutex> lock(events_mutex);
      if (events.empty() || events.begin()->first > t + 1e-12) break;
      action = std::move(events.begin()->second);
      events.erase(events.begin());
    }
    action();
  }
  const std::vector<datasets::Capsule> body = Body();
  audit.SetPerson(body);
  // The independent check of the executed motion, in TCP steps of audit_step_m.
  if ((q - q_prev).norm() > 1e-12) {
    UpdateAuditWorld();
    const double moved = std::max((Tcp(q).translation() - Tcp(q_prev).translation()).norm(),
                                  (Flange(q).translation() - Flange(q_prev).translation()).norm());
    const int n = std::max(1, static_cast<int>(std::ceil(moved / options.audit_step_m)));
    for (int k = 1; k <= n; ++k) {
      const Eigen::VectorXd qk = q_prev + (static_cast<double>(k) / n) * (q - q_prev);
      const auto found = audit.Check(qk);
      if (found) {
        const auto pair = std::make_pair(found->a, found->b);
        const bool lip = found->a == "suction_cup" && released_under_cup == found->b;
        if (touching != pair) collisions.push_back({t, found->a, found->b, found->graze || lip});
        touching = pair;
      } else {
        touching.reset();
        released_under_cup.reset();
      }
    }
  } else if (!body.empty()) {
    if (auto found = audit.Check(q); found && !touching) {
      collisions.push_back({t, found->a, found->b, found->graze});
      touching = std::make_pair(found->a, found->b);
    }
  }
  {
    SimSample s;
    s.t = t;
    s.q = q;
    s.p_WTcp = Tcp(q).translation();
    s.tcp_speed_mps = samples.empty() ? 0 : (s.p_WTcp - samples.back().p_WTcp).norm() / dt;
    samples.push_back(std::move(s));
  }
  // The area camera.
  if (t + 1e-12 >= next_area) {
    next_area += 1.0 / options.surroundings_hz;
    if (t < surroundings_off) {
      if (body.empty()) {
        (void)intrusion->ProcessFrame(static_area_frames[static_index++ % static_area_frames.size()].depth);
      } else {
        std::vector<SceneObject> scene = AreaScene();
        for (auto& o : datasets::BodyObjects(body)) scene.push_back(o);
        (void)intrusion->ProcessFrame(Render(area_cam, scene).depth);
        SimPersonFrame pf;
        pf.t = t;
        for (const auto& s : intrusion_areas) {
          const double f = datasets::VolumeFractionInside(body, s.second);
          if (s.first == spec::AreaCategory::kNonCollaborative) pf.inside_non_collaborative = std::max(pf.inside_non_collaborative, f);
          else pf.inside_collaborative = std::max(pf.inside_collaborative, f);
        }
        person_frames.push_back(pf);
      }
    }
  }
  // The WS camera.
  if (t + 1e-12 >= next_ws) {
    next_ws += 1.0 / options.ws_hz;
    std::vector<SceneObject> scene = CellScene();
    for (auto& o : PartsAt(PartPlace::kBin)) scene.push_back(o);
    for (auto& o : PartsAt(PartPlace::kTray)) scene.push_back(o);
    for (auto& o : PartsAt(PartPlace::kOutside)) scene.push_back(o);
    for (const auto& [c, s] : obstacles) scene.push_back({std::make_shared<geometry::TriangleMesh>(datasets::BoxMesh(s)), Eigen::Isometry3d(Eigen::Translation3d(c)), -5});
    for (auto& o : datasets::BodyObjects(body)) scene.push_back(o);
    (void)ws->ProcessFrame("ws_camera", Render(ws_cam, scene).depth);
  }
  wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  if (options.realtime) std::this_thread::sleep_until(wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t)));
}

// ---------------------------------------------------------------------------------------------

namespace {

class SimRobot final : public module::RobotDriver {
 public:
  explicit SimRobot(SimCell::Impl& impl) : s_(impl) {}
  Eigen::VectorXd JointPositions() const override { return s_.q; }
  bool Following() const override { return s_.following; }
  void Execute(const planning::Trajectory& trajectory) override {
    if (!s_.following) throw std::runtime_error("the robot does not follow (emergency stop)");
    if (s_.trajectory && s_.tau < s_.trajectory->duration() - 1e-12) throw std::runtime_error("the robot still runs a trajectory");
    if ((trajectory.Position(0) - s_.q).norm() > 1e-3) throw std::runtime_error("the trajectory does not start where the robot stands");
    s_.trajectory = trajectory;
    s_.tau = 0;
    s_.stopped = false;
    s_.scale = s_.scale_target = s_.user_scale;
  }
  bool Finished() const override { return !s_.trajectory || s_.tau >= s_.trajectory->duration() - 1e-12; }
  void Stop(double within_s) override {
    s_.stopped = true;
    s_.stop_within = std::max(within_s, 1e-3);
    s_.scale_target = 0;
    s_.scale_rate = std::max(s_.scale, 1e-3) / s_.stop_within;
  }
  void Resume() override {
    if (!s_.stopped) return;
    s_.stopped = false;
    s_.scale_target = s_.user_scale;
    s_.scale_rate = s_.user_scale / s_.stop_within;
  }
  void SetSpeedScale(double scale) override {
    s_.user_scale = std::clamp(scale, 1e-3, 1.0);
    if (s_.stopped) return;
    if (Finished()) {
      s_.scale = s_.scale_target = s_.user_scale;
      return;
    }
    s_.scale_target = s_.user_scale;
    s_.scale_rate = 1.0 / 0.1;
  }
  void Cancel() override {
    s_.trajectory.reset();
    s_.stopped = false;
    s_.scale = s_.scale_target = s_.user_scale;
  }
  bool AtStandstill() const override { return Finished() || s_.scale <= 1e-9; }
  double TrajectoryTime() const override { return s_.tau; }

 private:
  SimCell::Impl& s_;
};

class SimGripper final : public module::GripperDriver {
 public:
  explicit SimGripper(SimCell::Impl& impl) : s_(impl) {}
  void Open(double opening_m) override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    s_.Release();
    s_.opened_at = s_.t;
    if (s_.cell.gripper.kind == grasp::GripperKind::kParallel) {
      const grasp::ParallelGripper& g = s_.cell.gripper.parallel;
      s_.opening = std::clamp(opening_m, g.min_opening_m, g.stroke_m);
      s_.audit.SetOpening(s_.opening);
      s_.actuated_at = s_.t + std::abs(s_.opening - s_.fingers) / g.speed_mps;
      s_.fingers = s_.opening;
    } else {
      s_.actuated_at = s_.t + s_.cell.gripper.suction.release_s;
    }
  }
  // The fingers close at the gripper's speed until they stop on a part (and the grip settles)
  // or are shut; a cup holds once its vacuum is built.
  void Close() override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    if (s_.holding) return;
    s_.Grasp();
    if (s_.cell.gripper.kind == grasp::GripperKind::kParallel) {
      const grasp::ParallelGripper& g = s_.cell.gripper.parallel;
      const double stop = s_.holding ? s_.grip_width : g.min_opening_m;
      s_.actuated_at = s_.t + std::max(0.0, s_.fingers - stop) / g.speed_mps + (s_.holding ? g.grip_settle_s : 0.0);
      s_.fingers = stop;
    } else {
      s_.actuated_at = s_.t + s_.cell.gripper.suction.vacuum_s;
    }
  }
  bool Holding() const override { return s_.holding; }
  bool Actuating() const override { return s_.t < s_.actuated_at - 1e-9; }

 private:
  SimCell::Impl& s_;
};

class SimCamera final : public sensor::DepthSource {
 public:
  SimCamera(SimCell::Impl& impl, bool bin) : s_(impl), bin_(bin) {}
  sensor::StampedDepthFrame Capture(const spec::StopCondition&) override { return bin_ ? s_.CaptureBin() : s_.CaptureTray(); }

 private:
  SimCell::Impl& s_;
  bool bin_;
};

}  // namespace

struct SimCell::Drivers {
  explicit Drivers(Impl& impl) : robot(impl), gripper(impl), bin(impl, true), tray(impl, false) {}
  SimRobot robot;
  SimGripper gripper;
  SimCamera bin, tray;
};


namespace {
Eigen::AlignedBox3d FloorZone(double x0, double x1, double floor_z) {
  return {Eigen::Vector3d(x0, -1.0, floor_z), Eigen::Vector3d(x1, 0.6, floor_z + 2.0)};
}
}  // namespace

SimCell::SimCell(planning::PlanningCell cell, geometry::TriangleMesh part, SimOptions options) {
  options.Validate();
  impl_ = std::make_unique<Impl>(std::move(cell), std::move(part), options);
  for (const auto& s : MonitoringAreas().settings) {
    impl_->intrusion_areas.emplace_back(s.category, Eigen::AlignedBox3d(spec::ToVector3(s.area.start), spec::ToVector3(s.area.end)));
  }
  drivers_ = std::make_unique<Drivers>(*impl_);
}

SimCell::~SimCell() = default;

double SimCell::Now() const { return impl_->t; }

void SimCell::SetSync(std::function<void()> hook) { impl_->sync = std::move(hook); }

void SimCell::Sleep(double seconds) {
  const double until = impl_->t + seconds;
  while (impl_->t < until - 1e-12) impl_->Step(std::min(impl_->options.dt_s, until - impl_->t));
}

module::RobotDriver& SimCell::robot() { return drivers_->robot; }
module::GripperDriver& SimCell::gripper() { return drivers_->gripper; }
sensor::DepthSource& SimCell::bin_camera() { return drivers_->bin; }
sensor::DepthSource& SimCell::tray_camera() { return drivers_->tray; }
subsystems::IntrusionDetector& SimCell::surroundings() { return *impl_->intrusion; }
subsystems::WsRecognizer& SimCell::ws() { return *impl_->ws; }
const Eigen::Isometry3d& SimCell::X_W_bin_camera() const { return impl_->bin_cam.X_WS; }
const Eigen::Isometry3d& SimCell::X_W_tray_camera() const { return impl_->tray_cam.X_WS; }
const Eigen::Isometry3d& SimCell::X_W_ws_camera() const { return impl_->ws_cam.X_WS; }
const planning::PlanningCell& SimCell::cell() const { return impl_->cell; }
const geometry::TriangleMesh& SimCell::part() const { return *impl_->part; }
std::shared_ptr<const geometry::TriangleMesh> SimCell::part_ptr() const { return impl_->part; }

spec::AreaSettingList SimCell::MonitoringAreas() const {
  const double table_front = impl_->cell.table.center.x() + impl_->cell.table.size.x() / 2;
  spec::AreaSettingList list;
  list.settings.push_back({spec::AreaOfBox(FloorZone(table_front + 0.1, table_front + 0.9, impl_->options.floor_z_m)), spec::AreaCategory::kNonCollaborative});
  list.settings.push_back({spec::AreaOfBox(FloorZone(table_front + 0.9, table_front + 1.9, impl_->options.floor_z_m)), spec::AreaCategory::kCollaborative});
  return list;
}

spec::Area3D SimCell::BinArea() const { return spec::AreaOfBox(impl_->cell.bin.Inner()); }
spec::Area3D SimCell::TrayArea() const { return spec::AreaOfBox(impl_->cell.tray.Inner()); }

void SimCell::At(double t, std::function<void()> action) {
  std::lock_guard<std::mutex> lock(impl_->events_mutex);
  impl_->events.emplace(t, std::move(action));
}

std::size_t SimCell::scheduled() const {
  std::lock_guard<std::mutex> lock(impl_->events_mutex);
  return impl_->events.size() + impl_->people.size();
}

void SimCell::AddPerson(datasets::WalkingPerson person, double start_s) { impl_->people.push_back({std::move(person), start_s}); }

void SimCell::AddObstacle(double t, const Eigen::Vector3d& center, const Eigen::Vector3d& size, double until) {
  Impl* impl = impl_.get();
  At(t, [impl, center, size] {
    std::lock_guard<std::mutex> lock(impl->mutex);
    impl->obstacles.emplace_back(center, size);
    impl->audit_dirty = true;
  });
  if (!std::isfinite(until)) return;
  At(until, [impl, center, size] {
    std::lock_guard<std::mutex> lock(impl->mutex);
    const auto it = std::find(impl->obstacles.begin(), impl->obstacles.end(), std::make_pair(center, size));
    if (it == impl->obstacles.end()) return;
    impl->obstacles.erase(it);
    impl->audit_dirty = true;
  });
}

void SimCell::StopSurroundings(double t) { impl_->surroundings_off = t; }

void SimCell::EmergencyStop(double t) {
  Impl* impl = impl_.get();
  At(t, [impl] { impl->following = false; });
}

void SimCell::FillTray() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const Eigen::AlignedBox3d inner = impl_->cell.tray.Inner();
  const Eigen::Vector3d size(inner.sizes().x() - 0.002, inner.sizes().y() - 0.002, 0.02);
  impl_->obstacles.emplace_back(Eigen::Vector3d(inner.center().x(), inner.center().y(), inner.min().z() + 0.011), size);
  impl_->audit_dirty = true;
}

std::vector<SimPart> SimCell::parts() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->SettleReleased();
  return impl_->parts;
}
const std::vector<SimSample>& SimCell::samples() const { return impl_->samples; }
const std::vector<SimCollision>& SimCell::collisions() const { return impl_->collisions; }
const std::vector<SimPersonFrame>& SimCell::person_frames() const { return impl_->person_frames; }
int SimCell::dropped_outside() const { return impl_->dropped; }
sensor::StampedDepthFrame SimCell::last_bin_frame() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->last_bin;
}
double SimCell::sim_wall_s() const { return impl_->wall_s; }
double SimCell::last_bin_capture_ms() const { return impl_->bin_capture_ms; }
double SimCell::last_tray_capture_ms() const { return impl_->tray_capture_ms; }

}  // namespace binpick::sim
