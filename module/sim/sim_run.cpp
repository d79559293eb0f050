#include "binpick/module/sim/sim_run.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <sstream>

#include "binpick/datasets/scenes.h"
#include "binpick/grasp/grasp_check.h"
#include "binpick/grasp/grasp_generation.h"
#include "binpick/cell/cell_file.h"
#include "binpick/module/sim/left_parts.h"
#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/error.h"
#include "binpick/module/spec/json.h"
#include "binpick/module/spec/validation.h"
#include "binpick/subsystems/discharge_detection.h"
#include "binpick/subsystems/work_detector.h"
#include "binpick/subsystems/work_types.h"

namespace binpick::sim {

namespace {

using json = nlohmann::ordered_json;

// Every message in the order it happened: before a message from any thread but the module's
// state-change notifier, the state changes already made are delivered (`sync`), so a change is
// logged before what the module did after it.
class MessageLog {
 public:
  explicit MessageLog(const module::Clock& clock) : clock_(clock) {}
  void SetSync(std::function<void()> sync) { sync_ = std::move(sync); }
  void Add(std::string kind, json body) { Add(std::move(kind), std::move(body), true); }
  // From the state-change notifier's callback (which must not wait for itself).
  void AddStateChange(json body) { Add("state_change", std::move(body), false); }
  std::vector<LoggedMessage> All() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return messages_;
  }

 private:
  void Add(std::string kind, json body, bool sync) {
    if (sync && sync_) sync_();
    std::lock_guard<std::mutex> lock(mutex_);
    messages_.push_back({clock_.Now(), std::move(kind), std::move(body)});
  }

  std::function<void()> sync_;
  const module::Clock& clock_;
  mutable std::mutex mutex_;
  std::vector<LoggedMessage> messages_;
};

class LoggingDetector final : public spec::WorkDetector {
 public:
  LoggingDetector(spec::WorkDetector& inner, MessageLog& log, SimCell& cell, std::vector<sensor::StampedDepthFrame>& frames,
                  std::vector<Eigen::Isometry3d>& reported_X_WO, std::mutex& mutex, double& capture_ms)
      : inner_(inner), log_(log), cell_(cell), frames_(frames), reported_(reported_X_WO), mutex_(mutex), capture_ms_(capture_ms) {}
  spec::WorkRecognitionResultList Recognize(const spec::WorkRecognitionRequest& request, const spec::StopCondition& stop) override {
    log_.Add("work_recognition_request", spec::ToJson(request));
    spec::WorkRecognitionResultList r = inner_.Recognize(request, stop);
    log_.Add("work_recognition_result_list", spec::ToJson(r));
    std::lock_guard<std::mutex> lock(mutex_);
    frames_.push_back(cell_.last_bin_frame());
    capture_ms_ = cell_.last_bin_capture_ms();
    reported_.clear();
    for (const auto& w : r.works) reported_.push_back(frames_.back().X_WS * spec::ToIsometry(w.pose));
    return r;
  }

 private:
  spec::WorkDetector& inner_;
  MessageLog& log_;
  SimCell& cell_;
  std::vector<sensor::StampedDepthFrame>& frames_;
  std::vector<Eigen::Isometry3d>& reported_;  // The last list's poses, world; guarded by mutex_.
  std::mutex& mutex_;
  double& capture_ms_;  // Guarded by mutex_.
};

class LoggingDischarge final : public spec::DischargeDetector {
 public:
  LoggingDischarge(spec::DischargeDetector& inner, MessageLog& log, SimCell& cell, std::mutex& mutex, double& capture_ms)
      : inner_(inner), log_(log), cell_(cell), mutex_(mutex), capture_ms_(capture_ms) {}
  spec::DischargeDetectionResult DetectDischargePosition(const spec::DischargeDetectionRequest& request,
                                                         const spec::StopCondition& stop) override {
    log_.Add("discharge_detection_request", spec::ToJson(request));
    spec::DischargeDetectionResult r = inner_.DetectDischargePosition(request, stop);
    log_.Add("discharge_detection_result", spec::ToJson(r));
    std::lock_guard<std::mutex> lock(mutex_);
    capture_ms_ = cell_.last_tray_capture_ms();
    return r;
  }

