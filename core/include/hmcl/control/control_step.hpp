// One control period, as a pure function of (state, configuration, sensor
// sample) → (state, valve outputs): the same code runs in the firmware, in
// the host simulation and in the replay tool, so they give the same bits.
//
//   counts → pressures → EKF (predict with last period's valves, fuse each
//   usable channel) → supervisor → reference → controller → valve map →
//   DAC codes, and the conductances those codes give (the next predict's input).
//
// The state it carries is control_state.hpp's; the commands between steps
// are command_handling.hpp's (included here, so that one header gives both).
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/control/command_handling.hpp"
#include "hmcl/control/control_config.hpp"
#include "hmcl/control/control_state.hpp"
#include "hmcl/control/cushion_charge.hpp"
#include "hmcl/control/fbl_controller.hpp"
#include "hmcl/control/paper_controller.hpp"
#include "hmcl/control/reference_generator.hpp"
#include "hmcl/control/run_status.hpp"
#include "hmcl/estimation/ekf.hpp"
#include "hmcl/safety/gas_balance.hpp"
#include "hmcl/safety/overrun_watch.hpp"
#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/io/valve_map.hpp"
#include "hmcl/model/volume_elastance.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/units.hpp"

namespace hmcl::control {

// An authority limit binds when the loop's own valve is saturated and the
// volume error has grown past the 1 ml tracking budget (docs/control.md §8).
template <typename T>
inline constexpr T kAuthorityVolumeErrorM3 = T(1.0e-6);
template <typename T>
inline constexpr T kSupplyShortfallPa = T(266.6);  // 2 mmHg

// Which authority limit binds this step (status bits kFillLimited,
// kEjectLimited, kSupplyLimited): the bench cannot follow V_ref, P1_ref.
template <typename T>
std::uint16_t authority_limits(const FblCommand<T>& cmd, T wanted_supply, T supply_max, T p1_pa, T p1_ref_pa) {
  namespace sb = status_bits;
  std::uint16_t bits = 0;
  const T e = cmd.volume_error_next_m3;  // V_ref − V_LV at k+1
  const T threshold = kAuthorityVolumeErrorM3<T>;
  if (cmd.lv_valve_saturated) {
    if (!cmd.ejecting && cmd.wanted_lv_gas_rate_kg_per_s < T(0) && e > threshold) bits |= sb::kFillLimited;
    if (cmd.ejecting && cmd.wanted_lv_gas_rate_kg_per_s > T(0) && e < -threshold) bits |= sb::kEjectLimited;
  }
  if (!(wanted_supply < supply_max) && p1_pa < p1_ref_pa - kSupplyShortfallPa<T>) bits |= sb::kSupplyLimited;
  return bits;
}

namespace detail {

// The safe state's conductances, its held vents in `out`. They are judged
// on the channels usable this step and not missing (frozen, or railed for a
// run); not on those the innovation gate rejects only: after a valve fault
// the model, not the channel, is wrong — g4 stuck open keeps the LA's
// readings outside the gate, and they are what holds the LV's vent
// (docs/control.md §7).
template <typename T>
model::GasConductances<T> safe_state(const ControlState<T>& s, const ControlConfig<T>& c,
                                     const model::BenchPressures<T>& gauge, std::uint8_t usable,
                                     const model::GasConductances<T>& g_max, ValveOutputs<T>& out) {
  for (int ch = 0; ch < model::kPressureChannelCount; ++ch) {
    if (safety::channel_missing(s.supervisor, c.safety, ch)) usable = static_cast<std::uint8_t>(usable & ~(1u << ch));
  }
  out.held_vents = safety::held_vents(gauge, usable, c.safety.max_balance_gauge_pa);
  return safety::safe_state_conductances(g_max, out.held_vents);
}

// `bench` is the configured bench with the estimated path resistances.
template <typename T>
model::GasConductances<T> controller_conductances(ControlState<T>& s, const ControlConfig<T>& c,
                                                  const model::BenchParameters<T>& bench,
                                                  const model::BenchState<T>& x) {
  const model::GasConductances<T> g_max = c.max_conductances();
  const model::GasConductances<T> cushions =
      s.cushion_charge.conductances(c, x, s.report.estimated_pressures_pa, c.cushion_conductances, g_max);
  if (c.controller == ControllerKind::paper) {
    return paper_command(bench, c.paper, g_max, c.control_period_s, x, cushions,
                         s.reference.volume_now(), s.reference.volume_next(), s.p1_ref_pa);
  }
  s.report.fbl = fbl_command(bench, c.fbl, g_max, c.control_period_s, x, s.report.estimated_pressures_pa,
                             cushions,
                             s.reference.volume_next(), s.reference.volume_after_next(),
                             s.reference.pressure_guide(1), s.p1_ref_pa, s.fbl);
  return s.report.fbl.conductances;
}

// The end of every step, whoever chose `wanted`: the valve map turns each
// conductance into a current and a code at the pressure drop, and back, so
// the estimator's next prediction uses what the valves do (`full_scale(v)`:
// valve v at full current whatever the map says); then the latched faults
// into the outputs.
template <typename T, typename FullScale>
void map_valves_and_report(ControlState<T>& s, const ControlConfig<T>& c, const model::GasConductances<T>& wanted,
                           const model::GasConductances<T>& drop, FullScale full_scale, ValveOutputs<T>& out) {
  namespace sb = status_bits;
  for (int v = 0; v < model::kGasValveCount; ++v) {
    const auto setting = io::valve_setting(c.valve_characteristic, c.valves[v], wanted[v], drop[v], full_scale(v));
    out.dac_codes[v] = setting.code;
    out.conductances[v] = setting.conductance;
  }
  s.applied = out.conductances;
  out.fault_code = s.supervisor.latched;
  if (s.supervisor.latched != 0) out.status |= sb::kFaultLatched;
  if (s.supervisor.latched & safety::faults::kSensorFaults) out.status |= sb::kSensorFault;
  if (s.supervisor.latched & safety::faults::kEstimatorDiverged) out.status |= sb::kEstimatorFault;
  ++s.step_index;
}

// What the supervisor needs beyond the readings: the liquid balance's
// verdict on this sample and the tanks' head limits.
template <typename T>
void describe_liquid(const ControlConfig<T>& c, const model::BenchPressures<T>& gauge, std::uint8_t usable_mask,
                     safety::LiquidBalance<T>& balance, safety::SupervisorInputs<T>& watch) {
  using namespace model;
  T total = T(0), variance = T(0);
  bool measured = true;
  for (int t = 0; t < kLiquidTankCount; ++t) {
    const LiquidTankGeometry<T>& tank = c.bench.tank(t);
    const T k = c.bench.head_per_volume(tank);
    watch.full_head_pa[t] = k * tank.total_volume_m3;
    const int gas = tank_gas_index(t), bottom = tank_liquid_index(t);
    measured = measured && ((usable_mask >> gas) & 1u) && ((usable_mask >> bottom) & 1u);
    total += (gauge[bottom] - gauge[gas]) / k;
    variance += (c.sensor_sigma_pa[gas] * c.sensor_sigma_pa[gas] + c.sensor_sigma_pa[bottom] * c.sensor_sigma_pa[bottom]) /
                (k * k);
  }
  // Not stated, or a head not measured this sample: nothing to judge.
  if (!(c.calibration.total_fill_m3 > T(0)) || !measured) return;
  watch.liquid_imbalance = balance.add(total, std::sqrt(variance), c.calibration.total_fill_m3,
                                       c.safety.max_fill_error_m3, c.control_period_s);
}

// A period of the transducer calibration: the procedure has the valves, the
// supervisor watches the readings (no estimate runs meanwhile).
template <typename T>
[[gnu::cold]] ValveOutputs<T> calibration_step(ControlState<T>& s, const ControlConfig<T>& c, const io::SensorSample& sample,
                                 const model::BenchPressures<T>& gauge, const model::BenchPressures<T>& absolute) {
  using namespace model;
  namespace sb = status_bits;
  StepReport<T>& r = s.report;
  safety::SupervisorInputs<T> watch;
  watch.measured_gauge_pa = gauge;
  watch.counts = sample.counts;
  watch.usable_mask = r.usable_mask;
  watch.railed_mask = r.railed_mask;
  watch.enabled_mask = c.sensors.enabled_mask;
  watch.estimating = false;
  s.supervisor.latched |= safety::evaluate(s.supervisor, c.safety, watch);
  s.gas_balance.restart();  // the estimator's spaces start over after it
  const GasConductances<T> g_max = c.max_conductances();
  ValveOutputs<T> out;
  GasConductances<T> wanted;
  if (s.supervisor.latched != 0) {
    wanted = detail::safe_state(s, c, gauge, r.usable_mask, g_max, out);
    // Name the channel where there is one: a missing one, or one above its limit.
    std::uint8_t channel = calibration::kNoChannel;
    calibration::Failure why = calibration::Failure::fault;
    for (int ch = kPressureChannelCount - 1; ch >= 0; --ch) {
      if (((r.usable_mask >> ch) & 1u) && gauge[ch] > safety::pressure_limit_pa(c.safety, ch)) channel = std::uint8_t(ch);
    }
    for (int ch = kPressureChannelCount - 1; ch >= 0; --ch) {
      if (safety::channel_missing(s.supervisor, c.safety, ch)) {
        channel = std::uint8_t(ch);
        why = calibration::Failure::channel_missing;
      }
    }
    s.calibration.abort(why, channel);
  } else {
    wanted = s.calibration.step(c.bench, c.sensors, c.sensor_sigma_pa, g_max, sample, gauge);
  }
  out.status |= s.calibration.active() ? sb::kCalibrating : sb::kSafeState;
  // At the measured drops (no estimate); a valve wanted at its maximum at full current.
  map_valves_and_report(s, c, wanted, gas_valve_pressure_differences(c.bench, absolute),
                        [&](int v) { return !(wanted[v] < g_max[v]); }, out);
  return out;
}

}  // namespace detail

template <typename T>
ValveOutputs<T> step(ControlState<T>& s, const ControlConfig<T>& c, const io::SensorSample& sample) {
  using namespace model;
  namespace sb = status_bits;
  const T atm = c.bench.atmospheric_pressure_pa;
  StepReport<T>& r = s.report;
  r.usable_mask = 0;
  r.railed_mask = 0;
  r.rejected_mask = 0;
  r.model_disagreement = false;

  // Counts → pressures.
  BenchPressures<T>& gauge = r.measured_gauge_pa;
  BenchPressures<T> absolute;
  for (int ch = 0; ch < kPressureChannelCount; ++ch) {
    gauge[ch] = c.sensors.gauge_pa(ch, sample.counts[ch]);
    absolute[ch] = gauge[ch] + atm;
    if (c.sensors.usable(ch, sample)) r.usable_mask = static_cast<std::uint8_t>(r.usable_mask | (1u << ch));
    if (c.sensors.railed_high(ch, sample)) r.railed_mask = static_cast<std::uint8_t>(r.railed_mask | (1u << ch));
  }

  if (s.calibration.active()) return detail::calibration_step(s, c, sample, gauge, absolute);

  // Estimator.
  if (!s.ekf.initialized()) {
    s.ekf.initialize(c.bench, absolute, r.usable_mask, c.sensor_sigma_pa, c.ekf);
  } else {
    s.ekf.predict(c.bench, s.applied, c.control_period_s, c.ekf);
    std::array<estimation::FuseResult, kPressureChannelCount> fused{};
    const estimation::SampleVerdict verdict =
        s.ekf.fuse_sample(c.bench, absolute, r.usable_mask, c.sensor_sigma_pa, c.ekf.innovation_gate_sigma, fused,
                          c.ekf);
    r.model_disagreement = verdict.model_disagreement;
    for (int ch = 0; ch < kPressureChannelCount; ++ch) {
      if (!((r.usable_mask >> ch) & 1u)) continue;
      r.normalized_innovation_squared[ch] = fused[ch].normalized_innovation_squared;
      if (!fused[ch].accepted) r.rejected_mask = static_cast<std::uint8_t>(r.rejected_mask | (1u << ch));
    }
  }
  const BenchState<T> x = s.ekf.state();
  const BenchParameters<T> estimated_bench = s.ekf.estimated_bench(c.bench);
  r.estimate = x;
  r.mitral_resistance_estimate = estimated_bench.mitral_resistance_pa_s_per_m3;
  r.aortic_resistance_estimate = estimated_bench.aortic_resistance_pa_s_per_m3;
  r.systemic_resistance_estimate = estimated_bench.systemic_resistance_pa_s_per_m3;
  r.estimated_pressures_pa = bench_pressures(c.bench, x);
  r.collective_capacitance_kg_per_pa =
      collective_capacitance(c.bench, r.estimated_pressures_pa[kLvGasPressure], r.estimated_pressures_pa[kLvPressure]);

  // Supervisor, before any output.
  safety::SupervisorInputs<T> watch;
  watch.measured_gauge_pa = gauge;
  watch.counts = sample.counts;
  watch.usable_mask = r.usable_mask;
  watch.railed_mask = r.railed_mask;
  watch.enabled_mask = c.sensors.enabled_mask;
  watch.rejected_mask = r.rejected_mask;
  watch.model_disagreement = r.model_disagreement;
  watch.parameters_at_bound = s.ekf.parameters_at_bound();
  watch.estimator_healthy = s.ekf.healthy(c.bench);
  watch.lv_volume_estimate_m3 = x[kLvLiquidVolume];
  // The LV cushion's gas volume is the tank's less the estimated liquid:
  // judged only once the estimator knows that liquid (after a start it
  // comes from one noisy head, σ ≈ 20 ml, and converges in ≈ 0.1 s).
  const bool lv_liquid_known = s.ekf.filter_covariance()(kLvLiquidVolume, kLvLiquidVolume) <=
                               T(safety::kGasBalanceMaxLvLiquidSigmaM3 * safety::kGasBalanceMaxLvLiquidSigmaM3);
  if ((r.usable_mask & safety::kGasBalanceChannelMask) == safety::kGasBalanceChannelMask && lv_liquid_known) {
    if (s.gas_balance.add(c.bench, absolute, c.sensor_sigma_pa, x, s.applied, c.control_period_s)) {
      watch.gas_imbalance_mask = s.gas_balance.out_mask;
    }
  } else {
    s.gas_balance.restart();
  }
  detail::describe_liquid(c, gauge, r.usable_mask, s.liquid_balance, watch);
  s.supervisor.latched |= safety::evaluate(s.supervisor, c.safety, watch);

  ValveOutputs<T> out;
  const GasConductances<T> g_max = c.max_conductances();
  const bool drive = s.running && s.supervisor.latched == 0;
  if (s.running && s.supervisor.latched != 0) s.running = false;  // a fault stops the run
  GasConductances<T> wanted;
  if (drive) {
    r.v_ref_m3 = s.reference.volume_now();
    r.beat_index = s.reference.beat_index();
    wanted = detail::controller_conductances(s, c, estimated_bench, x);
    s.reference.advance();
    out.status |= sb::kRunning;
    if (c.controller == ControllerKind::fbl) {
      out.status |= authority_limits(r.fbl, wanted[kSupplyValve], g_max[kSupplyValve],
                                     r.estimated_pressures_pa[kBalancePressure], s.p1_ref_pa);
    }
  } else {
    wanted = detail::safe_state(s, c, gauge, r.usable_mask, g_max, out);
    out.status |= sb::kSafeState;
  }

  if (drive) {
    for (int v = 0; v < kGasValveCount; ++v) {
      if (!(wanted[v] < g_max[v])) out.status |= sb::kOutputSaturated;
    }
  }
  if (r.model_disagreement) out.status |= sb::kModelDisagreement;
  // At the estimated pressure drops; in the safe state the vents not held fully open.
  const std::uint32_t open_vents = drive ? 0u : model::kVentMask & ~std::uint32_t{out.held_vents};
  detail::map_valves_and_report(s, c, wanted, gas_valve_pressure_differences(c.bench, r.estimated_pressures_pa),
                                [&](int v) { return ((open_vents >> v) & 1u) != 0; }, out);
  return out;
}

}  // namespace hmcl::control
