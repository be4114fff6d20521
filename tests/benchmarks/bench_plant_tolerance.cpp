// Accuracy against cost of CVODE's integration settings (plant.integrator=cvode): the worst
// pressure error against an rtol-1e-10 reference on a harsh beating schedule
// (hard jumps to the safe state), and CVODE steps per control period in the
// pv closed loop.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "hmcl/sim/plant/bench_plant.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/units.hpp"

namespace {

using namespace hmcl;

sim::Scenario pv(std::vector<std::string> overrides = {}) {
  sim::ScenarioRequest request;
  request.name = "pv";
  request.overrides = std::move(overrides);
  return sim::load_scenario(request);
}

// 60 bpm: pressurise the LV for 0.35 s, vent it for the rest, g1 proportional
// on P1; one period in 97 jumps to the safe state.
model::GasConductances<double> harsh_schedule(int k, const model::BenchPressures<double>& p, std::mt19937& rng,
                                              const model::GasConductances<double>& g_max) {
  model::GasConductances<double> g = model::GasConductances<double>::Zero();
  const double p1_error = 101325.0 + units::mmhg_to_pa(160.0) - p[model::kBalancePressure];
  g[model::kSupplyValve] = std::clamp(3e-8 * p1_error / units::mmhg_to_pa(20.0), 0.0, 3e-8);
  if (std::fmod(k * 1e-3, 1.0) < 0.35) {
    g[model::kLvInletValve] = 1.0e-7;
  } else {
    g[model::kLvVentValve] = 3.0e-7;
  }
  if (rng() % 97 == 0) {
    g = model::GasConductances<double>::Zero();
    g[model::kLvVentValve] = g_max[model::kLvVentValve];
  }
  return g;
}

void BM_PlantTolerance(benchmark::State& state, bool restart, double rtol) {
  const auto s = pv();
  auto options = s.plant;
  options.integrator = sim::PlantIntegrator::cvode;
  options.restart_each_period = restart;
  options.relative_tolerance = rtol;
  auto tight = options;
  tight.restart_each_period = true;
  tight.relative_tolerance = 1e-10;
  double worst = 0.0;
  for (auto _ : state) {
    sim::BenchPlant plant(s.bench, options, s.initial_state());
    sim::BenchPlant reference(s.bench, tight, s.initial_state());
    std::mt19937 rng(7);
    for (int k = 0; k < 5000; ++k) {
      const auto g = harsh_schedule(k, reference.pressures(), rng, s.g_max);
      plant.advance(g, 1e-3);
      reference.advance(g, 1e-3);
      worst = std::max(worst, (plant.pressures() - reference.pressures()).cwiseAbs().maxCoeff());
    }
  }
  char tolerance[64];
  std::snprintf(tolerance, sizeof tolerance, "plant.relative_tolerance=%g", rtol);
  const auto run = sim::run_scenario(
      pv({"plant.integrator=cvode", std::string("plant.restart_each_period=") + (restart ? "true" : "false"), tolerance,
          "duration_s=10"}),
      {});
  state.counters["worst_pressure_error_mmhg"] = units::pa_to_mmhg(worst);
  state.counters["closed_loop_steps_per_period"] = double(run.plant_steps) / 10000.0;
  state.counters["closed_loop_real_time_factor"] = run.real_time_factor;
}

BENCHMARK_CAPTURE(BM_PlantTolerance, restart_rtol_1e-6, true, 1e-6)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlantTolerance, restart_rtol_1e-7, true, 1e-7)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlantTolerance, no_restart_rtol_1e-6, false, 1e-6)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlantTolerance, no_restart_rtol_1e-7, false, 1e-7)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlantTolerance, no_restart_rtol_1e-5, false, 1e-5)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
