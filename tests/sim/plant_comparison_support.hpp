// One plant integrator against the reference (CVODE at rtol 1e-10), both
// driven by the same inputs: the scenario's closed loop runs on the
// reference plant (its sensors, its core), and each period's conductances
// go to both plants. Shared by tests/sim/test_plant_integrators.cpp (which
// asserts the errors) and tests/benchmarks (which tabulates them with the
// cost).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/sim/plant/bench_plant.hpp"
#include "hmcl/sim/plant/sensor_model.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/units.hpp"

namespace hmcl::sim::testing {

inline Scenario scenario(const std::string& name, std::vector<std::string> overrides = {}) {
  ScenarioRequest request;
  request.name = name;
  request.overrides = std::move(overrides);
  return load_scenario(request);
}

inline PlantOptions reference_options(const Scenario& s) {
  PlantOptions o = s.plant;
  o.integrator = PlantIntegrator::cvode;
  o.relative_tolerance = 1e-10;
  o.restart_each_period = true;
  return o;
}

struct PlantComparison {
  double worst_pressure_error_mmhg = 0.0;  // any of the seven pressures, any period end
  double worst_v_lv_error_ml = 0.0;
  double worst_liquid_drift_ml = 0.0;      // total liquid against the start (candidate)
  long candidate_steps = 0;
  long candidate_rhs_evaluations = 0;
  long candidate_root_events = 0;
  long reference_root_events = 0;
  double candidate_wall_s = 0.0;           // the candidate's advance() calls alone
};

inline PlantComparison compare_with_reference(const Scenario& s, const PlantOptions& candidate, double duration_s) {
  const auto bench = s.plant_bench();
  BenchPlant reference(bench, reference_options(s), s.initial_state());
  BenchPlant plant(bench, candidate, s.initial_state());
  SensorModel sensors(s.sensors, s.bench.atmospheric_pressure_pa, s.seed);
  const auto drive = make_closed_loop_drive(s);
  const long periods = std::lround(duration_s / s.control_period_s);
  const double liquid0 = model::total_liquid_volume(s.initial_state());
  PlantComparison c;
  std::chrono::steady_clock::duration wall{};
  for (long k = 0; k < periods; ++k) {
    const DriveStep d = drive->step(k, sensors.sample(reference.pressures(), double(k) * s.control_period_s));
    reference.advance(d.conductances, s.control_period_s);
    const auto started = std::chrono::steady_clock::now();
    plant.advance(d.conductances, s.control_period_s);
    wall += std::chrono::steady_clock::now() - started;
    const double dp = (plant.pressures() - reference.pressures()).cwiseAbs().maxCoeff();
    const double dv = std::abs(plant.state()[model::kLvLiquidVolume] - reference.state()[model::kLvLiquidVolume]);
    const double drift = std::abs(model::total_liquid_volume(plant.state()) - liquid0);
    c.worst_pressure_error_mmhg = std::max(c.worst_pressure_error_mmhg, units::pa_to_mmhg(dp));
    c.worst_v_lv_error_ml = std::max(c.worst_v_lv_error_ml, units::m3_to_ml(dv));
    c.worst_liquid_drift_ml = std::max(c.worst_liquid_drift_ml, units::m3_to_ml(drift));
  }
  c.candidate_steps = plant.statistics().steps;
  c.candidate_rhs_evaluations = plant.statistics().rhs_evaluations;
  c.candidate_root_events = plant.statistics().root_events;
  c.reference_root_events = reference.statistics().root_events;
  c.candidate_wall_s = std::chrono::duration<double>(wall).count();
  return c;
}

// The cases of issue 14: the Table 2 scenarios, the ends of the heart-rate
// sweep, Mynard heart valves and gas-valve lag.
struct ComparisonCase {
  const char* label;
  const char* scenario;
  std::vector<std::string> overrides;
};

inline std::vector<ComparisonCase> comparison_cases() {
  return {{"pv", "pv", {}},
          {"as", "as", {}},
          {"svr", "svr", {}},
          {"hr 30 bpm", "hr", {"heart_rate_bpm=30"}},
          {"hr 120 bpm", "hr", {"heart_rate_bpm=120"}},
          {"pv, Mynard valves", "pv", {"plant.heart_valves=mynard"}},
          {"pv, gas valve lag 5 ms", "pv", {"plant.gas_valve_lag_s=0.005"}}};
}

}  // namespace hmcl::sim::testing