 private:
  spec::DischargeDetector& inner_;
  MessageLog& log_;
  SimCell& cell_;
  std::mutex& mutex_;
  double& capture_ms_;  // Guarded by mutex_.
};

// Surroundings results are logged when the intrusion flags change (every cycle would be 30 a
// second); the heartbeat itself reaches the module unchanged.
class LoggingSurroundings final : public spec::SurroundingsRecognizer {
 public:
  LoggingSurroundings(spec::SurroundingsRecognizer& inner, MessageLog& log) : inner_(inner), log_(log) {}
  spec::AreaSettingOutcome SetMonitoringAreas(const spec::AreaSettingList& areas) override {
    log_.Add("area_setting_list", spec::ToJson(areas));
    return inner_.SetMonitoringAreas(areas);
  }
  spec::Subscription Subscribe(std::function<void(const spec::SurroundingRecognitionResult&)> on_result) override {
    return inner_.Subscribe([this, on_result](const spec::SurroundingRecognitionResult& r) {
      const std::string text = spec::ToJsonText(r);
      if (text != last_) {
        last_ = text;
        log_.Add("surrounding_recognition_result", spec::ToJson(r));
      }
      on_result(r);
    });
  }

 private:
  spec::SurroundingsRecognizer& inner_;
  MessageLog& log_;
  std::string last_;
};

class LoggingWs final : public spec::WsRecognizer {
 public:
  LoggingWs(spec::WsRecognizer& inner, MessageLog& log) : inner_(inner), log_(log) {}
  spec::Subscription Subscribe(std::function<void(const spec::WsRecognitionResult&)> on_result) override {
    return inner_.Subscribe([this, on_result](const spec::WsRecognitionResult& r) {
      json body;
      int points = 0;
      json presence = json::array();
      for (const auto& o : r.obstacles) {
        if (std::holds_alternative<spec::PointInfo>(o)) ++points;
        else presence.push_back(std::get<spec::HumanObstaclePresence>(o).present);
      }
      body["point_infos"] = points;  // The points themselves are left out of the log (thousands).
      body["presence"] = presence;
      log_.Add("ws_recognition_result", body);
      on_result(r);
    });
  }

 private:
  spec::WsRecognizer& inner_;
  MessageLog& log_;
};

}  // namespace

struct SimulatedRun::Impl : spec::ModuleListener {
  SimRunConfig config;
  subsystems::WorkTypeDatabase db;
  spec::WorkTypeId type_id = 0;
  std::unique_ptr<SimCell> cell;
  std::unique_ptr<MessageLog> log;
  std::unique_ptr<subsystems::ModelBasedWorkDetector> detector;
  std::unique_ptr<spec::WorkDetector> wrapped;
  std::unique_ptr<LoggingDetector> logged_detector;
  std::unique_ptr<subsystems::HeightMapDischargeDetector> discharge;
  std::unique_ptr<LoggingDischarge> logged_discharge;
  std::unique_ptr<LoggingSurroundings> logged_surroundings;
  std::unique_ptr<LoggingWs> logged_ws;
  std::unique_ptr<module::Module> module;
  spec::Subscription listening;
  std::mutex mutex;
  // Closed while the upper app sends a list and logs the response: the module's first step of
  // simulated time waits for it, so the response is logged at the time the list was sent.
  std::mutex gate_mutex;
  std::condition_variable gate_cv;
  bool gate_closed = false;
  std::vector<sensor::StampedDepthFrame> frames;
  std::vector<Eigen::Isometry3d> reported_X_WO;  // By the last recognition, world.
  // What the parts left in the bin are judged by (with the cell's gripper): its registered
  // grasps, the part's symmetries and the bin.
  std::vector<grasp::RegisteredGrasp> grasps;
  std::vector<Eigen::Isometry3d> discrete;
  std::vector<grasp::SymmetryAxis> axes;
  std::vector<datasets::SceneObject> bin_scenery;
  std::function<void(const module::PickReport&, double)> on_result;
  std::vector<double> compute;         // Per pick, in order.
  double pending_bin_ms = 0, pending_tray_ms = 0;  // The captures of the attempt under way.
  // The upper app.
  std::atomic<int> failures_in_a_row{0};
  std::atomic<bool> failure_pending{false};
  std::vector<std::pair<double, spec::ModuleState>> states;  // Simulated time of each state entered.

