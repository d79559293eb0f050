// What strict reading costs: binpick's FromJsonText (parse, check every key and type, validate
// every field, crsIds and boxes) against nlohmann-json's plain parse of the same text, on work
// command lists of growing length.
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>

#include <string>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/json.h"

namespace {

using namespace binpick::spec;

std::string CommandListText(int commands) {
  WorkCommandList list;
  list.list_id = 1;
  for (int i = 0; i < commands; ++i) {
    WorkCommand c;
    c.work_command_id = static_cast<WorkCommandId>(i + 1);
    c.work_type_id = 4;
    c.pick_count = 10;
    c.work_area.start = {};
    c.work_area.start.crs_id = crs::kXyzM;
    c.work_area.start.position = {0.3, -0.2, 0.0};
    c.work_area.end.crs_id = crs::kXyzM;
    c.work_area.end.position = {0.9, 0.2, 0.2 + 0.001 * i};
    c.discharge_candidates.areas = {c.work_area, c.work_area};
    c.additional_info = {{"arm", "right"}};
    list.commands.push_back(c);
  }
  return ToJsonText(list);
}

void BM_WorkCommandListRead(benchmark::State& state) {
  const std::string text = CommandListText(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    WorkCommandList list = FromJsonText<WorkCommandList>(text);
    benchmark::DoNotOptimize(list);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * text.size()));
}

void BM_WorkCommandListRead_Baseline(benchmark::State& state) {
  const std::string text = CommandListText(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    nlohmann::ordered_json json = nlohmann::ordered_json::parse(text);
    benchmark::DoNotOptimize(json);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * text.size()));
}

BENCHMARK(BM_WorkCommandListRead)->Arg(2)->Arg(64);
BENCHMARK(BM_WorkCommandListRead_Baseline)->Arg(2)->Arg(64);

}  // namespace

BENCHMARK_MAIN();
