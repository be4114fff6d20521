// The plant integrators (plant.integrator) against CVODE at rtol 1e-10 on
// the same inputs (tests/sim/plant_comparison_support.hpp): worst pressure
// and V_LV error over 10 s of each case of issue 14, and the cost of the
// candidate's advance() per control period. tests/sim/test_plant_integrators.cpp
// asserts the errors; this only measures.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "../sim/plant_comparison_support.hpp"

namespace {

using namespace hmcl;

void BM_PlantIntegrator(benchmark::State& state, std::vector<std::string> integrator) {
  double worst_p = 0.0, worst_v = 0.0, wall = 0.0, steps = 0.0, rhs = 0.0, periods = 0.0;
  double worst_p_ideal = 0.0, worst_v_ideal = 0.0;
  for (auto _ : state) {
    for (const auto& c : sim::testing::comparison_cases()) {
      auto overrides = c.overrides;
      overrides.insert(overrides.end(), integrator.begin(), integrator.end());
      const auto s = sim::testing::scenario(c.scenario, overrides);
      const auto r = sim::testing::compare_with_reference(s, s.plant, 10.0);
      worst_p = std::max(worst_p, r.worst_pressure_error_mmhg);
      worst_v = std::max(worst_v, r.worst_v_lv_error_ml);
      if (s.plant.heart_valves == sim::HeartValveLaw::ideal) {
        worst_p_ideal = std::max(worst_p_ideal, r.worst_pressure_error_mmhg);
        worst_v_ideal = std::max(worst_v_ideal, r.worst_v_lv_error_ml);
      }
      wall += r.candidate_wall_s;
      steps += double(r.candidate_steps);
      rhs += double(r.candidate_rhs_evaluations);
      periods += 10.0 / s.control_period_s;
    }
  }
  state.counters["worst_pressure_error_mmhg"] = worst_p;
  state.counters["worst_v_lv_error_ml"] = worst_v;
  state.counters["worst_pressure_error_ideal_mmhg"] = worst_p_ideal;
  state.counters["worst_v_lv_error_ideal_ml"] = worst_v_ideal;
  state.counters["plant_us_per_period"] = 1e6 * wall / periods;
  state.counters["steps_per_period"] = steps / periods;
  state.counters["rhs_per_period"] = rhs / periods;
}

BENCHMARK_CAPTURE(BM_PlantIntegrator, rk4, std::vector<std::string>{"plant.integrator=rk4"})
    ->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlantIntegrator, rk4_4_substeps,
                  std::vector<std::string>{"plant.integrator=rk4", "plant.substeps_per_period=4"})
    ->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlantIntegrator, arkode_erk_rtol_1e-6, std::vector<std::string>{"plant.integrator=arkode_erk"})
    ->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlantIntegrator, cvode_rtol_1e-6, std::vector<std::string>{"plant.integrator=cvode"})
    ->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlantIntegrator, cvode_rtol_1e-7,
                  std::vector<std::string>{"plant.integrator=cvode", "plant.relative_tolerance=1e-7"})
    ->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