  void OnWorkResult(const spec::WorkResult& result) override {
    log->Add("work_result", spec::ToJson(result));
    if (result.result) {
      failures_in_a_row = 0;
    } else {
      failure_pending = true;
    }
  }
  void OnWorkCompletion(std::optional<spec::WorkCommandListId> list_id) override {
    json body;
    body["list_id"] = list_id ? json(*list_id) : json(nullptr);
    log->Add("work_completion", body);
  }
  void OnStateChanged(const spec::StateChange& change) override {
    json body;
    body["from"] = spec::StateName(change.from);
    body["trigger"] = spec::TriggerName(change.trigger);
    body["to"] = spec::StateName(change.to);
    log->AddStateChange(body);
    {
      std::lock_guard<std::mutex> lock(mutex);
      states.emplace_back(cell->Now(), change.to);
    }
    if (change.to == spec::ModuleState::kPaused && failure_pending.exchange(false)) {
      const int n = ++failures_in_a_row;
      module::Module* m = module.get();
      const bool retry = n <= config.retries;
      cell->At(cell->Now() + config.retry_after_s, [m, retry] {
        if (m->state() != spec::ModuleState::kPaused) return;
        if (retry) (void)m->ReleasePause();
        else (void)m->EndWork();
      });
    }
  }
};

