// One control period, as a pure function of (state, configuration, sensor
// sample) → (state, valve outputs): the same code runs in the firmware, in
// the host simulation and in the replay tool, so they give the same bits.
//
//   counts → pressures → EKF (predict with last period's valves, fuse each
//   usable channel) → supervisor → reference → controller → valve map →
//   DAC codes, and the conductances those codes give (the next predict's input).
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/calibration/sensor_calibration_procedure.hpp"
#include "hmcl/control/command.hpp"
#include "hmcl/control/control_config.hpp"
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

// What one step did, for telemetry, CSV and tests.
template <typename T>
struct StepReport {
  T v_ref_m3{};
  model::BenchState<T> estimate = model::BenchState<T>::Zero();
  model::BenchPressures<T> estimated_pressures_pa = model::BenchPressures<T>::Zero();
  T collective_capacitance_kg_per_pa{};
  FblCommand<T> fbl{};
  model::BenchPressures<T> measured_gauge_pa = model::BenchPressures<T>::Zero();  // this sample's readings
  std::uint8_t usable_mask = 0;
  std::uint8_t railed_mask = 0;  // enabled channels at the top code (safety::SupervisorInputs::railed_mask)
  std::uint8_t rejected_mask = 0;
  std::array<float, layout::kPressureChannelCount> normalized_innovation_squared{};
  // The estimated path resistances (Pa·s/m³) the controller used this step.
  T mitral_resistance_estimate{}, aortic_resistance_estimate{}, systemic_resistance_estimate{};
  bool model_disagreement = false;  // this sample: two or more channels beyond the gate
  int beat_index = 0;
};

template <typename T>
struct ValveOutputs {
  std::array<std::uint16_t, layout::kGasValveCount> dac_codes{};
  model::GasConductances<T> conductances = model::GasConductances<T>::Zero();  // what the codes give
  std::uint16_t status = 0;      // status_bits
  std::uint16_t fault_code = 0;  // safety::faults, latched
  std::uint8_t held_vents = 0;   // bit v: vent v held shut by the safe state (safety::held_vents)
};

template <typename T>
struct ControlState {
  estimation::Ekf<T> ekf{};
  ReferenceGenerator<T> reference{};
  ReferenceSettings<T> requested{};
  FblMemory<T> fbl{};
  safety::SupervisorState supervisor{};
  model::GasConductances<T> applied = model::GasConductances<T>::Zero();
  T p1_ref_pa{};  // absolute
  bool running = false;
  // The transducer calibration (a command): while active it has the valves,
  // and the estimator and controller wait.
  calibration::SensorCalibrationProcedure<T> calibration{};
  bool calibration_taken = false;  // its result is in the configuration
  safety::LiquidBalance<T> liquid_balance{};  // the measured heads against the stated fill
  safety::GasBalance<T> gas_balance{};        // the measured gas masses against what the valves passed
  CushionCharge<T> cushion_charge{};  // set_ao/la_cushion_mmhg: acts while running
  std::uint32_t step_index = 0;
  StepReport<T> report{};
};

template <typename T>
void reset(ControlState<T>& s, const ControlConfig<T>& c) {
  s = ControlState<T>{};
  s.requested = c.reference;
  s.reference.reset(c.reference, c.control_period_s);
  s.p1_ref_pa = c.bench.atmospheric_pressure_pa + c.p1_ref_gauge_pa;
  s.applied = safety::safe_state_conductances(c.max_conductances(), 0);
}

// A new configuration while stopped: the state starts over as after reset,
// except the faults latched under the old one, which stay latched until
// clear_faults (docs/control.md §7): an upload is not a way to clear them,
// nor to shorten the run a cause must be gone for before they clear.
// The last calibration's report stays too (what it found is still news).
template <typename T>
void reconfigure(ControlState<T>& s, const ControlConfig<T>& c) {
  const std::uint16_t latched = s.supervisor.latched;
  const auto absent_run = s.supervisor.absent_run;  // how long each cause has been gone (clear_faults)
  const calibration::SensorCalibrationProcedure<T> last_calibration = s.calibration;
  const bool taken = s.calibration_taken;
  reset(s, c);
  s.supervisor.latched = latched;
  s.supervisor.absent_run = absent_run;
  s.calibration = last_calibration;
  s.calibration_taken = taken;
}

