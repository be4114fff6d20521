// Shared fixtures of the core tests: a physically sized bench (the shipped
// scenarios' values, see docs/model.md) and random states on it.
#pragma once

#include <random>

#include "hmcl/model/bench_model.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/model/tank.hpp"
#include "hmcl/units.hpp"

namespace hmcl::test {

template <typename T = double>
model::BenchParameters<T> test_bench() {
  using units::mmhg_to_pa;
  model::BenchParameters<double> b;
  b.gas_constant_j_per_kg_k = 287.05;
  b.temperature_k = 296.0;
  b.liquid_density_kg_per_m3 = 997.5;
  b.gravity_m_per_s2 = 9.81;
  b.atmospheric_pressure_pa = 101325.0;
  b.compressor_pressure_pa = 101325.0 + mmhg_to_pa(750.0);
  b.balance_tank_volume_m3 = 3.0e-3;
  b.lv = {0.30e-3, 0.002};
  b.ao = {1.10e-3, 0.005};
  b.la = {2.50e-3, 0.01};
  b.mitral_resistance_pa_s_per_m3 = 66.66e5;
  b.aortic_resistance_pa_s_per_m3 = 34.0e5;
  b.systemic_resistance_pa_s_per_m3 = 1500.0e5;
  return b.cast<T>();
}

// A state from gauge pressures (mmHg) and liquid volumes (ml).
inline model::BenchState<double> state_from(const model::BenchParameters<double>& b, double p1_mmhg,
                                            double lv_gas_mmhg, double lv_ml, double ao_gas_mmhg, double ao_ml,
                                            double la_gas_mmhg, double la_ml) {
  using units::ml_to_m3;
  using units::mmhg_to_pa;
  const double atm = b.atmospheric_pressure_pa;
  model::BenchState<double> x;
  x[model::kBalanceGasMass] = (atm + mmhg_to_pa(p1_mmhg)) * b.balance_tank_volume_m3 / b.rt();
  x[model::kLvLiquidVolume] = ml_to_m3(lv_ml);
  x[model::kAoLiquidVolume] = ml_to_m3(ao_ml);
  x[model::kLaLiquidVolume] = ml_to_m3(la_ml);
  x[model::kLvGasMass] = model::cushion_gas_mass(b, b.lv, atm + mmhg_to_pa(lv_gas_mmhg), ml_to_m3(lv_ml));
  x[model::kAoGasMass] = model::cushion_gas_mass(b, b.ao, atm + mmhg_to_pa(ao_gas_mmhg), ml_to_m3(ao_ml));
  x[model::kLaGasMass] = model::cushion_gas_mass(b, b.la, atm + mmhg_to_pa(la_gas_mmhg), ml_to_m3(la_ml));
  return x;
}

class Random {
 public:
  explicit Random(unsigned seed) : rng_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  double normal() { return normal_(rng_); }
  std::mt19937_64& engine() { return rng_; }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace hmcl::test

#include "hmcl/control/control_step.hpp"

namespace hmcl::test {

// A control configuration like the shipped pv scenario's (values from
// sim_host/scenarios/defaults.json), built without the scenario loader.
// The path conductance scales estimated as the shipped scenarios do
// (sim_host/scenarios/defaults.json: prior σ 0.3, walk 0.02/√s, [0.05, 20]).
template <typename T>
void estimate_path_conductances_as_shipped(estimation::EkfTuning<T>& t) {
  t.path_conductance_prior_sigma = T(0.3);
  t.path_conductance_walk_per_sqrt_s = T(0.02);
  t.path_conductance_min = T(0.05);
  t.path_conductance_max = T(20);
}

template <typename T = double>
control::ControlConfig<T> test_control_config() {
  using units::ml_to_m3;
  using units::mmhg_to_pa;
  control::ControlConfig<T> c;
  c.bench = test_bench<T>();
  c.control_period_s = T(1e-3);
  c.sensors = io::SensorCalibration<T>::uniform(T(0), T(mmhg_to_pa(300.0)), 4095);
  c.sensor_sigma_pa.fill(T(mmhg_to_pa(0.5)));
  auto& m = c.valve_characteristic;
  m.current_points = 3;
  m.pressure_points = 1;
  m.current_ma = {T(0), T(45), T(165)};
  m.pressure_diff_pa = {T(0)};
  m.fraction[0] = {T(0), T(0), T(1)};
  const T g_max[7] = {T(3e-8), T(2e-7), T(6e-7), T(1e-7), T(1e-7), T(1e-7), T(1e-7)};
  for (int i = 0; i < 7; ++i) c.valves[i] = {g_max[i], T(165), 4095};
  c.ekf.gas_flow_relative = T(0.1);
  c.ekf.gas_flow_floor_kg_per_s = T(1e-7);
  c.ekf.liquid_flow_m3_per_s = T(ml_to_m3(1.0));
  c.ekf.gas_mass_drift_kg_per_s = T(1e-8);
  c.ekf.prior_liquid_m3 = {T(ml_to_m3(118.6)), T(ml_to_m3(300.0)), T(ml_to_m3(500.0))};
  c.ekf.prior_liquid_sigma_m3 = T(ml_to_m3(20.0));
  c.ekf.innovation_gate_sigma = T(6);
  estimate_path_conductances_as_shipped(c.ekf);
  c.reference = {T(60), T(ml_to_m3(118.56)), T(ml_to_m3(50.04)), T(0.3), T(0.7)};
  c.p1_ref_gauge_pa = T(mmhg_to_pa(160.0));
  c.fbl = {T(0.9), T(0.5), T(0.9)};
  c.paper = {T(0.9), T(0.9), control::PaperSign::printed};
  c.safety.max_tank_gauge_pa = T(mmhg_to_pa(250.0));
  c.safety.max_balance_gauge_pa = T(mmhg_to_pa(280.0));
  c.safety.min_lv_volume_m3 = T(ml_to_m3(10.0));
  c.safety.max_lv_volume_m3 = T(ml_to_m3(280.0));
  c.safety.max_missing_steps = 20;
  c.safety.max_rejected_steps = 50;
  return c;
}

// The ADC sample a state gives, with no noise.
template <typename T>
io::SensorSample sample_of(const control::ControlConfig<T>& c, const model::BenchState<double>& x) {
  const auto b = c.bench.template cast<double>();
  const auto p = model::bench_pressures(b, x);
  io::SensorSample s;
  s.valid_mask = layout::kAllChannelsMask;
  for (int ch = 0; ch < 7; ++ch) s.counts[ch] = c.sensors.counts(ch, T(p[ch] - b.atmospheric_pressure_pa));
  return s;
}

// Supervisor limits the checks under test reach first: tank limits and a
// volume window nothing in those tests comes near, the shipped counters.
inline safety::SafetyLimits<double> wide_safety_limits() {
  safety::SafetyLimits<double> l;
  l.max_tank_gauge_pa = 1e6;
  l.max_balance_gauge_pa = 1e6;
  l.min_lv_volume_m3 = 0.0;
  l.max_lv_volume_m3 = 1.0;
  l.max_missing_steps = 20;
  l.max_rejected_steps = 50;
  return l;
}

// One sample of a still bench as the supervisor sees it: every channel
// fitted and read (at 0 gauge, the pv bench's codes at rest), heads of
// full tanks as the test bench's.
inline safety::SupervisorInputs<double> still_supervisor_inputs() {
  safety::SupervisorInputs<double> in;
  in.measured_gauge_pa.setZero();
  in.usable_mask = in.enabled_mask = 0x7F;
  in.lv_volume_estimate_m3 = 1e-4;
  in.full_head_pa = {1467.0, 2152.0, 2447.0};
  in.counts = {2184, 109, 169, 955, 1016, 246, 296};
  return in;
}

}  // namespace hmcl::test
