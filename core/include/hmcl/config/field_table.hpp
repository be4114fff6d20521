// The controller's configuration, field by field: the one table from which
// the blob's field numbers, names, wire order, payload size and range checks
// (config/), the scenario reader and defaults.json (sim_host/) and the field
// table of docs/formats.md are all derived. docs/architecture.md ("Adding a
// configuration field") says how to add one.
//
// One row per field of control::ControlConfig, in wire order:
//
//   FIELD(id, since, path, count, access, si_unit, source, key, key_unit, lo, hi, bounds, default_value, doc)
//
//   id            the Field enumerator; its number is the field's number in
//                 ConfigAck and in decode errors, so rows are only ever added
//                 at the end
//   since         the blob format version that added the field: the newest
//                 `since` is the format version a board writes; a blob of an
//                 older version still decodes, the newer fields at their
//                 defaults
//   path          the member's path in ControlConfig, as errors name it
//   count         elements (1 for a scalar); `access` reads element `i` of `c`
//   si_unit       the unit of the member (and of the blob)
//   source        kForwarded: a scenario key the simulator hands to the
//                 controller unchanged (so a new tuning field needs nothing
//                 else); kSimulated: a scenario key the simulated bench uses
//                 too; kDerived: computed from other scenario keys (doc says
//                 which), no key of its own
//   key, key_unit the scenario key and the unit it is given in
//   lo, hi        the range, in key_unit (in si_unit for derived fields)
//   bounds        which ends of [lo, hi] are included; kUnchecked: only
//                 finiteness here, the rules are in validate()
//   default_value defaults.json's value, in key_unit (a choice: its index)
//   doc           one line for docs/formats.md
//
// Records: RECORD(count, LIST) lays out LIST's fields element-interleaved —
// element 0 of every field, then element 1, … — as the structs they come
// from (sensors.channels[i], valves[i]) are laid out.
//
// Relations between fields (V_min < V_max, cushions within their valve's
// range, …) and the valve characteristic's grid rules are in validate.hpp.
#pragma once

#include <limits>

#include "hmcl/bench_layout.hpp"
#include "hmcl/control/control_config.hpp"

namespace hmcl::config {

enum class Source : unsigned char { kForwarded, kSimulated, kDerived };
enum class KeyUnit : unsigned char { si, mmhg, ml, litre, ml_per_s, dyn_s_cm5, choice, mmhg_above_atmosphere };
enum class Bounds : unsigned char { kClosed, kOpenLow, kOpenHigh, kOpen, kUnchecked };

inline constexpr double kNoLimit = std::numeric_limits<double>::infinity();

}  // namespace hmcl::config

// clang-format off
#define HMCL_SENSOR_CHANNEL_FIELDS(FIELD) \
  FIELD(sensors_offset_pa, 2, "sensors.channels.offset_pa", layout::kPressureChannelCount, c.sensors.channels[i].offset_pa, "Pa", kDerived, nullptr, si, -kNoLimit, kNoLimit, kUnchecked, 0.0, "gauge pressure at ADC code 0, per channel: sensors.range_min_mmhg") \
  FIELD(sensors_gain_pa_per_count, 2, "sensors.channels.gain_pa_per_count", layout::kPressureChannelCount, c.sensors.channels[i].gain_pa_per_count, "Pa/count", kDerived, nullptr, si, 0.0, kNoLimit, kOpenLow, 0.0, "pressure per ADC code, per channel: (sensors.range_max_mmhg - range_min_mmhg) / (2^adc_bits - 1)")

#define HMCL_VALVE_DRIVE_FIELDS(FIELD) \
  FIELD(valves_max_conductance_kg_per_pa_s, 2, "valves.max_conductance_kg_per_pa_s", layout::kGasValveCount, c.valves[i].max_conductance_kg_per_pa_s, "kg/(Pa·s)", kDerived, nullptr, si, 0.0, kNoLimit, kOpenLow, 0.0, "g_max of each valve: valves.g_max_kg_per_pa_s") \
  FIELD(valves_full_scale_current_ma, 2, "valves.full_scale_current_ma", layout::kGasValveCount, c.valves[i].full_scale_current_ma, "mA", kDerived, nullptr, si, 0.0, kNoLimit, kOpenLow, 0.0, "current at the top output code: valves.full_scale_current_ma") \
  FIELD(valves_full_scale_code, 2, "valves.full_scale_code", layout::kGasValveCount, c.valves[i].full_scale_code, "code", kDerived, nullptr, si, 1.0, 65535.0, kClosed, 0.0, "top output code: 2^valves.dac_bits - 1")

