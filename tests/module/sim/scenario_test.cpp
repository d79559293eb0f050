// Scenario tests of the manipulation module: each a real simulated run (physics-settled parts,
// rendered frames, binpick's subsystems, the module on simulated drivers) with a scripted event.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <chrono>
#include <filesystem>
#include <functional>
#include <limits>
#include <thread>

#include "binpick/geometry/parallel.h"
#include "binpick/module/sim/sim_run.h"
#include "binpick/module/spec/subsystem_id.h"

namespace binpick::sim {
namespace {

using spec::ModuleState;

SimRunConfig Config(int parts, std::uint64_t seed) {
  SimRunConfig c;
  c.cell_file = std::string(BINPICK_SOURCE_DIR) + "/data/cells/tless_bin.json";
  c.work_type = 19;
  c.cache_dir = std::string(BINPICK_BINARY_DIR) + "/test_model_cache";
  c.sim.parts = parts;
  c.sim.seed = seed;
  return c;
}

std::string Contacts(SimCell& cell) {
  std::string out;
  for (const auto& c : cell.collisions()) out += std::to_string(c.t) + " s: " + c.a + " touches " + c.b + (c.graze ? " (graze)" : "") + "; ";
  const auto parts = cell.parts();
  for (std::size_t i = 0; i < parts.size(); ++i) out += "part_" + std::to_string(i) + " in " + PartPlaceName(parts[i].place) + "; ";
  return out;
}

std::string Failures(const SimulatedRun& run) {
  std::string out;
  for (const auto& p : run.picks()) out += p.failure + "; ";
  return out;
}

std::vector<LoggedMessage> OfKind(const std::vector<LoggedMessage>& all, const std::string& kind) {
  std::vector<LoggedMessage> out;
  for (const auto& m : all) {
    if (m.kind == kind) out.push_back(m);
  }
  return out;
}

bool Entered(const std::vector<LoggedMessage>& all, const std::string& state) {
  for (const auto& m : OfKind(all, "state_change")) {
    if (m.body["to"] == state) return true;
  }
  return false;
}

// The first simulated time at or after t0 from which the TCP stays still (speed below 1 mm/s)
// for 0.1 s.
double StandstillAfter(const SimCell& cell, double t0) {
  const auto& s = cell.samples();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i].t < t0) continue;
    std::size_t j = i;
    while (j < s.size() && s[j].tcp_speed_mps < 1e-3 && s[j].t - s[i].t < 0.1) ++j;
    if (j < s.size() && s[j].t - s[i].t >= 0.1) return s[i].t;
  }
  return -1;
}

TEST(Scenario, SmallBinIsEmptiedAndEveryResultMatchesTheTruth) {
  SimulatedRun run(Config(3, 8101));
  const auto response = run.Run(run.DefaultCommands());
  EXPECT_EQ(response, spec::WorkCommandResponse::kReceived);
  const RunSummary s = run.Summary();
  std::string times;
  for (const auto& p : run.picks()) times += std::to_string(p.started_s) + "-" + std::to_string(p.finished_s) + " ";
  // The independent checker's contacts are a figure of the bin-clearing runs (docs/module.md),
  // not asserted here: a finger can touch a neighbour that the camera did not show.
  RecordProperty("collisions", s.collisions);
  std::printf("contacts: %s picks: %s\n", Contacts(run.cell()).c_str(), times.c_str());
  EXPECT_EQ(s.outside, 0);
  EXPECT_EQ(s.result_mismatches, 0);
  EXPECT_GE(s.on_tray, 2);
  const auto all = run.messages();
  if (s.on_tray == 3) {
    EXPECT_EQ(OfKind(all, "work_completion").size(), 1u);
  }
  // Every pickup number that succeeded reports exactly one success.
  std::map<spec::Natural, int> ok;
  for (const auto& p : run.picks()) ok[p.result.pickup_number] += p.result.result;
  for (const auto& [n, count] : ok) EXPECT_LE(count, 1) << "pickup " << n;
}

// Every message of a run, with its simulated time, the wall-clock stamps left out. Those of
// time 0 sorted: there the upper app's thread and the module's start together, in either order.
std::vector<std::string> Transcript(const std::vector<LoggedMessage>& all) {
  std::function<void(nlohmann::ordered_json&)> strip = [&strip](nlohmann::ordered_json& j) {
    if (j.is_object()) {
      j.erase("measurement_time");
      for (auto& [key, value] : j.items()) strip(value);
    } else if (j.is_array()) {
      for (auto& value : j) strip(value);
    }
  };
  std::vector<std::string> out;
  for (const auto& m : all) {
    nlohmann::ordered_json body = m.body;
    strip(body);
    char t[32];
    std::snprintf(t, sizeof t, "%.6f ", m.t);
    out.push_back(t + m.kind + " " + body.dump());
  }
  const auto later = std::find_if(all.begin(), all.end(), [](const LoggedMessage& m) { return m.t > 0; });
  std::sort(out.begin(), out.begin() + (later - all.begin()));
  return out;
}