SimulatedRun::SimulatedRun(SimRunConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.config = std::move(config);
  const SimRunConfig& c = s.config;
  if (c.cell_file.empty()) throw spec::SpecError("cell_file", "a cell file is needed (the robot, gripper, bin and tray)");
  if (c.detector_results < 1) throw spec::SpecError("detector_results", "must be at least 1");
  const cell::CellFile file = cell::CellFile::Read(c.cell_file);
  planning::PlanningCell pc = file.planning_cell();
  // The work type: the cell's, or any mesh.
  if (c.part_mesh.empty()) {
    s.db = subsystems::WorkTypeDatabase::FromCell(file, c.cache_dir);
    s.type_id = c.work_type != 0 ? c.work_type : s.db.ids().front();
    (void)s.db.Get(s.type_id);  // Unknown ids: a clear error before anything is built.
  } else {
    s.db = subsystems::WorkTypeDatabase(c.cache_dir);
    s.type_id = c.work_type != 0 ? c.work_type : 1;
    s.db.Add(subsystems::MakeWorkType(s.type_id, c.part_mesh, c.part_mesh, c.unit));
  }
  subsystems::WorkType type = s.db.Get(s.type_id);
  // The gripper: --gripper, else the work type's, else the robot's.
  const std::string gripper = !c.gripper.empty() ? c.gripper : type.gripper;
  if (!gripper.empty()) {
    const grasp::Gripper* chosen = grasp::FindGripper(file.grippers(), gripper);
    if (chosen == nullptr) {
      throw spec::SpecError("--gripper", "no gripper \"" + gripper + "\" in " + c.cell_file + " (known: " +
                                             grasp::GripperNames(file.grippers()) + ")");
    }
    pc.gripper = *chosen;
  }
  // The registered grasps for this gripper (generated from the mesh when the cell has none):
  // work detection offers them, the module opens the gripper as they say.
  std::vector<grasp::RegisteredGrasp> grasps;
  const auto registered = type.grasps.find(pc.gripper.name);
  if (registered != type.grasps.end()) {
    grasps = registered->second;
  } else {
    grasps = pc.gripper.kind == grasp::GripperKind::kParallel ? grasp::GenerateGrasps(type.mesh, pc.gripper.parallel)
                                                              : grasp::GenerateGrasps(type.mesh, pc.gripper.suction);
    subsystems::WorkType with = type;
    with.grasps[pc.gripper.name] = grasps;
    subsystems::WorkTypeDatabase db2(c.cache_dir);
    for (spec::WorkTypeId id : s.db.ids()) db2.Add(id == s.type_id ? with : s.db.Get(id));
    s.db = std::move(db2);
  }
  s.cell = std::make_unique<SimCell>(pc, type.mesh, c.sim);
  s.log = std::make_unique<MessageLog>(*s.cell);
  // Work detection on the bin camera: the bin's walls and floor are obstacles for the grasps.
  subsystems::WorkDetectorOptions wo;
  wo.gripper = pc.gripper;
  wo.max_results = c.detector_results;
  for (const auto& b : pc.AllBoxes()) {
    if (b.name.rfind("bin", 0) == 0) {
      wo.obstacles.push_back({datasets::BoxMesh(b.size), Eigen::Isometry3d(Eigen::Translation3d(b.center))});
      s.bin_scenery.push_back({std::make_shared<geometry::TriangleMesh>(wo.obstacles.back().mesh), wo.obstacles.back().X_WM, -2});
    }
  }
  s.grasps = grasps;
  s.discrete = type.symmetries.discrete;
  for (const auto& a : type.symmetries.continuous) s.axes.push_back({a.axis, a.offset_m});
  s.detector = std::make_unique<subsystems::ModelBasedWorkDetector>(s.db, s.cell->bin_camera(), wo);
  spec::WorkDetector* detector = s.detector.get();
  if (c.wrap_detector) {
    s.wrapped = c.wrap_detector(*s.detector);
    detector = s.wrapped.get();
  }
  s.logged_detector = std::make_unique<LoggingDetector>(*detector, *s.log, *s.cell, s.frames, s.reported_X_WO, s.mutex, s.pending_bin_ms);
  // Discharge detection on the tray camera. The module says how big the held part is as it will
  // set it down; a request without that gets the part's footprint in any orientation (a square
  // of its diameter).
  subsystems::PartFootprint footprint = subsystems::PartFootprint::OfMesh(type.mesh);
  const double d = type.mesh.Diameter();
  footprint.size_m = Eigen::Vector2d(d, d);
  footprint.origin_offset_m = Eigen::Vector3d::Zero();
  subsystems::DischargeOptions dopt;
  // Room around the footprint for the planner's padding of the held part (5 mm) and the drop.
  dopt.clearance_m = 0.008;
  if (c.sim.artefacts) dopt.projector_S = datasets::CameraPreset("vga").p_SProjector;
  s.discharge = std::make_unique<subsystems::HeightMapDischargeDetector>(&s.cell->tray_camera(), footprint, dopt);
  s.logged_discharge = std::make_unique<LoggingDischarge>(*s.discharge, *s.log, *s.cell, s.mutex, s.pending_tray_ms);
  s.logged_surroundings = std::make_unique<LoggingSurroundings>(s.cell->surroundings(), *s.log);
  s.logged_ws = std::make_unique<LoggingWs>(s.cell->ws(), *s.log);
  // The module.
  module::ModuleCell mc;
  mc.cell = pc;
  module::ModuleWorkType mt;
  mt.mesh = type.mesh;
  for (const auto& g : grasp::WithSymmetries(grasps, type.symmetries.discrete)) mt.grasp_openings.emplace_back(g.X_OG, g.opening_m);
  mc.work_types[s.type_id] = std::move(mt);
  mc.X_W_work_sensor = s.cell->X_W_bin_camera();
  mc.X_W_discharge_sensor = s.cell->X_W_tray_camera();
  mc.X_W_ws_sensor = s.cell->X_W_ws_camera();
  mc.monitoring_areas = s.cell->MonitoringAreas();
  module::ModuleOptions mo = c.module;
  s.module = std::make_unique<module::Module>(std::move(mc), *s.logged_detector, *s.logged_discharge, s.logged_surroundings.get(),
                                              s.logged_ws.get(), s.cell->robot(), s.cell->gripper(), *s.cell, mo);
  s.listening = s.module->AddListener(&s);
  s.cell->SetSync([&s, m = s.module.get()] {
    m->FlushStateChanges();
    std::unique_lock<std::mutex> lock(s.gate_mutex);
    s.gate_cv.wait(lock, [&s] { return !s.gate_closed; });
  });
  s.log->SetSync([m = s.module.get()] { m->FlushStateChanges(); });
  s.module->SetPickObserver([this](const module::PickReport& r) {
    std::function<void(const module::PickReport&, double)> cb;
    double ms = 0;
    {
      std::lock_guard<std::mutex> lock(impl_->mutex);
      cb = impl_->on_result;
      ms = std::max(0.0, r.recognition_ms - impl_->pending_bin_ms) + std::max(0.0, r.discharge_ms - impl_->pending_tray_ms) + r.planning_ms;
      impl_->pending_bin_ms = impl_->pending_tray_ms = 0;
      impl_->compute.push_back(ms);
    }
    if (cb) cb(r, ms);
  });
  if (!s.module->Initialize()) throw spec::SpecError("robot", "the simulated robot does not follow");
}

