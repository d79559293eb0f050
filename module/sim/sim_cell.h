#pragma once
/// @file
/// The simulated cell the manipulation module runs in: the part world as the truth, the robot
/// and gripper drivers in simulated time, the sensors that render the world through the Embree
/// depth sensor, scripted events, and the independent collision checker.
///
/// Time: the cell is the module's Clock. Simulated time passes only while the module waits
/// (Sleep): each step of `dt_s` moves the robot along its trajectory (time-scaled for stops and
/// speed changes), runs the events that are due, renders the area camera for surroundings
/// recognition at its rate and the WS camera at its rate, and checks every executed state
/// (1 mm TCP steps) against the true world. Compute (recognition, planning) takes no simulated
/// time; its wall time is reported beside. With `realtime`, each step also waits for the wall
/// clock to catch up.
///
/// The truth: a grasp holds only if the gripper at the robot's actual TCP pose holds the part
/// at its true pose (evaluation::GraspEvaluator); the held part moves with the flange; a released
/// part falls and settles (Bullet) among the tray's parts; when a part has left the bin the rest
/// of the pile settles again before the next frame of the bin camera.
///
/// What the cameras see: the bin camera the bin and its parts, the tray camera the tray and its
/// parts, the WS camera the table and everything on it, dropped obstacles and the person; the
/// area camera the floor, the cell and the person. The robot is not rendered: work detection
/// is asked with the arm clear of the bin (after each place), and the monitored areas lie
/// outside the arm's reach.

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/datasets/depth_sensor.h"
#include "binpick/datasets/person.h"
#include "binpick/module/core/drivers.h"
#include "binpick/module/spec/types.h"
#include "binpick/subsystems/discharge_detection.h"
#include "binpick/subsystems/surroundings_recognition.h"
#include "binpick/subsystems/work_detector.h"
#include "binpick/subsystems/ws_recognition.h"
#include "binpick/planning/cell.h"

namespace binpick::sim {

struct SimOptions {
  std::uint64_t seed = 1;          ///< The pile and the sensors' noise.
  int parts = 25;                  ///< In the bin at the start.
  double dt_s = 0.004;             ///< Simulation step, s.
  bool realtime = false;           ///< Pace simulated time to the wall clock.
  double surroundings_hz = 30;     ///< Area camera frame rate.
  double ws_hz = 2;                ///< WS camera frame rate.
  bool artefacts = true;           ///< Realistic sensor artefacts (SensorArtefacts::Typical).
  double audit_step_m = 0.001;     ///< TCP step of the independent collision check, m.
  double floor_z_m = -0.75;        ///< The floor people walk on (the table top is z = 0), m.
  void Validate() const;
};

/// Where a part of the world is.
enum class PartPlace { kBin, kHeld, kTray, kOutside };
std::string PartPlaceName(PartPlace place);

struct SimPart {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  PartPlace place = PartPlace::kBin;
};

/// One executed state, for reports and speed checks.
struct SimSample {
  double t = 0;
  Eigen::VectorXd q;
  Eigen::Vector3d p_WTcp = Eigen::Vector3d::Zero();
  double tcp_speed_mps = 0;  ///< Since the previous sample.
};

/// A contact the independent checker found.
struct SimCollision {
  double t = 0;
  std::string a, b;
  /// The held part against a part it lay against when grasped, or a suction cup's lip on the
  /// part it then held.
  bool graze = false;
};

/// One surroundings frame's truth: the share of the person inside each monitored area.
struct SimPersonFrame {
  double t = 0;
  double inside_non_collaborative = 0, inside_collaborative = 0;
};

class SimCell final : public module::Clock {
 public:
  /// Settles the pile, learns the area camera's background. Throws spec::SpecError for bad
  /// options, geometry::GeometryError for unreadable meshes.
  SimCell(planning::PlanningCell cell, geometry::TriangleMesh part, SimOptions options = {});
  ~SimCell() override;
  SimCell(const SimCell&) = delete;
  SimCell& operator=(const SimCell&) = delete;