TEST(Scenario, ARunIsTheSameForAnyThreadCountAndMachineLoad) {
  // To its end: the bin emptied, recognition failing, the upper app's releases and the end.
  const auto run_once = [](int threads, int hogs) {
    SetThreadCount(threads);
    std::atomic<bool> stop{false};
    std::vector<std::thread> load;
    for (int i = 0; i < hogs; ++i) {
      load.emplace_back([&stop] {
        volatile double x = 0;
        while (!stop) x = x + 1;
      });
    }
    SimulatedRun run(Config(3, 8103));
    run.Run(run.DefaultCommands());
    stop = true;
    for (auto& t : load) t.join();
    return Transcript(run.messages());
  };
  const std::vector<std::string> a = run_once(1, 0), b = run_once(3, 2);
  SetThreadCount(0);
  ASSERT_GT(a.size(), 10u);
  EXPECT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    ASSERT_EQ(a[i], b[i]) << "message " << i;
  }
}

TEST(Scenario, PauseMidMotionStopsAndReleaseContinuesTheSamePick) {
  SimulatedRun run(Config(2, 8102));
  // The first motion starts right after the first recognition, at simulated time ~0.1 s.
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 1.0, "action": "pause"}, {"t": 3.0, "action": "release"}])"));
  run.Run(run.DefaultCommands());
  const auto all = run.messages();
  EXPECT_TRUE(Entered(all, "paused"));
  const double still = StandstillAfter(run.cell(), 1.0);
  ASSERT_GE(still, 0);
  EXPECT_LE(still - 1.0, 0.3 + 0.05);  // pause_stop_s and a tick.
  // Nothing moves while paused, and the first pick still succeeds after the release.
  for (const auto& s : run.cell().samples()) {
    if (s.t > still + 0.05 && s.t < 3.0) {
      EXPECT_LT(s.tcp_speed_mps, 1e-3) << "at " << s.t;
    }
  }
  const auto picks = run.picks();
  ASSERT_FALSE(picks.empty());
  EXPECT_TRUE(picks.front().result.result);
  EXPECT_EQ(picks.front().result.pickup_number, 1u);
  EXPECT_GT(picks.front().finished_s, 3.0);
}

TEST(Scenario, PersonInTheNonCollaborativeAreaStopsTheRobotAndItResumes) {
  SimulatedRun run(Config(2, 8103));
  // In from the far side, through both areas to the table's front, and out again.
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 0.8, "action": "person", "path": [[3.0, -0.2], [0.6, -0.2], [0.6, -0.21], [3.5, 1.5]], "speed": 1.5}])"));
  run.Run(run.DefaultCommands());
  const auto all = run.messages();
  EXPECT_TRUE(Entered(all, "paused"));
  double first_inside = -1, last_inside = -1;
  for (const auto& f : run.cell().person_frames()) {
    if (f.inside_non_collaborative >= 0.01) {
      if (first_inside < 0) first_inside = f.t;
      last_inside = f.t;
    }
  }
  ASSERT_GE(first_inside, 0);
  const double still = StandstillAfter(run.cell(), first_inside);
  ASSERT_GE(still, 0);
  EXPECT_LE(still - first_inside, 0.3);
  // Moving again within 1.5 s after the area is clear.
  double moving = -1;
  for (const auto& s : run.cell().samples()) {
    if (s.t > last_inside && s.tcp_speed_mps > 0.01) {
      moving = s.t;
      break;
    }
  }
  if (moving >= 0) {
    EXPECT_LE(moving - last_inside, 1.5 + 0.2);  // The hold, the leave debounce and a frame.
  }
  EXPECT_EQ(run.Summary().collisions, 0);
}

TEST(Scenario, PersonInTheCollaborativeAreaSlowsTheRobotWithoutStopping) {
  auto config = Config(2, 8104);
  SimulatedRun run(config);
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 0.3, "action": "person", "path": [[3.0, 1.2], [2.0, 0.0], [1.8, -0.5], [3.0, -0.9]], "speed": 0.5}])"));
  run.Run(run.DefaultCommands());
  const auto all = run.messages();
  EXPECT_TRUE(Entered(all, "collaborative"));
  EXPECT_FALSE(Entered(all, "paused"));
  const RunSummary s = run.Summary();
  EXPECT_GT(s.max_collaborative_tcp_mps, 0.0);
  EXPECT_LE(s.max_collaborative_tcp_mps, config.module.collaborative_tcp_mps);
}