SimulatedRun::~SimulatedRun() {
  impl_->listening.Reset();
  impl_->module.reset();
  impl_->cell->SetSync(nullptr);
  impl_->log->SetSync(nullptr);
}

SimCell& SimulatedRun::cell() { return *impl_->cell; }
module::Module& SimulatedRun::module() { return *impl_->module; }
spec::WorkTypeId SimulatedRun::work_type() const { return impl_->type_id; }
const std::string& SimulatedRun::gripper() const { return impl_->cell->cell().gripper.name; }
const geometry::TriangleMesh& SimulatedRun::part() const { return impl_->cell->part(); }

spec::WorkCommandList SimulatedRun::DefaultCommands() const {
  spec::WorkCommandList list;
  list.list_id = 1;
  spec::WorkCommand c;
  c.work_command_id = 1;
  c.work_type_id = impl_->type_id;
  int in_bin = 0;
  for (const auto& p : impl_->cell->parts()) in_bin += p.place == PartPlace::kBin;
  c.pick_count = static_cast<spec::Natural>(std::max(1, in_bin));
  c.work_area = impl_->cell->BinArea();
  c.discharge_candidates.areas = {impl_->cell->TrayArea()};
  list.commands.push_back(c);
  return list;
}

spec::WorkCommandList SimulatedRun::ReadCommands(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw geometry::GeometryError(path, "cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return spec::FromJsonText<spec::WorkCommandList>(text.str());
  } catch (const spec::SpecError& e) {
    throw e.Under(path);
  }
}

