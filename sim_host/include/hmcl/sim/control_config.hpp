// The controller's configuration, built from a scenario: what a bench's
// configuration slot would hold (calibration, valve map, tuning, limits).
#pragma once

#include <cmath>

#include "hmcl/control/control_step.hpp"
#include "hmcl/sim/scenario.hpp"
#include "hmcl/units.hpp"

namespace hmcl::sim {

template <typename T>
io::ValveCharacteristic<T> valve_characteristic(const ValveSettings& v) {
  io::ValveCharacteristic<T> map;
  map.current_points = static_cast<int>(v.characteristic_current_ma.size());
  map.pressure_points = static_cast<int>(v.characteristic_pressure_difference_mmhg.size());
  for (int i = 0; i < map.current_points; ++i) map.current_ma[i] = T(v.characteristic_current_ma[i]);
  for (int p = 0; p < map.pressure_points; ++p) {
    map.pressure_diff_pa[p] = T(units::mmhg_to_pa(v.characteristic_pressure_difference_mmhg[p]));
    for (int i = 0; i < map.current_points; ++i) map.fraction[p][i] = T(v.characteristic_fraction[p][i]);
  }
  return map;
}

template <typename T>
std::array<io::ValveDrive<T>, layout::kGasValveCount> valve_drives(const Scenario& s) {
  std::array<io::ValveDrive<T>, layout::kGasValveCount> drives{};
  for (int i = 0; i < layout::kGasValveCount; ++i) {
    drives[i].max_conductance_kg_per_pa_s = T(s.g_max[i]);
    drives[i].full_scale_current_ma = T(s.valves.full_scale_current_ma);
    drives[i].full_scale_code = static_cast<std::uint16_t>((1u << s.valves.dac_bits) - 1u);
  }
  return drives;
}

// Noise the EKF assumes on a channel: the sensor's Gaussian noise, the ADC's
// quantisation (LSB²/12), and the discrete model's own one-step error (an
// Euler step across a heart valve's closing; docs/control.md §6) — without
// the last, noise-free sensors make the innovation gate lock a channel out.
inline double measurement_sigma_pa(const SensorSettings& sensors, const EkfSettings& ekf) {
  const double lsb = units::mmhg_to_pa(sensors.range_max_mmhg - sensors.range_min_mmhg) /
                     double((1 << sensors.adc_bits) - 1);
  const double noise = units::mmhg_to_pa(sensors.noise_mmhg);
  const double model = units::mmhg_to_pa(ekf.model_error_mmhg);
  return std::sqrt(noise * noise + lsb * lsb / 12.0 + model * model);
}

template <typename T>
control::ControlConfig<T> control_config(const Scenario& s) {
  using units::ml_to_m3;
  using units::mmhg_to_pa;
  control::ControlConfig<T> c;
  c.bench = s.bench.cast<T>();
  c.control_period_s = T(s.control_period_s);
  const int full_scale = (1 << s.sensors.adc_bits) - 1;
  c.sensors = io::SensorCalibration<T>::uniform(T(mmhg_to_pa(s.sensors.range_min_mmhg)),
                                                T(mmhg_to_pa(s.sensors.range_max_mmhg)),
                                                static_cast<std::uint16_t>(full_scale));
  c.sensors.enabled_mask = 0;
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    if (s.sensors.enabled[ch]) c.sensors.enabled_mask = static_cast<std::uint8_t>(c.sensors.enabled_mask | (1u << ch));
  }
  c.sensor_sigma_pa.fill(T(measurement_sigma_pa(s.sensors, s.ekf)));
  c.valve_characteristic = valve_characteristic<T>(s.valves);
  c.valves = valve_drives<T>(s);
  c.cushion_conductances = model::GasConductances<T>::Zero();

  c.ekf.gas_flow_relative = T(s.ekf.gas_flow_relative);
  c.ekf.gas_flow_floor_kg_per_s = T(s.ekf.gas_flow_floor_kg_per_s);
  c.ekf.liquid_flow_m3_per_s = T(ml_to_m3(s.ekf.liquid_flow_ml_per_s));
  c.ekf.gas_mass_drift_kg_per_s = T(s.ekf.gas_mass_drift_kg_per_s);
  c.ekf.prior_liquid_m3 = {T(ml_to_m3(s.initial.lv_liquid_ml)), T(ml_to_m3(s.initial.ao_liquid_ml)),
                           T(ml_to_m3(s.initial.la_liquid_ml))};
  c.ekf.prior_liquid_sigma_m3 = T(ml_to_m3(s.ekf.prior_liquid_sigma_ml));
  c.ekf.innovation_gate_sigma = T(s.ekf.innovation_gate_sigma);
  c.ekf.path_conductance_prior_sigma = T(s.ekf.path_conductance_prior_sigma);
  c.ekf.path_conductance_walk_per_sqrt_s = T(s.ekf.path_conductance_walk_per_sqrt_s);
  c.ekf.path_conductance_min = T(s.ekf.path_conductance_min);
  c.ekf.path_conductance_max = T(s.ekf.path_conductance_max);

  c.reference.heart_rate_bpm = T(s.heart_rate_bpm);
  c.reference.v_max_m3 = T(ml_to_m3(s.v_ref_max_ml));
  c.reference.v_min_m3 = T(ml_to_m3(s.v_ref_min_ml));
  c.reference.ejection_s_per_sqrt_s = T(s.reference.ejection_s_per_sqrt_s);
  c.reference.fill_fraction_of_diastole = T(s.reference.fill_fraction_of_diastole);
  c.p1_ref_gauge_pa = T(mmhg_to_pa(s.p1_ref_mmhg));

  c.controller = s.controller == ControllerKind::paper ? control::ControllerKind::paper : control::ControllerKind::fbl;
  c.fbl = {T(s.control.fbl_a_volume), T(s.control.fbl_a_pressure), T(s.control.fbl_a_p1)};
  c.paper = {T(s.control.paper_a_e_lv), T(s.control.paper_a_e_p1),
             s.control.paper_sign_printed ? control::PaperSign::printed : control::PaperSign::corrected};

  c.safety.max_tank_gauge_pa = T(mmhg_to_pa(s.safety.max_tank_mmhg));
  c.safety.max_balance_gauge_pa = T(mmhg_to_pa(s.safety.max_balance_mmhg));
  c.safety.min_lv_volume_m3 = T(ml_to_m3(s.safety.min_lv_volume_ml));
  c.safety.max_lv_volume_m3 = T(ml_to_m3(s.safety.max_lv_volume_ml));
  c.safety.max_missing_steps = static_cast<std::uint16_t>(s.safety.max_missing_steps);
  c.safety.max_rejected_steps = static_cast<std::uint16_t>(s.safety.max_rejected_steps);
  return c;
}

}  // namespace hmcl::sim