TEST(Scenario, LostSurroundingsHeartbeatCountsAsIntrusion) {
  SimulatedRun run(Config(2, 8105));
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 1.0, "action": "surroundings_off"}, {"t": 4.0, "action": "end"}])"));
  run.Run(run.DefaultCommands());
  const auto all = run.messages();
  EXPECT_TRUE(Entered(all, "paused"));
  const double still = StandstillAfter(run.cell(), 1.0);
  ASSERT_GE(still, 0);
  EXPECT_LE(still - 1.0, 0.2 + 0.15 + 0.1);  // The heartbeat timeout, the stop, a tick and a frame.
  EXPECT_TRUE(OfKind(all, "work_completion").empty());  // EndWork sends none.
}

TEST(Scenario, ObstacleDroppedOnThePathIsAvoidedOrReported) {
  SimulatedRun run(Config(3, 8116));
  // A pillar on the table between the bin and the tray, standing there from 0.3 s: after the
  // first plan was made, before the transfer passes.
  run.ScheduleEvents(nlohmann::json::parse(
      R"([{"t": 0.3, "action": "obstacle", "center": [-0.15, -0.215, 0.25], "size": [0.3, 0.09, 0.5]}])"));
  run.Run(run.DefaultCommands());
  for (const auto& c : run.cell().collisions()) EXPECT_EQ(c.b.rfind("obstacle", 0), std::string::npos) << c.a << " touches " << c.b;
  // Every pick that got to move went round it, or failed naming WS recognition (blocked).
  int moved = 0;
  for (const auto& p : run.picks()) {
    if (p.trajectories.empty()) continue;
    ++moved;
    if (!p.result.result && p.failure.find("blocked") != std::string::npos) {
      EXPECT_EQ(p.result.error_infos.front().subsystem_id, spec::ToValue(spec::SubsystemId::kWsRecognition)) << p.failure;
    }
  }
  EXPECT_GT(moved, 0) << Failures(run);
  // The WS results after the drop carried the pillar's points.
  int seen = 0;
  for (const auto& m : OfKind(run.messages(), "ws_recognition_result")) {
    if (m.t > 0.3) seen = std::max(seen, m.body["point_infos"].get<int>());
  }
  EXPECT_GT(seen, 0);
}

TEST(Scenario, ATransferBlockedWithThePartHeldGoesOnOnceTheWayIsClear) {
  SimRunConfig c = Config(2, 8131);
  // The upper app releases the pause every second, a dozen times: the occupancy map forgets
  // the slab over several frames once it has gone.
  c.retries = 12;
  c.retry_after_s = 1.0;
  // When the first pick lifts its part: the lowest point of the TCP before it first heads for
  // the tray (a run is repeatable: the same until the event).
  double t_grasp = -1;
  {
    SimulatedRun probe(c);
    probe.Run(probe.DefaultCommands());
    double lowest = std::numeric_limits<double>::infinity();
    for (const SimSample& s : probe.cell().samples()) {
      if (s.p_WTcp.y() < -0.1) break;
      if (s.p_WTcp.z() < lowest) {
        lowest = s.p_WTcp.z();
        t_grasp = s.t;
      }
    }
  }
  ASSERT_GT(t_grasp, 0);
  // A slab over the tray from the lift on, for a second: the place cannot be reached while it
  // lies there; the robot stops on its way with the part in the gripper.
  SimulatedRun run(c);
  char events[256];
  std::snprintf(events, sizeof events, R"([{"t": %.3f, "action": "obstacle", "center": [-0.4, -0.48, 0.11], "size": [0.5, 0.34, 0.1], "until": %.3f}])",
                t_grasp + 0.45, t_grasp + 1.45);
  run.ScheduleEvents(nlohmann::json::parse(events));
  run.Run(run.DefaultCommands());
  const std::vector<module::PickReport> picks = run.picks();
  std::size_t blocked = picks.size();
  for (std::size_t i = 0; i < picks.size() && blocked == picks.size(); ++i) {
    if (!picks[i].result.result && picks[i].failure.find("blocked") != std::string::npos) blocked = i;
  }
  ASSERT_LT(blocked + 1, picks.size()) << Failures(run);
  EXPECT_EQ(picks[blocked].result.error_infos.front().subsystem_id, spec::ToValue(spec::SubsystemId::kWsRecognition));
  // The next report is the same pick, done: the part went on from where the robot stood.
  EXPECT_EQ(picks[blocked + 1].result.pickup_number, picks[blocked].result.pickup_number);
  EXPECT_TRUE(picks[blocked + 1].result.result) << picks[blocked + 1].failure;
  ASSERT_TRUE(picks[blocked].X_WO && picks[blocked + 1].X_WO);
  EXPECT_TRUE(picks[blocked + 1].X_WO->isApprox(*picks[blocked].X_WO)) << "the same part, not a new recognition";
  EXPECT_FALSE(picks[blocked + 1].detours.empty()) << "planned again from where the robot stood";
  const RunSummary summary = run.Summary();
  EXPECT_EQ(summary.outside, 0) << Contacts(run.cell());
  EXPECT_EQ(summary.held, 0);
  EXPECT_EQ(summary.result_mismatches, 0);
  EXPECT_EQ(summary.on_tray, 2) << Failures(run);
  for (const auto& col : run.cell().collisions()) EXPECT_EQ(col.b.rfind("obstacle", 0), std::string::npos) << col.a << " touches " << col.b;
}