// A fault found outside the step, by whoever runs it (the firmware's
// timing: safety::faults::kOverrun): latched as the supervisor's own are, so
// the next step is in the safe state and only clear_faults clears it.
template <typename T>
void latch_fault(ControlState<T>& s, std::uint16_t fault_bits) {
  s.supervisor.latched = static_cast<std::uint16_t>(s.supervisor.latched | fault_bits);
}

// A copy of a target's core (the lockstep mirror, a replay) after one of
// the target's frames: late periods latched the target's `overrun` after
// it, by the application's rule (safety/overrun_watch.hpp); the copy does
// the same from the frame's overrun status bit.
template <typename T>
void follow_target_timing(ControlState<T>& s, safety::OverrunWatch& watch, bool frame_was_late) {
  if (watch.note(frame_was_late)) latch_fault(s, safety::faults::kOverrun);
}

// After a step: a calibration that has just succeeded becomes the
// configuration's transducer lines (and the state starts over on them, as
// after an upload). True when `c` changed: a board stores it as it would an
// uploaded configuration.
template <typename T>
bool take_calibration(ControlState<T>& s, ControlConfig<T>& c) {
  if (s.calibration.report().phase != calibration::Phase::succeeded || s.calibration_taken) return false;
  c.sensors = s.calibration.calibrated(c.sensors);
  reconfigure(s, c);
  s.calibration_taken = true;
  return true;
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

// A cushion within this of atmospheric is vented (save_config's condition).
inline constexpr double kVentedCushionGaugePa = 666.6;  // 5 mmHg

// Every tank's cushion read, at the last sample, within
// kVentedCushionGaugePa of atmospheric: the bench can be left unsupervised
// for a flash erase (docs/firmware.md, save_config).
template <typename T>
bool cushions_vented(const ControlState<T>& s) {
  bool vented = true;
  for (int t = 0; t < model::kLiquidTankCount; ++t) {
    const int gas = model::tank_gas_index(t);
    vented = vented && ((s.report.usable_mask >> gas) & 1u) && s.report.measured_gauge_pa[gas] <= T(kVentedCushionGaugePa);
  }
  return vented;
}

struct CommandReply {
  CommandResult result = CommandResult::ok;
  float value_in_effect = 0.0f;
};

// The set-point a set_* command sets, as it is now held (in the command's
// unit): what its ack says, accepted or not (docs/formats.md, CommandAck).
// Held in SI, so it may differ from the value sent by the unit conversion's
// rounding.
template <typename T>
float set_point_in_effect(const ControlState<T>& s, const ControlConfig<T>& c, CommandCode code) {
  switch (code) {
    case CommandCode::set_heart_rate_bpm: return float(s.requested.heart_rate_bpm);
    case CommandCode::set_v_ref_max_ml: return float(units::m3_to_ml(s.requested.v_max_m3));
    case CommandCode::set_v_ref_min_ml: return float(units::m3_to_ml(s.requested.v_min_m3));
    case CommandCode::set_p1_ref_mmhg: return float(units::pa_to_mmhg(s.p1_ref_pa - c.bench.atmospheric_pressure_pa));
    default: return 0.0f;
  }
}

// Commands from the serial link. Set-points are range-checked; HR and V_ref
// changes take effect at the next beat.
template <typename T>
CommandReply apply_command(ControlState<T>& s, const ControlConfig<T>& c, CommandCode code, float value) {
  const T v = T(value);
  const bool finite = value == value && value - value == 0.0f;
  auto reject = [&](float now) { return CommandReply{CommandResult::rejected_out_of_range, now}; };
  switch (code) {
    case CommandCode::start:
      if (s.calibration.active()) return {CommandResult::rejected_while_calibrating, 0.0f};
      if (s.supervisor.latched != 0 || !s.ekf.initialized()) return {CommandResult::rejected_while_faulted, 0.0f};
      if (!s.running) {
        s.reference.reset(s.requested, c.control_period_s);
        s.fbl = FblMemory<T>{};
        s.running = true;
      }
      return {CommandResult::ok, 1.0f};
    case CommandCode::stop:
      s.running = false;
      s.calibration.abort(calibration::Failure::stopped);
      return {CommandResult::ok, 0.0f};
    case CommandCode::calibrate:
      // From the bench at rest: its result replaces the transducer lines
      // (take_calibration); the estimator starts again after it.
      if (s.running) return {CommandResult::rejected_while_running, 0.0f};
      if (s.calibration.active()) return {CommandResult::rejected_while_calibrating, 1.0f};
      if (s.supervisor.latched != 0) return {CommandResult::rejected_while_faulted, 0.0f};
      s.calibration.begin(c.calibration, c.bench, c.sensors, c.control_period_s);
      s.calibration_taken = false;
      s.ekf = {};
      return {CommandResult::ok, s.calibration.active() ? 1.0f : 0.0f};
    case CommandCode::set_heart_rate_bpm:
      if (!finite || !(v >= T(kMinHeartRateBpm) && v <= T(kMaxHeartRateBpm))) {
        return reject(float(s.requested.heart_rate_bpm));
      }
      s.requested.heart_rate_bpm = v;
      break;
    case CommandCode::set_v_ref_max_ml: {
      const T m3 = units::ml_to_m3(v);
      if (!finite || !(m3 > s.requested.v_min_m3 && m3 < c.safety.max_lv_volume_m3)) {
        return reject(float(units::m3_to_ml(s.requested.v_max_m3)));
      }
      s.requested.v_max_m3 = m3;
      break;
    }
    case CommandCode::set_v_ref_min_ml: {
      const T m3 = units::ml_to_m3(v);
      if (!finite || !(m3 > c.safety.min_lv_volume_m3 && m3 < s.requested.v_max_m3)) {
        return reject(float(units::m3_to_ml(s.requested.v_min_m3)));
      }
      s.requested.v_min_m3 = m3;
      break;
    }
    case CommandCode::set_p1_ref_mmhg: {
      const T pa = units::mmhg_to_pa(v);
      // Below the tanks' limit (no inlet feeds a tank from above it), and
      // below the compressor: above it g1 could never lift P1 to the target.
      if (!finite || !(pa >= T(0) && pa < c.safety.max_balance_gauge_pa && pa < c.safety.max_tank_gauge_pa &&
                       pa + c.bench.atmospheric_pressure_pa < c.bench.compressor_pressure_pa)) {
        return reject(float(units::pa_to_mmhg(s.p1_ref_pa - c.bench.atmospheric_pressure_pa)));
      }
      s.p1_ref_pa = c.bench.atmospheric_pressure_pa + pa;
      return {CommandResult::ok, set_point_in_effect(s, c, code)};
    }
    case CommandCode::clear_faults: {
      // A filter that diverged or that the samples kept contradicting would
      // latch the same fault at the next step: it starts again from the next
      // sample, as after reset.
      if (s.supervisor.latched & (safety::faults::kEstimatorDiverged | safety::faults::kSensorImplausible)) {
        s.ekf = {};
      }
      // A cause judged on the readings stays latched until it has been gone
      // for a run (the ack names what stays); the rest clear, and latch
      // again at the next step if still present.
      const std::uint16_t kept = safety::persisting_causes(s.supervisor, c.safety);
      s.supervisor.latched = kept;
      safety::restart_estimator_runs(s.supervisor);
      s.gas_balance.restart();
      if (kept != 0) return {CommandResult::rejected_cause_persists, float(kept)};
      return {CommandResult::ok, 0.0f};
    }
    case CommandCode::ping:
      return {CommandResult::ok, value};
    case CommandCode::set_ao_cushion_mmhg:
    case CommandCode::set_la_cushion_mmhg: {
      // Taken in any state; the charge acts while running (stopped, the safe
      // state vents the cushions), and a new target replaces the old one.
      const int cushion = code == CommandCode::set_ao_cushion_mmhg ? 0 : 1;
      if (!s.cushion_charge.request(c, s.p1_ref_pa, cushion, value)) return reject(s.cushion_charge.value_in_effect(cushion));
      return {CommandResult::ok, s.cushion_charge.value_in_effect(cushion)};
    }
    default:
      return {CommandResult::unknown_command, 0.0f};
  }
  s.reference.request(s.requested);
  return {CommandResult::ok, set_point_in_effect(s, c, code)};
}

}  // namespace hmcl::control