void SimulatedRun::ScheduleEvents(const nlohmann::json& events, const std::string& where) {
  if (!events.is_array()) throw spec::SpecError(where, "must be a JSON array of events");
  // Everything is checked before anything is scheduled: a bad file changes nothing.
  std::vector<std::function<void()>> schedule;
  SimCell* cell = impl_->cell.get();
  module::Module* m = impl_->module.get();
  for (std::size_t i = 0; i < events.size(); ++i) {
    const std::string path = where + "[" + std::to_string(i) + "]";
    const nlohmann::json& e = events[i];
    if (!e.is_object() || !e.contains("t") || !e["t"].is_number() || !e.contains("action") || !e["action"].is_string()) {
      throw spec::SpecError(path, "needs \"t\" (a number, s) and \"action\" (a string)");
    }
    const double t = e["t"].get<double>();
    if (!(std::isfinite(t) && t >= 0)) throw spec::SpecError(path + ".t", "must be finite and >= 0");
    const std::string action = e["action"].get<std::string>();
    const auto vec3 = [&](const char* key) {
      if (!e.contains(key) || !e[key].is_array() || e[key].size() != 3) throw spec::SpecError(path + "." + key, "needs three numbers (m)");
      Eigen::Vector3d v;
      for (int k = 0; k < 3; ++k) {
        if (!e[key][static_cast<std::size_t>(k)].is_number()) throw spec::SpecError(path + "." + key, "needs three numbers (m)");
        v[k] = e[key][static_cast<std::size_t>(k)].get<double>();
      }
      if (!v.allFinite()) throw spec::SpecError(path + "." + key, "must be finite");
      return v;
    };
    const auto upper = [&](std::function<void()> f) { schedule.push_back([cell, t, f] { cell->At(t, f); }); };
    if (action == "pause") upper([m] { (void)m->Pause(); });
    else if (action == "release") upper([m] { (void)m->ReleasePause(); });
    else if (action == "end") upper([m] { (void)m->EndWork(); });
    else if (action == "collaboration_start") upper([m] { (void)m->StartCollaboration(); });
    else if (action == "collaboration_end") upper([m] { (void)m->EndCollaboration(); });
    else if (action == "shutdown") upper([m] { (void)m->ShutDown(); });
    else if (action == "interrupt_after") {
      if (!e.contains("id") || !e["id"].is_number_unsigned()) throw spec::SpecError(path + ".id", "needs the work command id (a natural number)");
      const spec::WorkCommandId id = e["id"].get<spec::WorkCommandId>();
      upper([m, id] { (void)m->InterruptWork(id); });
    } else if (action == "person") {
      if (!e.contains("path") || !e["path"].is_array() || e["path"].size() < 2) throw spec::SpecError(path + ".path", "needs two or more [x, y] floor points (m)");
      std::vector<Eigen::Vector2d> xy;
      for (const auto& p : e["path"]) {
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) throw spec::SpecError(path + ".path", "needs [x, y] points (m)");
        xy.emplace_back(p[0].get<double>(), p[1].get<double>());
      }
      const double speed = e.value("speed", 1.2);
      try {
        datasets::WalkingPerson person(xy, speed);
        schedule.push_back([cell, person, t] { cell->AddPerson(person, t); });
      } catch (const std::exception& ex) {
        throw spec::SpecError(path, ex.what());
      }
    } else if (action == "obstacle") {
      const Eigen::Vector3d c = vec3("center"), size = vec3("size");
      if (!(size.array() > 0).all()) throw spec::SpecError(path + ".size", "must be positive");
      double until = std::numeric_limits<double>::infinity();
      if (e.contains("until")) {
        if (!e["until"].is_number() || !std::isfinite(e["until"].get<double>()) || e["until"].get<double>() <= t) {
          throw spec::SpecError(path + ".until", "must be a time after t (s)");
        }
        until = e["until"].get<double>();
      }
      schedule.push_back([cell, t, c, size, until] { cell->AddObstacle(t, c, size, until); });
    } else if (action == "surroundings_off") {
      schedule.push_back([cell, t] { cell->StopSurroundings(t); });
    } else if (action == "estop") {
      schedule.push_back([cell, t] { cell->EmergencyStop(t); });
    } else if (action == "fill_tray") {
      schedule.push_back([cell, t] { cell->At(t, [cell] { cell->FillTray(); }); });
    } else {
      throw spec::SpecError(path + ".action", "unknown action \"" + action +
                                                  "\" (known: pause, release, interrupt_after, end, collaboration_start, collaboration_end, "
                                                  "shutdown, person, obstacle, surroundings_off, estop, fill_tray)");
    }
  }
  for (auto& f : schedule) f();
}

