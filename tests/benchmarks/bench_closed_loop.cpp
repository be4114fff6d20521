// Real-time factor of whole runs on one core: simulated seconds per wall
// second of `hmcl-sim --scenario pv --duration 60` without output files.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <unistd.h>

#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

#include <optional>
#include <string>

namespace {

using namespace hmcl;

void run_pv(benchmark::State& state, std::vector<std::string> overrides, bool csv = false) {
  sim::ScenarioRequest request;
  request.name = "pv";
  request.overrides = std::move(overrides);
  request.duration_s = 60.0;
  const auto s = sim::load_scenario(request);
  double simulated = 0.0, wall = 0.0;
  long plant_steps = 0;
  const auto csv_path =
      (std::filesystem::temp_directory_path() / ("hmcl-bench-" + std::to_string(::getpid()) + ".csv")).string();
  for (auto _ : state) {
    const auto r = sim::run_scenario(s, {csv ? std::optional<std::string>(csv_path) : std::nullopt});
    simulated += r.sim_time_s;
    wall += r.wall_time_s;
    plant_steps = r.plant_steps;
  }
  if (csv) std::filesystem::remove(csv_path);
  state.counters["real_time_factor"] = simulated / wall;
  state.counters["plant_steps_per_period"] = double(plant_steps) / (60.0 / s.control_period_s);
}

// The default plant (rk4) and, in the same run, the CVODE plant it replaced.
void BM_ClosedLoopPv60s(benchmark::State& state) { run_pv(state, {}); }
void BM_ClosedLoopPv60sCvode(benchmark::State& state) { run_pv(state, {"plant.integrator=cvode"}); }
void BM_ClosedLoopPv60sArkodeErk(benchmark::State& state) { run_pv(state, {"plant.integrator=arkode_erk"}); }
void BM_ClosedLoopPv60sFloatCore(benchmark::State& state) { run_pv(state, {"core_scalar=float"}); }
void BM_ClosedLoopPv60sCsv(benchmark::State& state) { run_pv(state, {}, true); }
void BM_ClosedLoopPv60sCvodeCsv(benchmark::State& state) { run_pv(state, {"plant.integrator=cvode"}, true); }
void BM_OpenLoopPv60s(benchmark::State& state) { run_pv(state, {"drive=open_loop"}); }
void BM_OpenLoopPv60sCvode(benchmark::State& state) { run_pv(state, {"drive=open_loop", "plant.integrator=cvode"}); }

BENCHMARK(BM_ClosedLoopPv60s)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ClosedLoopPv60sCvode)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ClosedLoopPv60sArkodeErk)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ClosedLoopPv60sFloatCore)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ClosedLoopPv60sCsv)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ClosedLoopPv60sCvodeCsv)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_OpenLoopPv60s)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_OpenLoopPv60sCvode)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
