// The controller's configuration, built from a scenario: what a bench's
// configuration slot would hold (calibration, valve map, tuning, limits).
#pragma once

#include <cmath>
#include <type_traits>

#include "hmcl/config/visit_fields.hpp"
#include "hmcl/control/control_config.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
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
inline double adc_step_pa(const SensorSettings& sensors) {
  return units::mmhg_to_pa(sensors.range_max_mmhg - sensors.range_min_mmhg) / double((1 << sensors.adc_bits) - 1);
}

inline double measurement_sigma_pa(const SensorSettings& sensors) {
  const double lsb = adc_step_pa(sensors);
  const double noise = units::mmhg_to_pa(sensors.noise_mmhg);
  const double model = units::mmhg_to_pa(sensors.model_error_mmhg);
  return std::sqrt(noise * noise + lsb * lsb / 12.0 + model * model);
}

template <typename T>
control::ControlConfig<T> control_config(const Scenario& s) {
  using units::ml_to_m3;
  using units::mmhg_to_pa;
  control::ControlConfig<T> c;
  config::visit_fields(
      [](config::Field f, std::uint8_t, auto& to, const auto& from) {
        if (config::spec(f).source == config::Source::kForwarded) to = static_cast<std::remove_cvref_t<decltype(to)>>(from);
      },
      c, s.tuning);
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
  c.sensor_sigma_pa.fill(T(measurement_sigma_pa(s.sensors)));
  // A noise-free simulated transducer may hold one code for as long as its
  // pressure does: the frozen-code check would see a fault that is not there.
  if (units::mmhg_to_pa(s.sensors.noise_mmhg) < 0.5 * adc_step_pa(s.sensors)) c.safety.max_frozen_steps = 0;
  c.valve_characteristic = valve_characteristic<T>(s.valves);
  c.valves = valve_drives<T>(s);
  c.cushion_conductances = model::GasConductances<T>::Zero();

  c.ekf.prior_liquid_m3 = {T(ml_to_m3(s.initial.lv_liquid_ml)), T(ml_to_m3(s.initial.ao_liquid_ml)),
                           T(ml_to_m3(s.initial.la_liquid_ml))};
  c.reference.heart_rate_bpm = T(s.heart_rate_bpm);
  c.reference.v_max_m3 = T(ml_to_m3(s.v_ref_max_ml));
  c.reference.v_min_m3 = T(ml_to_m3(s.v_ref_min_ml));
  c.p1_ref_gauge_pa = T(mmhg_to_pa(s.p1_ref_mmhg));
  // The user states the fill they poured (give or take calibration.fill_error_ml).
  c.calibration.total_fill_m3 = T(ml_to_m3(s.initial.lv_liquid_ml + s.initial.ao_liquid_ml + s.initial.la_liquid_ml +
                                           s.calibration.fill_error_ml));

  return c;
}

}  // namespace hmcl::sim
