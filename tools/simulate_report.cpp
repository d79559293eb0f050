#include "tools/simulate_report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "binpick/datasets/visualize.h"
#include "binpick/module/spec/crs.h"
#include "binpick/geometry/errors.h"

namespace binpick::tools {
namespace {

namespace fs = std::filesystem;

std::ofstream Open(const fs::path& path) {
  std::ofstream out(path);
  if (!out) throw geometry::GeometryError(path.string(), "cannot be written");
  return out;
}

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

const char* StateColour(const std::string& state) {
  static const std::map<std::string, const char*> colours = {
      {"idle", "#bbbbbb"}, {"preparing", "#9ecae1"}, {"non_collaborative", "#74c476"}, {"collaborative", "#fdae6b"},
      {"paused", "#fb6a4a"}, {"fault_stopped", "#800000"}, {"shutting_down", "#756bb1"}, {"end", "#444444"}};
  const auto it = colours.find(state);
  return it == colours.end() ? "#dddddd" : it->second;
}

std::string SummaryTable(const sim::RunSummary& s) {
  std::ostringstream h;
  char row[256];
  h << "<table>\n";
  const auto add = [&](const char* k, const std::string& v) { h << "<tr><th>" << k << "</th><td>" << Escape(v) << "</td></tr>\n"; };
  add("parts in the bin at the start", std::to_string(s.parts));
  std::snprintf(row, sizeof row, "%d (%.1f%%)", s.on_tray, 100.0 * s.on_tray / std::max(1, s.parts));
  add("on the tray", row);
  add("left in the bin", std::to_string(s.in_bin));
  add("dropped outside the tray", std::to_string(s.outside));
  add("attempts / successes", std::to_string(s.attempts) + " / " + std::to_string(s.successes));
  add("collisions found by the independent checker", std::to_string(s.collisions));
  add("grazes (held part against a part it lay against)", std::to_string(s.grazes));
  add("work results that disagree with the truth", std::to_string(s.result_mismatches));
  std::snprintf(row, sizeof row, "%.0f ms", Median(s.compute_ms));
  add("compute per pick, median (recognition + discharge + planning, wall, the simulated sensors' own work left out)", row);
  std::snprintf(row, sizeof row, "%.2f s", Median(s.cycle_s));
  add("simulated cycle time per pick, median", row);
  std::snprintf(row, sizeof row, "%.1f s (simulation %.1f s wall)", s.sim_time_s, s.wall_s);
  add("simulated time", row);
  if (s.max_collaborative_tcp_mps > 0) {
    std::snprintf(row, sizeof row, "%.3f m/s", s.max_collaborative_tcp_mps);
    add("largest executed TCP speed in collaborative", row);
  }
  for (const auto& w : s.left_why) add("why parts are left", w);
  h << "</table>\n";
  return h.str();
}

const char* kStyle =
    "<style>body{font-family:sans-serif;margin:20px;color:#222}table{border-collapse:collapse}"
    "th,td{border:1px solid #ccc;padding:3px 8px;text-align:left;font-size:13px}th{background:#f4f4f4}"
    ".picks{display:flex;flex-wrap:wrap;gap:10px}.pick{width:330px;font-size:12px}.pick img{width:320px}"
    ".ok{color:#1a7f37}.bad{color:#b00020}code{font-size:11px;word-break:break-all}</style>\n";

}  // namespace

BinReport WriteRunFolder(const std::string& dir_text, sim::SimulatedRun& run, const sim::RunSummary& summary,
                         const sim::SimRunConfig& config) {
  const fs::path dir(dir_text);
  std::error_code ec;
  fs::create_directories(dir / "picks", ec);
  if (ec) throw geometry::GeometryError(dir_text, "cannot be created: " + ec.message());
  const std::vector<sim::LoggedMessage> messages = run.messages();
  const std::vector<module::PickReport> picks = run.picks();
  const std::vector<double> compute = run.compute_ms();
  {
    std::ofstream out = Open(dir / "messages.jsonl");
    for (const auto& m : messages) {
      nlohmann::ordered_json line;
      line["t"] = m.t;
      line["kind"] = m.kind;
      line["message"] = m.body;
      out << line.dump() << "\n";
    }
  }
  {
    nlohmann::ordered_json j;
    j["seed"] = config.sim.seed;
    j["work_type"] = run.work_type();
    j["gripper"] = run.gripper();
    j["parts"] = summary.parts;
    j["on_tray"] = summary.on_tray;
    j["in_bin"] = summary.in_bin;
    j["outside"] = summary.outside;
    j["attempts"] = summary.attempts;
    j["successes"] = summary.successes;
    j["collisions"] = summary.collisions;
    j["grazes"] = summary.grazes;
    j["result_mismatches"] = summary.result_mismatches;
    j["compute_ms"] = summary.compute_ms;
    j["cycle_s"] = summary.cycle_s;
    nlohmann::ordered_json per_pick = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < picks.size(); ++i) {
      const module::PickReport& p = picks[i];
      nlohmann::ordered_json one;
      one["pickup_number"] = p.result.pickup_number;
      one["result"] = p.result.result;
      one["started_s"] = p.started_s;
      one["finished_s"] = p.finished_s;
      one["recognition_ms"] = p.recognition_ms;
      one["discharge_ms"] = p.discharge_ms;
      one["planning_ms"] = p.planning_ms;
      one["compute_ms"] = i < compute.size() ? compute[i] : 0.0;
      one["candidates"] = p.candidates;
      one["tried"] = p.tried;
      nlohmann::ordered_json stages = nlohmann::ordered_json::object();
      for (const auto& [name, d] : p.stage_s) stages[name] = d;
      one["stage_s"] = stages;
      one["detours"] = p.detours;
      one["failure"] = p.failure;
      per_pick.push_back(one);
    }
    j["picks"] = per_pick;
    j["left_why"] = summary.left_why;
    j["left_judged_on_truth"] = {{"beyond_gripper", summary.left.beyond_gripper},
                                 {"graspable_reported", summary.left.graspable_reported},
                                 {"graspable_unreported", summary.left.graspable_unreported}};
    j["sim_time_s"] = summary.sim_time_s;
    nlohmann::ordered_json contacts = nlohmann::ordered_json::array();
    for (const auto& c : run.cell().collisions()) contacts.push_back({{"t", c.t}, {"a", c.a}, {"b", c.b}, {"graze", c.graze}});
    j["contacts"] = contacts;
    nlohmann::ordered_json people = nlohmann::ordered_json::array();
    for (const auto& f : run.cell().person_frames()) {
      people.push_back({{"t", f.t}, {"inside_non_collaborative", f.inside_non_collaborative}, {"inside_collaborative", f.inside_collaborative}});
    }
    j["person_frames"] = people;
    j["max_collaborative_tcp_mps"] = summary.max_collaborative_tcp_mps;
    Open(dir / "summary.json") << j.dump(2) << "\n";
  }
  // Each pick's recognition frame with the part it went for.
  const std::vector<sensor::StampedDepthFrame> frames = run.recognition_frames();
  std::vector<std::string> images(picks.size());
  std::size_t frame = 0;
  for (std::size_t i = 0; i < picks.size(); ++i) {
    if (picks[i].recognition_ms <= 0) continue;  // Failed before recognising.
    if (frame >= frames.size()) break;
    const sensor::StampedDepthFrame& f = frames[frame++];
    std::vector<datasets::OverlayItem> items;
    if (picks[i].X_WO) items.push_back({f.X_WS.inverse() * *picks[i].X_WO, picks[i].result.result ? "picked" : "failed", {}});
    char name[32];
    std::snprintf(name, sizeof name, "pick_%03zu.png", i + 1);
    datasets::WriteDetectionOverlay((dir / "picks" / name).string(), f.depth, f.K, run.part(), items);
    images[i] = std::string("picks/") + name;
  }
  // The cell at the end, as its cameras see it: the bin with what is left, the tray with what
  // was placed.
  std::vector<std::pair<std::string, std::string>> end_views;
  for (const auto& [name, camera] : {std::pair<const char*, sensor::DepthSource*>{"bin_end.png", &run.cell().bin_camera()},
                                     std::pair<const char*, sensor::DepthSource*>{"tray_end.png", &run.cell().tray_camera()}}) {
    const sensor::StampedDepthFrame f = camera->Capture({});
    datasets::WriteDetectionOverlay((dir / name).string(), f.depth, f.K, run.part(), {});
    end_views.emplace_back(name, std::string(name) == "bin_end.png" ? "the bin" : "the tray");
  }
  // The timeline: state bands and pick marks.
  double end = std::max(summary.sim_time_s, 1e-3);
  const double width = 1100, left = 10;
  std::ostringstream svg;
  svg << "<svg width=\"" << width + 20 << "\" height=\"90\" xmlns=\"http://www.w3.org/2000/svg\">\n";
  std::vector<std::pair<double, std::string>> states;
  for (const auto& m : messages) {
    if (m.kind == "state_change") states.emplace_back(m.t, m.body["to"].get<std::string>());
  }
  for (std::size_t i = 0; i < states.size(); ++i) {
    const double t0 = states[i].first, t1 = i + 1 < states.size() ? states[i + 1].first : end;
    svg << "<rect x=\"" << left + width * t0 / end << "\" y=\"10\" width=\"" << std::max(1.0, width * (t1 - t0) / end)
        << "\" height=\"25\" fill=\"" << StateColour(states[i].second) << "\"><title>" << states[i].second << " from "
        << t0 << " s</title></rect>\n";
  }
  for (const auto& p : picks) {
    const double x = left + width * p.finished_s / end;
    svg << "<line x1=\"" << x << "\" y1=\"40\" x2=\"" << x << "\" y2=\"60\" stroke=\"" << (p.result.result ? "#1a7f37" : "#b00020")
        << "\" stroke-width=\"2\"><title>pick " << p.result.pickup_number << (p.result.result ? " ok" : " failed") << "</title></line>\n";
  }
  svg << "<text x=\"" << left << "\" y=\"80\" font-size=\"12\">0 s</text><text x=\"" << left + width - 60
      << "\" y=\"80\" font-size=\"12\">" << static_cast<int>(end) << " s</text>\n</svg>\n";
  std::ostringstream legend;
  for (const char* s : {"preparing", "non_collaborative", "collaborative", "paused", "idle"}) {
    legend << "<span style=\"background:" << StateColour(s) << ";padding:1px 6px;margin-right:6px\">" << s << "</span>";
  }
  std::ofstream html = Open(dir / "report.html");
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>binpick simulate: seed " << config.sim.seed << "</title>\n"
       << kStyle << "</head><body>\n<h1>binpick simulate</h1>\n<p>Cell " << Escape(config.cell_file) << ", seed " << config.sim.seed
       << ", " << summary.parts << " parts. Every spec message: <a href=\"messages.jsonl\">messages.jsonl</a>.</p>\n"
       << "<h2>Summary</h2>\n" << SummaryTable(summary) << "<h2>Timeline</h2>\n<p>" << legend.str()
       << " green marks: picks that succeeded, red: failed.</p>\n" << svg.str() << "<h2>The cell at the end</h2>\n<div class=\"picks\">\n";
  for (const auto& [file, what] : end_views) {
    html << "<div class=\"pick\"><img src=\"" << file << "\" alt=\"" << what << " at the end\"><div>" << what << ", seen by its camera after the last pick</div></div>\n";
  }
  html << "</div>\n<h2>Picks</h2>\n<div class=\"picks\">\n";
  for (std::size_t i = 0; i < picks.size(); ++i) {
    const auto& p = picks[i];
    char caption[160];
    std::snprintf(caption, sizeof caption, "pick %zu (command %llu, pickup %llu): <b class=\"%s\">%s</b>, cycle %.2f s, compute %.0f ms",
                  i + 1, static_cast<unsigned long long>(p.result.work_command_id), static_cast<unsigned long long>(p.result.pickup_number),
                  p.result.result ? "ok" : "bad", p.result.result ? "ok" : "failed", p.finished_s - p.started_s,
                  i < compute.size() ? compute[i] : 0.0);
    html << "<div class=\"pick\">" << (images[i].empty() ? "" : "<img src=\"" + images[i] + "\" alt=\"pick " + std::to_string(i + 1) + "\">")
         << "<div>" << caption << "</div>" << (p.failure.empty() ? "" : "<div class=\"bad\">" + Escape(p.failure) + "</div>") << "</div>\n";
  }
  html << "</div>\n</body></html>\n";
  return {dir_text, config.sim.seed, summary};
}

void WriteIndex(const std::string& out, const std::vector<BinReport>& bins) {
  std::ofstream html = Open(fs::path(out) / "report.html");
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>binpick simulate</title>\n" << kStyle
       << "</head><body>\n<h1>binpick simulate: " << bins.size() << " bins</h1>\n<table><tr><th>bin</th><th>seed</th><th>on the tray</th>"
       << "<th>left</th><th>outside</th><th>collisions</th><th>median compute</th><th>median cycle</th></tr>\n";
  for (const auto& b : bins) {
    const std::string rel = fs::path(b.dir).filename().string();
    char row[300];
    std::snprintf(row, sizeof row, "<td>%llu</td><td>%d / %d</td><td>%d</td><td>%d</td><td>%d</td><td>%.0f ms</td><td>%.2f s</td>",
                  static_cast<unsigned long long>(b.seed), b.summary.on_tray, b.summary.parts, b.summary.in_bin, b.summary.outside,
                  b.summary.collisions, Median(b.summary.compute_ms), Median(b.summary.cycle_s));
    html << "<tr><td><a href=\"" << rel << "/report.html\">" << rel << "</a></td>" << row << "</tr>\n";
  }
  html << "</table>\n</body></html>\n";
}

}  // namespace binpick::tools