#define HMCL_CONFIG_FIELDS(FIELD, RECORD) \
  FIELD(bench_gas_constant_j_per_kg_k, 2, "bench.gas_constant_j_per_kg_k", 1, c.bench.gas_constant_j_per_kg_k, "J/(kg·K)", kSimulated, "bench.gas_constant_j_per_kg_k", si, 0.0, 1.0e4, kOpenLow, 287.05, "specific gas constant of the cushion gas (air)") \
  FIELD(bench_temperature_k, 2, "bench.temperature_k", 1, c.bench.temperature_k, "K", kSimulated, "bench.temperature_k", si, 250.0, 350.0, kClosed, 296.0, "gas temperature (isothermal)") \
  FIELD(bench_liquid_density_kg_per_m3, 2, "bench.liquid_density_kg_per_m3", 1, c.bench.liquid_density_kg_per_m3, "kg/m³", kSimulated, "bench.liquid_density_kg_m3", si, 500.0, 2000.0, kClosed, 997.5, "density of the liquid") \
  FIELD(bench_gravity_m_per_s2, 2, "bench.gravity_m_per_s2", 1, c.bench.gravity_m_per_s2, "m/s²", kSimulated, "bench.gravity_m_s2", si, 9.7, 9.9, kClosed, 9.81, "gravitational acceleration") \
  FIELD(bench_atmospheric_pressure_pa, 2, "bench.atmospheric_pressure_pa", 1, c.bench.atmospheric_pressure_pa, "Pa", kSimulated, "bench.atmospheric_pressure_pa", si, 5.0e4, 1.2e5, kClosed, 101325.0, "atmospheric pressure, absolute") \
  FIELD(bench_compressor_pressure_pa, 2, "bench.compressor_pressure_pa", 1, c.bench.compressor_pressure_pa, "Pa", kSimulated, "bench.compressor_mmhg", mmhg_above_atmosphere, 0.0, 5000.0, kOpenLow, 750.0, "compressor supply; absolute in the blob, gauge (above atmospheric) as a key") \
  FIELD(bench_balance_tank_volume_m3, 2, "bench.balance_tank_volume_m3", 1, c.bench.balance_tank_volume_m3, "m³", kSimulated, "bench.balance_tank_volume_l", litre, 0.0, 100.0, kOpenLow, 3.0, "volume of Tank 1 (gas only)") \
  FIELD(bench_lv_total_volume_m3, 2, "bench.lv.total_volume_m3", 1, c.bench.lv.total_volume_m3, "m³", kSimulated, "bench.lv_tank_volume_l", litre, 0.0, 100.0, kOpenLow, 0.3, "volume of the LV tank") \
  FIELD(bench_lv_cross_section_m2, 2, "bench.lv.cross_section_m2", 1, c.bench.lv.cross_section_m2, "m²", kSimulated, "bench.lv_tank_area_m2", si, 0.0, 1.0, kOpenLow, 0.002, "cross-section of the LV tank") \
  FIELD(bench_ao_total_volume_m3, 2, "bench.ao.total_volume_m3", 1, c.bench.ao.total_volume_m3, "m³", kSimulated, "bench.ao_tank_volume_l", litre, 0.0, 100.0, kOpenLow, 1.1, "volume of the AO tank") \
  FIELD(bench_ao_cross_section_m2, 2, "bench.ao.cross_section_m2", 1, c.bench.ao.cross_section_m2, "m²", kSimulated, "bench.ao_tank_area_m2", si, 0.0, 1.0, kOpenLow, 0.005, "cross-section of the AO tank") \
  FIELD(bench_la_total_volume_m3, 2, "bench.la.total_volume_m3", 1, c.bench.la.total_volume_m3, "m³", kSimulated, "bench.la_tank_volume_l", litre, 0.0, 100.0, kOpenLow, 2.5, "volume of the LA tank") \
  FIELD(bench_la_cross_section_m2, 2, "bench.la.cross_section_m2", 1, c.bench.la.cross_section_m2, "m²", kSimulated, "bench.la_tank_area_m2", si, 0.0, 1.0, kOpenLow, 0.01, "cross-section of the LA tank") \
  FIELD(bench_mitral_resistance_pa_s_per_m3, 2, "bench.mitral_resistance_pa_s_per_m3", 1, c.bench.mitral_resistance_pa_s_per_m3, "Pa·s/m³", kSimulated, "r_mitral_dyn_s_cm5", dyn_s_cm5, 0.0, 1.0e6, kOpenLow, 66.66, "LA -> LV path resistance (mitral valve and pipe)") \
  FIELD(bench_aortic_resistance_pa_s_per_m3, 2, "bench.aortic_resistance_pa_s_per_m3", 1, c.bench.aortic_resistance_pa_s_per_m3, "Pa·s/m³", kSimulated, "r_ao_dyn_s_cm5", dyn_s_cm5, 0.0, 1.0e6, kOpenLow, 34.0, "LV -> AO path resistance (aortic valve and pipe)") \
  FIELD(bench_systemic_resistance_pa_s_per_m3, 2, "bench.systemic_resistance_pa_s_per_m3", 1, c.bench.systemic_resistance_pa_s_per_m3, "Pa·s/m³", kSimulated, "r_sys_dyn_s_cm5", dyn_s_cm5, 0.0, 1.0e6, kOpenLow, 1500.0, "AO -> LA path resistance (systemic)") \
  FIELD(control_period_s, 2, "control_period_s", 1, c.control_period_s, "s", kSimulated, "control_period_s", si, 1.0e-4, 0.02, kClosed, 0.001, "control period (a board fixes it)") \
  RECORD(layout::kPressureChannelCount, HMCL_SENSOR_CHANNEL_FIELDS) \
  FIELD(sensors_full_scale_counts, 2, "sensors.full_scale_counts", 1, c.sensors.full_scale_counts, "count", kDerived, nullptr, si, 2.0, 65535.0, kClosed, 0.0, "top ADC code: 2^sensors.adc_bits - 1") \
  FIELD(sensors_enabled_mask, 2, "sensors.enabled_mask", 1, c.sensors.enabled_mask, "bits", kDerived, nullptr, si, 1.0, double(layout::kAllChannelsMask), kClosed, 0.0, "bit i: channel i is fitted: sensors.enabled (all seven: a mask that leaves a protection without a channel is refused, naming both; docs/safety.md)") \
  FIELD(sensor_sigma_pa, 2, "sensor_sigma_pa", layout::kPressureChannelCount, c.sensor_sigma_pa[i], "Pa", kDerived, nullptr, si, 0.0, kNoLimit, kOpenLow, 0.0, "noise the EKF assumes per channel: sensors.noise_mmhg, the ADC step and ekf.model_error_mmhg") \
  FIELD(valve_characteristic_current_points, 2, "valve_characteristic.current_points", 1, c.valve_characteristic.current_points, "count", kDerived, nullptr, si, 2.0, double(io::kMaxCurrentPoints), kClosed, 0.0, "points of the current grid: valves.characteristic.current_ma") \
  FIELD(valve_characteristic_pressure_points, 2, "valve_characteristic.pressure_points", 1, c.valve_characteristic.pressure_points, "count", kDerived, nullptr, si, 1.0, double(io::kMaxPressurePoints), kClosed, 0.0, "points of the pressure grid: valves.characteristic.pressure_difference_mmhg") \
  FIELD(valve_characteristic_current_ma, 2, "valve_characteristic.current_ma", io::kMaxCurrentPoints, c.valve_characteristic.current_ma[i], "mA", kDerived, nullptr, si, 0.0, kNoLimit, kUnchecked, 0.0, "current grid, from 0, rising; unused entries 0") \
  FIELD(valve_characteristic_pressure_diff_pa, 2, "valve_characteristic.pressure_diff_pa", io::kMaxPressurePoints, c.valve_characteristic.pressure_diff_pa[i], "Pa", kDerived, nullptr, si, 0.0, kNoLimit, kUnchecked, 0.0, "pressure-difference grid, rising; unused entries 0") \
  FIELD(valve_characteristic_fraction, 2, "valve_characteristic.fraction", io::kMaxPressurePoints * io::kMaxCurrentPoints, c.valve_characteristic.fraction[i / io::kMaxCurrentPoints][i % io::kMaxCurrentPoints], "1", kDerived, nullptr, si, 0.0, 1.0, kUnchecked, 0.0, "g/g_max at [pressure][current]: valves.characteristic.conductance_fraction") \
  RECORD(layout::kGasValveCount, HMCL_VALVE_DRIVE_FIELDS) \
  FIELD(cushion_conductances, 2, "cushion_conductances", layout::kGasValveCount, c.cushion_conductances(static_cast<int>(i)), "kg/(Pa·s)", kDerived, nullptr, si, 0.0, kNoLimit, kClosed, 0.0, "conductances held on g4..g7 while running (0: the cushions are closed)") \
  FIELD(ekf_gas_flow_relative, 2, "ekf.gas_flow_relative", 1, c.ekf.gas_flow_relative, "1", kForwarded, "ekf.gas_flow_relative", si, 0.0, 10.0, kClosed, 0.2, "each gas valve's flow is uncertain by this fraction of itself (docs/control.md §6)") \
  FIELD(ekf_gas_flow_floor_kg_per_s, 2, "ekf.gas_flow_floor_kg_per_s", 1, c.ekf.gas_flow_floor_kg_per_s, "kg/s", kForwarded, "ekf.gas_flow_floor_kg_per_s", si, 0.0, 1.0, kClosed, 1.0e-7, "plus this much") \
  FIELD(ekf_liquid_flow_m3_per_s, 2, "ekf.liquid_flow_m3_per_s", 1, c.ekf.liquid_flow_m3_per_s, "m³/s", kForwarded, "ekf.liquid_flow_ml_per_s", ml_per_s, 0.0, 1.0e5, kClosed, 1.0, "uncertainty of each liquid path's flow") \
  FIELD(ekf_gas_mass_drift_kg_per_s, 2, "ekf.gas_mass_drift_kg_per_s", 1, c.ekf.gas_mass_drift_kg_per_s, "kg/s", kForwarded, "ekf.gas_mass_drift_kg_per_s", si, 0.0, 1.0, kOpenLow, 1.0e-8, "slow drift of every gas mass (leaks, temperature)") \
  FIELD(ekf_prior_liquid_m3, 2, "ekf.prior_liquid_m3", 3, c.ekf.prior_liquid_m3[i], "m³", kDerived, nullptr, si, 0.0, kNoLimit, kOpenLow, 0.0, "LV, AO, LA liquid the filter starts from: initial.*_liquid_ml") \
  FIELD(ekf_prior_liquid_sigma_m3, 2, "ekf.prior_liquid_sigma_m3", 1, c.ekf.prior_liquid_sigma_m3, "m³", kForwarded, "ekf.prior_liquid_sigma_ml", ml, 0.0, 1.0e4, kOpenLow, 20.0, "σ of that start") \
  FIELD(ekf_innovation_gate_sigma, 2, "ekf.innovation_gate_sigma", 1, c.ekf.innovation_gate_sigma, "σ", kForwarded, "ekf.innovation_gate_sigma", si, 1.0, 20.0, kClosed, 6.0, "innovations beyond this many σ are rejected (at most 20: a wider gate lets a failed channel steer the estimate)") \
  FIELD(ekf_path_conductance_prior_sigma, 2, "ekf.path_conductance_prior_sigma", 1, c.ekf.path_conductance_prior_sigma, "1", kForwarded, "ekf.path_conductance_prior_sigma", si, 0.0, 10.0, kClosed, 0.3, "relative σ of the path conductance scales, at start and after a model disagreement") \
  FIELD(ekf_path_conductance_walk_per_sqrt_s, 2, "ekf.path_conductance_walk_per_sqrt_s", 1, c.ekf.path_conductance_walk_per_sqrt_s, "1/√s", kForwarded, "ekf.path_conductance_walk_per_sqrt_s", si, 0.0, 10.0, kClosed, 0.02, "their random walk") \
  FIELD(ekf_path_conductance_min, 2, "ekf.path_conductance_min", 1, c.ekf.path_conductance_min, "1", kForwarded, "ekf.path_conductance_min", si, 1.0e-3, 1.0, kClosed, 0.05, "lower bound of R_configured / R_estimated") \
  FIELD(ekf_path_conductance_max, 2, "ekf.path_conductance_max", 1, c.ekf.path_conductance_max, "1", kForwarded, "ekf.path_conductance_max", si, 1.0, 1.0e3, kClosed, 20.0, "upper bound of R_configured / R_estimated") \
  FIELD(reference_heart_rate_bpm, 2, "reference.heart_rate_bpm", 1, c.reference.heart_rate_bpm, "1/min", kSimulated, "heart_rate_bpm", si, double(control::kMinHeartRateBpm), double(control::kMaxHeartRateBpm), kClosed, 60.0, "heart rate at start") \
  FIELD(reference_v_max_m3, 2, "reference.v_max_m3", 1, c.reference.v_max_m3, "m³", kSimulated, "v_ref_max_ml", ml, 0.0, 1.0e4, kOpenLow, 118.56, "V_ref at end-diastole (below safety.max_lv_volume and the tank)") \
  FIELD(reference_v_min_m3, 2, "reference.v_min_m3", 1, c.reference.v_min_m3, "m³", kSimulated, "v_ref_min_ml", ml, 0.0, 1.0e4, kOpenLow, 50.04, "V_ref at end-systole (above safety.min_lv_volume, below V_max)") \
  FIELD(reference_ejection_s_per_sqrt_s, 2, "reference.ejection_s_per_sqrt_s", 1, c.reference.ejection_s_per_sqrt_s, "s/√s", kForwarded, "reference.ejection_s_per_sqrt_s", si, 0.05, double(control::kMaxEjectionSPerSqrtS), kClosed, 0.3, "ejection lasts this × √(T / 1 s)") \
  FIELD(reference_fill_fraction_of_diastole, 2, "reference.fill_fraction_of_diastole", 1, c.reference.fill_fraction_of_diastole, "1", kForwarded, "reference.fill_fraction_of_diastole", si, 0.1, 1.0, kClosed, 0.7, "filling takes this fraction of diastole") \
  FIELD(p1_ref_gauge_pa, 2, "p1_ref_gauge_pa", 1, c.p1_ref_gauge_pa, "Pa", kSimulated, "p1_ref_mmhg", mmhg, 0.0, 1000.0, kClosed, 160.0, "Tank 1 pressure target, gauge (below safety.max_balance, safety.max_tank and the compressor)") \
  FIELD(controller, 2, "controller", 1, c.controller, "choice", kForwarded, "controller", choice, 0.0, 1.0, kClosed, 0.0, "the control law: fbl (docs/control.md) or paper") \
  FIELD(fbl_a_volume, 2, "fbl.a_volume", 1, c.fbl.a_volume, "1", kForwarded, "fbl.a_volume", si, 0.0, 1.0, kOpenHigh, 0.9, "pole of the LV volume error (0: deadbeat)") \
  FIELD(fbl_a_pressure, 2, "fbl.a_pressure", 1, c.fbl.a_pressure, "1", kForwarded, "fbl.a_pressure", si, 0.0, 1.0, kOpenHigh, 0.5, "pole of the cushion pressure errors") \
  FIELD(fbl_a_p1, 2, "fbl.a_p1", 1, c.fbl.a_p1, "1", kForwarded, "fbl.a_p1", si, 0.0, 1.0, kOpenHigh, 0.9, "pole of the Tank 1 pressure error (eq. 63)") \
  FIELD(paper_a_e_lv, 2, "paper.a_e_lv", 1, c.paper.a_e_lv, "1", kForwarded, "paper.a_e_lv", si, -1.0, 1.0, kOpen, 0.9, "A_e,LV of the paper's law") \
  FIELD(paper_a_e_p1, 2, "paper.a_e_p1", 1, c.paper.a_e_p1, "1", kForwarded, "paper.a_e_p1", si, -1.0, 1.0, kOpen, 0.9, "A_e,P1 of the paper's law") \
  FIELD(paper_sign, 2, "paper.sign", 1, c.paper.sign, "choice", kForwarded, "paper.sign", choice, 0.0, 1.0, kClosed, 0.0, "the paper's eq. 65 as printed or as corrected (docs/model.md)") \
  FIELD(safety_max_tank_gauge_pa, 2, "safety.max_tank_gauge_pa", 1, c.safety.max_tank_gauge_pa, "Pa", kForwarded, "safety.max_tank_mmhg", mmhg, 0.0, 5000.0, kOpenLow, 250.0, "any LV/AO/LA pressure above this latches overpressure (below the sensors' full scale)") \
  FIELD(safety_max_balance_gauge_pa, 2, "safety.max_balance_gauge_pa", 1, c.safety.max_balance_gauge_pa, "Pa", kForwarded, "safety.max_balance_mmhg", mmhg, 0.0, 5000.0, kOpenLow, 280.0, "Tank 1 above this latches supply_overpressure (below P1's full scale)") \
  FIELD(safety_min_lv_volume_m3, 2, "safety.min_lv_volume_m3", 1, c.safety.min_lv_volume_m3, "m³", kForwarded, "safety.min_lv_volume_ml", ml, 0.0, 1.0e5, kOpenLow, 10.0, "estimated V_LV below this latches lv_volume") \
  FIELD(safety_max_lv_volume_m3, 2, "safety.max_lv_volume_m3", 1, c.safety.max_lv_volume_m3, "m³", kForwarded, "safety.max_lv_volume_ml", ml, 0.0, 1.0e5, kOpenLow, 280.0, "estimated V_LV above this latches lv_volume (at most the tank)") \
  FIELD(safety_max_missing_steps, 2, "safety.max_missing_steps", 1, c.safety.max_missing_steps, "periods", kForwarded, "safety.max_missing_steps", si, 1.0, 65534.0, kClosed, 20.0, "consecutive unusable samples of an enabled channel before sensor_missing (at most 0.1 s of periods: a relation)") \
  FIELD(safety_max_rejected_steps, 2, "safety.max_rejected_steps", 1, c.safety.max_rejected_steps, "periods", kForwarded, "safety.max_rejected_steps", si, 1.0, 65534.0, kClosed, 50.0, "consecutive innovation-gate rejections (or model disagreements) before sensor_implausible (at most 0.5 s of periods: a relation)") \
  FIELD(ekf_disagreement_gate_factor, 3, "ekf.disagreement_gate_factor", 1, c.ekf.disagreement_gate_factor, "1", kForwarded, "ekf.disagreement_gate_factor", si, 1.0, 100.0, kClosed, 3.0, "in a model disagreement the gate widens this many times instead of rejecting (docs/control.md §6)") \
  FIELD(calibration_total_fill_m3, 4, "calibration.total_fill_m3", 1, c.calibration.total_fill_m3, "m³", kDerived, nullptr, si, 0.0, kNoLimit, kOpen, 0.0, "liquid in the three tanks as the user states it, for the liquid balance and the calibration (above 0, below the tanks' volume: a relation): initial.*_liquid_ml summed, plus calibration.fill_error_ml") \
  FIELD(calibration_hold_gauge_pa, 4, "calibration.hold_gauge_pa", 1, c.calibration.hold_gauge_pa, "Pa", kForwarded, "calibration.hold_mmhg", mmhg, 0.0, 1000.0, kOpenLow, 100.0, "common pressure of the calibration's span step (below safety.max_tank and max_balance; docs/control.md §9)") \
  FIELD(calibration_max_offset_pa, 4, "calibration.max_offset_pa", 1, c.calibration.max_offset_pa, "Pa", kForwarded, "calibration.max_offset_mmhg", mmhg, 0.0, 100.0, kOpenLow, 5.0, "a transducer offset beyond this fails the calibration") \
  FIELD(calibration_max_span_error, 4, "calibration.max_span_error", 1, c.calibration.max_span_error, "1", kForwarded, "calibration.max_span_error", si, 0.0, 0.5, kOpenLow, 0.05, "a span error (fraction) beyond this fails the calibration") \
  FIELD(calibration_max_reading_change_pa, 4, "calibration.max_reading_change_pa", 1, c.calibration.max_reading_change_pa, "Pa", kForwarded, "calibration.max_reading_change_mmhg", mmhg, 0.0, 10.0, kOpenLow, 0.2, "a reading moving more within a calibration window, or between its two zero windows, fails it") \
  FIELD(safety_max_fill_error_m3, 4, "safety.max_fill_error_m3", 1, c.safety.max_fill_error_m3, "m³", kForwarded, "safety.max_fill_error_ml", ml, 0.0, 20.0, kOpenLow, 3.0, "the measured heads' total liquid further than this (plus 4σ of its mean) from the stated fill latches liquid_imbalance (docs/control.md §9; at most 20 ml, half the LV's margin from V_min to safety.min_lv_volume at the shipped settings)") \
  FIELD(safety_max_frozen_steps, 5, "safety.max_frozen_steps", 1, c.safety.max_frozen_steps, "periods", kForwarded, "safety.max_frozen_steps", si, 0.0, 65534.0, kClosed, 20.0, "an enabled channel repeating one ADC code for more than this many samples latches sensor_missing (0: not checked, refused by a board; hmcl-sim uses 0 when sensors.noise_mmhg is below half an ADC step; at most 0.1 s of periods: a relation)") \
  FIELD(reference_shape, 6, "reference.shape", 1, c.reference.shape, "choice", kForwarded, "reference.shape", choice, 0.0, 1.0, kClosed, 0.0, "the beat's V_ref: half_cosine (Table 2's) or physiological (isovolumic phases, early ejection peak, atrial kick; docs/control.md §5)")
// clang-format on