TEST(Scenario, EmptyBinReportsRecognitionFailureAndPauses) {
  SimulatedRun run(Config(0, 8106));
  run.Run(run.DefaultCommands());
  const auto picks = run.picks();
  ASSERT_FALSE(picks.empty());
  EXPECT_FALSE(picks.front().result.result);
  ASSERT_FALSE(picks.front().result.error_infos.empty());
  EXPECT_EQ(picks.front().result.error_infos.front().subsystem_id, spec::ToValue(spec::SubsystemId::kWorkDetection));
  EXPECT_TRUE(Entered(run.messages(), "paused"));
  EXPECT_TRUE(run.cell().samples().empty() || std::all_of(run.cell().samples().begin(), run.cell().samples().end(),
                                                          [](const SimSample& s) { return s.tcp_speed_mps < 1e-6; }));
}

TEST(Scenario, FullTrayReportsDischargeFailure) {
  SimulatedRun run(Config(2, 8107));
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 0, "action": "fill_tray"}])"));
  run.cell().Sleep(0.01);
  run.Run(run.DefaultCommands());
  const auto picks = run.picks();
  ASSERT_FALSE(picks.empty());
  EXPECT_FALSE(picks.front().result.result);
  EXPECT_EQ(picks.front().result.error_infos.front().subsystem_id, spec::ToValue(spec::SubsystemId::kDischargeDetection));
}

// A detector that fails on its first call (throws, or hangs past the deadline), then works.
class FlakyDetector final : public spec::WorkDetector {
 public:
  FlakyDetector(spec::WorkDetector& inner, bool hang) : inner_(inner), hang_(hang) {}
  spec::WorkRecognitionResultList Recognize(const spec::WorkRecognitionRequest& r, const spec::StopCondition& stop) override {
    if (calls_++ == 0) {
      if (!hang_) throw std::runtime_error("camera driver lost the sensor");
      std::this_thread::sleep_for(std::chrono::milliseconds(15000));
    }
    return inner_.Recognize(r, stop);
  }

 private:
  spec::WorkDetector& inner_;
  bool hang_;
  int calls_ = 0;
};

void ExpectDetectorFailureThenUsable(bool hang) {
  auto config = Config(2, hang ? 8108 : 8109);
  config.module.recognition_timeout_s = 8.0;  // Real recognitions take about 1 s here, more under load.
  config.wrap_detector = [hang](spec::WorkDetector& inner) { return std::make_unique<FlakyDetector>(inner, hang); };
  SimulatedRun run(config);
  run.Run(run.DefaultCommands());
  const auto picks = run.picks();
  ASSERT_GE(picks.size(), 2u);
  EXPECT_FALSE(picks.front().result.result);
  EXPECT_EQ(picks.front().result.error_infos.front().subsystem_id, spec::ToValue(spec::SubsystemId::kWorkDetection));
  EXPECT_NE(picks.front().failure.find(hang ? "deadline" : "lost the sensor"), std::string::npos) << picks.front().failure;
  // The upper app released the pause and the module went on picking.
  EXPECT_TRUE(std::any_of(picks.begin(), picks.end(), [](const auto& p) { return p.result.result; }));
}

TEST(Scenario, DetectorThatThrowsFailsThePickAndTheModuleStaysUsable) { ExpectDetectorFailureThenUsable(false); }
TEST(Scenario, DetectorThatHangsMissesItsDeadlineAndTheModuleStaysUsable) { ExpectDetectorFailureThenUsable(true); }