  // The clock.
  [[nodiscard]] double Now() const override;
  void Sleep(double seconds) override;

  // The drivers and sensors the composition root hands to the module and subsystems.
  [[nodiscard]] module::RobotDriver& robot();
  [[nodiscard]] module::GripperDriver& gripper();
  [[nodiscard]] sensor::DepthSource& bin_camera();
  [[nodiscard]] sensor::DepthSource& tray_camera();
  [[nodiscard]] subsystems::IntrusionDetector& surroundings();
  [[nodiscard]] subsystems::WsRecognizer& ws();
  [[nodiscard]] const Eigen::Isometry3d& X_W_bin_camera() const;
  [[nodiscard]] const Eigen::Isometry3d& X_W_tray_camera() const;
  [[nodiscard]] const Eigen::Isometry3d& X_W_ws_camera() const;
  /// The monitored areas: the non-collaborative zone in front of the table, the
  /// collaborative zone beyond it (world boxes, floor to 2 m).
  [[nodiscard]] spec::AreaSettingList MonitoringAreas() const;
  /// The work area (the bin's inside up to its rim) and the discharge area (the tray's), world.
  [[nodiscard]] spec::Area3D BinArea() const;
  [[nodiscard]] spec::Area3D TrayArea() const;
  [[nodiscard]] const planning::PlanningCell& cell() const;
  [[nodiscard]] const geometry::TriangleMesh& part() const;
  [[nodiscard]] std::shared_ptr<const geometry::TriangleMesh> part_ptr() const;

  /// Called on the stepping thread before each step of simulated time (nullptr: none). The run
  /// delivers the module's pending state changes there, so that listeners see each change at
  /// the simulated time it happened, in every run.
  void SetSync(std::function<void()> hook);

  // Scripted events (simulated time).
  /// Runs `action` on the module's thread once simulated time reaches `t`.
  void At(double t, std::function<void()> action);
  /// Scripted actions not yet run plus people added (what a schedule has changed).
  [[nodiscard]] std::size_t scheduled() const;
  /// A person walking from simulated time `start_s`.
  void AddPerson(datasets::WalkingPerson person, double start_s);
  /// A box dropped into the cell at `t` (centre and edge lengths, world, m), taken away at
  /// `until` (never when infinite).
  void AddObstacle(double t, const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                   double until = std::numeric_limits<double>::infinity());
  /// The area camera stops (from `t`): no more surroundings results.
  void StopSurroundings(double t);
  /// The robot stops following at `t` (an e-stop).
  void EmergencyStop(double t);
  /// Fills the tray with boxes (a full tray: discharge detection finds no place).
  void FillTray();

  // The truth and what the checker saw.
  /// (Released parts still falling are settled first.)
  [[nodiscard]] std::vector<SimPart> parts();
  [[nodiscard]] const std::vector<SimSample>& samples() const;
  [[nodiscard]] const std::vector<SimCollision>& collisions() const;
  [[nodiscard]] const std::vector<SimPersonFrame>& person_frames() const;
  /// Parts released outside the tray so far.
  [[nodiscard]] int dropped_outside() const;
  /// The last frame the bin camera captured (for overlays).
  [[nodiscard]] sensor::StampedDepthFrame last_bin_frame() const;
  /// Wall seconds spent simulating (stepping, rendering, physics, checking).
  [[nodiscard]] double sim_wall_s() const;
  /// Wall milliseconds the last bin (tray) camera capture spent simulating: the pile settling
  /// and the rendering. A real sensor delivers its frame without them; compute figures leave
  /// them out.
  [[nodiscard]] double last_bin_capture_ms() const;
  [[nodiscard]] double last_tray_capture_ms() const;

  struct Impl;  ///< The world and its state (sim_cell.cpp); public for the drivers' classes.

 private:
  struct Drivers;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<Drivers> drivers_;
};

}  // namespace binpick::sim
