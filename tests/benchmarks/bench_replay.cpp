// hmcl-replay's throughput: a 60 s pv link log (60 000 periods, 120 037
// frames, recorded with the float core) replayed with --check, no CSV: the
// file split at each 0x00, every frame decoded, every SensorSample through
// control::step<float>, every ValveCommand compared.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include "hmcl/sim/drive/link_log.hpp"
#include "hmcl/sim/drive/lockstep_drive.hpp"
#include "hmcl/sim/replay/replay.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace {

using namespace hmcl;

std::string record_pv_log() {
  const auto path = (std::filesystem::temp_directory_path() / ("hmcl-bench-replay-" + std::to_string(::getpid()) + ".log")).string();
  sim::ScenarioRequest request;
  request.name = "pv";
  request.overrides = {"core_scalar=float"};
  request.duration_s = 60.0;
  const auto scenario = sim::load_scenario(request);
  sim::LinkLogWriter log(path);
  const auto drive = sim::make_logged_host_drive(scenario, log);
  sim::run_scenario(scenario, {std::nullopt, true}, *drive);
  log.commit();
  return path;
}

void replay_pv(benchmark::State& state, bool pipelined) {
  const std::string log = record_pv_log();
  double frames = 0.0, periods = 0.0, wall = 0.0;
  for (auto _ : state) {
    const auto report = sim::replay_log(log, {.check = true, .csv_path = std::nullopt, .pipelined = pipelined});
    frames += double(report.frames);
    periods += double(report.periods);
    wall += report.wall_time_s;
  }
  std::filesystem::remove(log);
  state.counters["frames_per_s"] = frames / wall;
  state.counters["periods_per_s"] = periods / wall;
}

// As hmcl-replay runs by default: everything on one thread.
void BM_ReplayPv60s(benchmark::State& state) { replay_pv(state, false); }
// hmcl-replay --pipelined: decoding on a second thread.
void BM_ReplayPv60sPipelined(benchmark::State& state) { replay_pv(state, true); }

BENCHMARK(BM_ReplayPv60s)->Unit(benchmark::kMillisecond)->Iterations(10);
BENCHMARK(BM_ReplayPv60sPipelined)->Unit(benchmark::kMillisecond)->Iterations(10);

}  // namespace
