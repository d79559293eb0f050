#pragma once
/// @file
/// A whole simulated run: the simulated cell, binpick's subsystems on its sensors (work
/// detection with grasps, discharge detection, WS and surroundings recognition), the
/// manipulation module on its drivers, and a scripted upper app. Every spec message between
/// them is logged in order with its simulated time. `binpick simulate` and the scenario tests
/// are built on it.
///
/// The upper app: sends the work command list; when the module pauses after a failed pick
/// (nothing found, nothing reachable, no place) it releases the pause after `retry_after_s`,
/// at most `retries` times in a row without a success between, then ends the work.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "binpick/module/core/manipulation_module.h"
#include "binpick/module/sim/left_parts.h"
#include "binpick/module/sim/sim_cell.h"
#include "binpick/geometry/errors.h"

namespace binpick::sim {

struct SimRunConfig {
  std::string cell_file;            ///< The cell: robot, gripper, bin, tray, work types.
  std::string part_mesh;            ///< Instead of the cell's work type: any mesh.
  geometry::LengthUnit unit = geometry::LengthUnit::kMillimetre;
  spec::WorkTypeId work_type = 0;   ///< The cell's work type (0: its first); the id with part_mesh.
  std::string gripper;              ///< One of the cell's grippers (empty: the work type's, else the robot's).
  std::string cache_dir;            ///< Pose model cache (empty: none).
  SimOptions sim;
  /// The module's options; work detection's deadline is 30 s here, as the simulated bin
  /// camera's capture settles the pile and renders inside the call.
  module::ModuleOptions module = [] {
    module::ModuleOptions o;
    o.recognition_timeout_s = 30;
    return o;
  }();
  /// Work detection reports this many parts (its most confident poses), ranked by
  /// graspability. A longer list holds more graspable parts, at a grasp check each.
  int detector_results = 10;
  int retries = 2;                  ///< Upper app: pause releases after failures in a row.
  double retry_after_s = 0.5;
  /// Wraps the work detector (tests: one that throws or hangs); identity when empty.
  std::function<std::unique_ptr<spec::WorkDetector>(spec::WorkDetector&)> wrap_detector;
};

/// One spec message as it passed, with the simulated time.
struct LoggedMessage {
  double t = 0;
  std::string kind;  ///< "work_command_list", "work_result", "state_change", "work_recognition_request", ...
  nlohmann::ordered_json body;
};

/// What a run did, for the summary and the report.
struct RunSummary {
  int parts = 0;            ///< In the bin at the start.
  int attempts = 0, successes = 0;
  int on_tray = 0, in_bin = 0, outside = 0, held = 0;
  int collisions = 0, grazes = 0;
  /// Results true whose part did not reach the tray, and false ones whose part did.
  int result_mismatches = 0;
  std::vector<std::string> left_why;  ///< Why the parts left in the bin are there.
  LeftParts left;                     ///< The same judged on the truth (left_parts.h).
  /// Per successful pick: recognition + discharge + planning, wall, less the simulated
  /// sensors' own work (the pile settling, rendering).
  std::vector<double> compute_ms;
  std::vector<double> cycle_s;        ///< Per successful pick: simulated time from its start.
  double sim_time_s = 0, wall_s = 0;
  double max_collaborative_tcp_mps = 0;  ///< Executed, while Collaborative (after the ramp).
};

class SimulatedRun {
 public:
  /// Builds the cell and everything on it. Throws spec::SpecError for a bad configuration,
  /// geometry::GeometryError for an unreadable file.
  explicit SimulatedRun(SimRunConfig config);
  ~SimulatedRun();

  [[nodiscard]] SimCell& cell();
  [[nodiscard]] module::Module& module();
  [[nodiscard]] spec::WorkTypeId work_type() const;
  /// The name of the gripper the robot carries in this run.
  [[nodiscard]] const std::string& gripper() const;

  /// One command that empties the bin: pick as many parts as lie in it, from the bin's inside
  /// to the tray.
  [[nodiscard]] spec::WorkCommandList DefaultCommands() const;
  /// Reads a work command list file (JSON, spec 3.2.1.12). Throws spec::SpecError naming the
  /// bad field.
  static spec::WorkCommandList ReadCommands(const std::string& path);
  /// Schedules the events of a JSON events file (binpick simulate --events; docs/module.md):
  /// an array of {"t": s, "action": "pause"|"release"|"interrupt_after"|"end"|
  /// "collaboration_start"|"collaboration_end"|"shutdown"|"person"|"obstacle"|
  /// "surroundings_off"|"estop"|"fill_tray", ...}. Throws spec::SpecError naming the bad entry.
  void ScheduleEvents(const nlohmann::json& events, const std::string& where = "events");

  /// Sends the list and waits until the module is idle again (or fault-stopped, or shut down).
  /// Returns the module's response to the list.
  spec::WorkCommandResponse Run(const spec::WorkCommandList& list);

  /// Called with each work result, as it comes (on the module's thread), with its compute time
  /// (ms, as in RunSummary::compute_ms).
  void OnResult(std::function<void(const module::PickReport&, double compute_ms)> callback);
  /// Each pick's compute time (ms, as in RunSummary::compute_ms), in the order of picks().
  [[nodiscard]] std::vector<double> compute_ms() const;

  [[nodiscard]] std::vector<LoggedMessage> messages() const;
  [[nodiscard]] std::vector<module::PickReport> picks() const;
  [[nodiscard]] RunSummary Summary() const;
  /// The bin camera's frame of each pick's recognition (by pick index), for overlays.
  [[nodiscard]] std::vector<sensor::StampedDepthFrame> recognition_frames() const;
  [[nodiscard]] const geometry::TriangleMesh& part() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::sim