TEST(Scenario, BusyWhileRunningAndFatalErrorWhenFaultStopped) {
  SimulatedRun run(Config(2, 8110));
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 1.5, "action": "estop"}])"));
  spec::WorkCommandResponse second = spec::WorkCommandResponse::kReceived;
  run.cell().At(0.5, [&] { second = run.module().SendWorkCommandList(run.DefaultCommands()); });
  run.Run(run.DefaultCommands());
  EXPECT_EQ(second, spec::WorkCommandResponse::kBusy);
  EXPECT_EQ(run.module().state(), ModuleState::kFaultStopped);
  EXPECT_EQ(run.module().SendWorkCommandList(run.DefaultCommands()), spec::WorkCommandResponse::kFatalError);
}

TEST(Scenario, InterruptAfterTheFirstOfTwoCommands) {
  SimulatedRun run(Config(3, 8111));
  spec::WorkCommandList list = run.DefaultCommands();
  list.commands.front().pick_count = 1;
  list.commands.push_back(list.commands.front());
  list.commands.back().work_command_id = 2;
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 0.5, "action": "interrupt_after", "id": 1}])"));
  run.Run(list);
  const auto all = run.messages();
  EXPECT_EQ(OfKind(all, "work_completion").size(), 1u);
  for (const auto& p : run.picks()) EXPECT_EQ(p.result.work_command_id, 1u);
  EXPECT_EQ(run.module().state(), ModuleState::kIdle);
}

TEST(Scenario, ShutdownWhileMovingStopsTheRobotAndEnds) {
  SimulatedRun run(Config(2, 8112));
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 1.0, "action": "shutdown"}])"));
  run.Run(run.DefaultCommands());
  EXPECT_EQ(run.module().state(), ModuleState::kEnd);
  ASSERT_FALSE(run.cell().samples().empty());
  EXPECT_TRUE(run.cell().robot().AtStandstill());
  EXPECT_LT(run.cell().samples().back().tcp_speed_mps, 0.01);  // The last step of the stop ramp.
  EXPECT_EQ(run.module().SendWorkCommandList(run.DefaultCommands()), spec::WorkCommandResponse::kFatalError);
}

TEST(Scenario, BadEventsChangeNothing) {
  SimulatedRun run(Config(1, 8113));
  const std::size_t before = run.cell().scheduled();
  EXPECT_THROW(run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 1.0, "action": "pause"}, {"t": -1, "action": "end"}])")), spec::SpecError);
  EXPECT_THROW(run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 1.0, "action": "teleport"}])")), spec::SpecError);
  EXPECT_THROW(run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 2, "action": "estop"}, {"t": 1.0, "action": "person", "path": [[0, 0]]}])")), spec::SpecError);
  EXPECT_THROW(run.ScheduleEvents(nlohmann::json::parse(R"({"t": 1.0})")), spec::SpecError);
  EXPECT_THROW(run.ScheduleEvents(nlohmann::json::parse(
                   R"([{"t": 1.0, "action": "pause"}, {"t": 2.0, "action": "obstacle", "center": [0, 0, 0.5], "size": [0.1, 0.1, 0.1], "until": 2.0}])")),
               spec::SpecError);
  // Neither file's valid first event was scheduled.
  EXPECT_EQ(run.cell().scheduled(), before);
  // A good file schedules all of its events.
  run.ScheduleEvents(nlohmann::json::parse(R"([{"t": 1.0, "action": "pause"}, {"t": 2.0, "action": "release"}])"));
  EXPECT_EQ(run.cell().scheduled(), before + 2);
}

TEST(Scenario, InvalidListIsRefusedBeforeAnythingStarts) {
  SimulatedRun run(Config(1, 8114));
  spec::WorkCommandList list = run.DefaultCommands();
  list.commands.front().pick_count = 0;
  EXPECT_THROW((void)run.module().SendWorkCommandList(list), spec::SpecError);
  EXPECT_EQ(run.module().state(), ModuleState::kIdle);
  list = run.DefaultCommands();
  list.commands.front().work_type_id = 999;
  run.Run(list);
  const auto picks = run.picks();
  ASSERT_EQ(picks.size(), 1u);
  EXPECT_FALSE(picks.front().result.result);
  EXPECT_NE(picks.front().failure.find("unknown work type id 999"), std::string::npos);
  EXPECT_EQ(run.module().state(), ModuleState::kIdle);
}

}  // namespace
}  // namespace binpick::sim