spec::WorkCommandResponse SimulatedRun::Run(const spec::WorkCommandList& list) {
  impl_->log->Add("work_command_list", spec::ToJson(list));
  {
    std::lock_guard<std::mutex> lock(impl_->gate_mutex);
    impl_->gate_closed = true;
  }
  const spec::WorkCommandResponse r = impl_->module->SendWorkCommandList(list);
  nlohmann::ordered_json body;
  body["response"] = r == spec::WorkCommandResponse::kReceived ? "received" : r == spec::WorkCommandResponse::kBusy ? "busy" : "fatal_error";
  impl_->log->Add("work_command_response", body);
  {
    std::lock_guard<std::mutex> lock(impl_->gate_mutex);
    impl_->gate_closed = false;
  }
  impl_->gate_cv.notify_all();
  if (r == spec::WorkCommandResponse::kReceived) impl_->module->WaitIdle();
  return r;
}

std::vector<double> SimulatedRun::compute_ms() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->compute;
}

void SimulatedRun::OnResult(std::function<void(const module::PickReport&, double)> callback) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->on_result = std::move(callback);
}

std::vector<LoggedMessage> SimulatedRun::messages() const { return impl_->log->All(); }
std::vector<module::PickReport> SimulatedRun::picks() const { return impl_->module->picks(); }

std::vector<sensor::StampedDepthFrame> SimulatedRun::recognition_frames() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->frames;
}

RunSummary SimulatedRun::Summary() const {
  RunSummary s;
  const std::vector<SimPart> parts = impl_->cell->parts();
  s.parts = static_cast<int>(parts.size());
  for (const auto& p : parts) {
    s.on_tray += p.place == PartPlace::kTray;
    s.in_bin += p.place == PartPlace::kBin;
    s.outside += p.place == PartPlace::kOutside;
    s.held += p.place == PartPlace::kHeld;
  }
  const std::vector<module::PickReport> picks = impl_->module->picks();
  std::string last_failure;
  const std::vector<double> compute = compute_ms();
  for (std::size_t i = 0; i < picks.size(); ++i) {
    const module::PickReport& p = picks[i];
    ++s.attempts;
    if (p.result.result) {
      ++s.successes;
      if (i < compute.size()) s.compute_ms.push_back(compute[i]);
      s.cycle_s.push_back(p.finished_s - p.started_s);
    } else {
      last_failure = p.failure;
    }
  }
  // Every true result put one part on the tray and no false one did.
  s.result_mismatches = std::abs((s.on_tray + s.outside) - s.successes);
  if (s.in_bin > 0) {
    s.left_why.push_back(std::to_string(s.in_bin) + " left in the bin: " + (last_failure.empty() ? "the list ended" : last_failure));
    std::vector<Eigen::Isometry3d> reported;
    {
      std::lock_guard<std::mutex> lock(impl_->mutex);
      reported = impl_->reported_X_WO;
    }
    const LeftParts left = ExplainLeftParts(parts, impl_->cell->part_ptr(), impl_->bin_scenery, impl_->cell->cell().gripper, impl_->grasps,
                                            impl_->discrete, impl_->axes, reported);
    s.left = left;
    for (std::string& line : left.Lines()) s.left_why.push_back("  of them " + line);
  }
  for (const auto& c : impl_->cell->collisions()) (c.graze ? s.grazes : s.collisions) += 1;
  s.sim_time_s = impl_->cell->Now();
  s.wall_s = impl_->cell->sim_wall_s();
  // The executed TCP speed while Collaborative, from the speed ramp's end after entering it.
  std::vector<std::pair<double, double>> intervals;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    for (std::size_t i = 0; i < impl_->states.size(); ++i) {
      if (impl_->states[i].second != spec::ModuleState::kCollaborative) continue;
      const double end = i + 1 < impl_->states.size() ? impl_->states[i + 1].first : s.sim_time_s;
      intervals.emplace_back(impl_->states[i].first + impl_->config.module.speed_ramp_s + impl_->config.module.tick_s, end);
    }
  }
  for (const auto& sample : impl_->cell->samples()) {
    for (const auto& [a, b] : intervals) {
      if (sample.t >= a && sample.t <= b) s.max_collaborative_tcp_mps = std::max(s.max_collaborative_tcp_mps, sample.tcp_speed_mps);
    }
  }
  return s;
}

}  // namespace binpick::sim
