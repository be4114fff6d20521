// One scenario run (run_scenario): the plant, the sensors and the actuators,
// the drive each period, the scenario's events, the transducer calibration
// before the run, the CSV row and the summary's samples.
#include "hmcl/sim/run/run.hpp"

#include <array>
#include <bit>
#include <cassert>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include "hmcl/model/volume_elastance.hpp"
#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/sim/files/output_file.hpp"
#include "hmcl/sim/plant/bench_plant.hpp"
#include "hmcl/sim/plant/sensor_model.hpp"
#include "hmcl/sim/scenario/control_config.hpp"
#include "hmcl/units.hpp"
#include "csv_rows.hpp"

namespace hmcl::sim {
namespace {

using units::m3_to_ml;
using units::pa_to_mmhg;

// A tank's true liquid or gas space below this is a bench event (run_summary.hpp).
constexpr double kTankMarginM3 = 1e-6;

// Bits of the CSV's bench_event: 1, 2, 4 the LV, AO, LA tank ran dry; 8, 16,
// 32 it ran full.
unsigned bench_events(const model::BenchParameters<double>& bench, const model::BenchState<double>& x) {
  const double volume[3] = {x[model::kLvLiquidVolume], x[model::kAoLiquidVolume], x[model::kLaLiquidVolume]};
  const double total[3] = {bench.lv.total_volume_m3, bench.ao.total_volume_m3, bench.la.total_volume_m3};
  unsigned bits = 0;
  for (int t = 0; t < 3; ++t) {
    if (volume[t] < kTankMarginM3) bits |= 1u << t;
    if (total[t] - volume[t] < kTankMarginM3) bits |= 8u << t;
  }
  return bits;
}

std::unique_ptr<Drive> make_drive(const Scenario& s, const SensorModel& sensors) {
  if (s.drive == DriveKind::open_loop) return make_open_loop_drive(s, sensors);
  return make_closed_loop_drive(s);
}

// The valves as built: a DAC code gives a current, the current and the true
// pressure drop give the conductance through the valve's characteristic.
class ActuatorModel {
 public:
  explicit ActuatorModel(const Scenario& s)
      : characteristic_(valve_characteristic<double>(s.valves)),
        drives_(valve_drives<double>(s)),
        map_error_(1.0 + s.plant_mismatch.valve_map_error_percent / 100.0),
        leak_(s.plant_mismatch.valve_leak_kg_per_pa_s),
        g_max_(s.g_max) {
    stuck_.fill(kNotStuck);
  }

  // A valve stuck (a scenario fault): its true conductance is g_max (open)
  // or 0 (closed) whatever its code, from now on.
  void stick(int valve, bool open) { stuck_[std::size_t(valve)] = open ? g_max_[valve] : 0.0; }
  // A gas leak of tank t to atmosphere (a scenario fault): in parallel with
  // the tank's vent, which also leads to atmosphere.
  void add_gas_leak(int tank, double kg_per_pa_s) { fault_leak_[std::size_t(vent_of(tank))] += kg_per_pa_s; }

  // What the bench passes for what the controller asked (codes or an open
  // loop's conductances): the faults applied on top.
  void apply_faults(model::GasConductances<double>& g) const {
    for (int v = 0; v < layout::kGasValveCount; ++v) {
      const auto i = std::size_t(v);
      if (!std::isnan(stuck_[i])) g[v] = stuck_[i];
      g[v] += fault_leak_[i];
    }
  }

  model::GasConductances<double> conductances(const model::BenchParameters<double>& bench,
                                              const model::BenchPressures<double>& p,
                                              const std::array<std::uint16_t, layout::kGasValveCount>& codes) const {
    const auto drop = model::gas_valve_pressure_differences(bench, p);
    model::GasConductances<double> g;
    for (int v = 0; v < layout::kGasValveCount; ++v) {
      g[v] = map_error_ * io::conductance_for_current(characteristic_, drives_[v],
                                                      io::current_for_code(drives_[v], codes[v]), drop[v]) +
             leak_[std::size_t(v)];
    }
    return g;
  }

 private:
  io::ValveCharacteristic<double> characteristic_;
  std::array<io::ValveDrive<double>, layout::kGasValveCount> drives_;
  static constexpr double kNotStuck = std::numeric_limits<double>::quiet_NaN();
  static int vent_of(int tank) {
    return tank == model::kLvTank ? model::kLvVentValve : tank == model::kAoTank ? model::kAoVentValve : model::kLaVentValve;
  }
  double map_error_;  // the valves as built pass this times what the map says
  std::array<double, 7> leak_;  // and this much when shut
  model::GasConductances<double> g_max_;
  std::array<double, 7> stuck_{};  // a stuck valve's conductance, or kNotStuck
  std::array<double, 7> fault_leak_{};  // leaks the fault events added
};

// The longest a calibration may take (its phases add up to 13.5 s) before
// the run gives up on the controller.
constexpr double kCalibrationTimeoutS = 25.0;

// The transducer calibration (calibration.run): the simulated bench at rest,
// the drive's calibrate command, periods until the procedure ends. The
// sensors' clock runs on into the run (their drift does not restart).
calibration::CalibrationReport<double> calibrate_at_rest(const Scenario& s, Drive& drive, SensorModel& sensors,
                                                         const ActuatorModel& actuators, double& sensor_clock_s) {
  const double dt = s.control_period_s;
  BenchPlant plant(s.plant_bench(), s.plant, s.rest_state());
  const auto accepted = drive.command(telemetry::CommandCode::calibrate, 0.0f);
  if (accepted != telemetry::CommandResult::ok) {
    throw RunError(std::string("the controller refused the calibrate command: ") + telemetry::to_string(accepted));
  }
  const long limit = long(std::ceil(kCalibrationTimeoutS / dt));
  for (long i = 0; i < limit; ++i) {
    const auto p = model::bench_pressures(s.bench, plant.state());
    const AdcSample sample = sensors.sample(p, sensor_clock_s);
    sensor_clock_s += dt;
    DriveStep d = drive.step(-1 - i, sample);  // before the run: negative period numbers
    if (d.drives_valve_codes) d.conductances = actuators.conductances(s.bench, p, d.dac_codes);
    plant.advance(d.conductances, dt);
    if (!(d.status & telemetry::status_bits::kCalibrating)) {
      const auto report = drive.calibration_report();
      if (!report) throw RunError("the controller ended the calibration without a report");
      return *report;
    }
  }
  throw RunError("the calibration did not end within " + format_number(kCalibrationTimeoutS) + " s");
}

// What a failure says about the bench, and what to do (docs/control.md §9).
std::string calibration_failure_message(const calibration::CalibrationReport<double>& r) {
  using calibration::Failure;
  // Two decimals: the readings resolve ≈ 0.01 mmHg.
  const auto two_decimals = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.2f", v);
    return std::string(text);
  };
  const std::string mmhg = two_decimals(units::pa_to_mmhg(r.failure_value));
  std::string what = "the transducer calibration failed: " + calibration_failure_text(r);
  switch (r.failure) {
    case Failure::fill_not_stated: return what + ": the total fill (calibration.total_fill_m3) is not stated";
    case Failure::channel_missing: return what + ": it gave no usable sample (railed, or not converting)";
    case Failure::unstable: return what + ": its reading moved " + mmhg + " mmHg within a window (the bench was not at rest, or the transducer drifts)";
    case Failure::noisy: return what + ": its scatter is " + mmhg + " mmHg, far above the configured noise";
    case Failure::offset_out_of_range: return what + ": it reads " + mmhg + " mmHg at zero gauge (calibration.max_offset_mmhg)";
    case Failure::stuck: return what + ": it rose " + mmhg + " mmHg while the bench rose to the hold pressure (stuck, or its line is disconnected)";
    case Failure::span_out_of_range: return what + ": its span is off by " + two_decimals(100.0 * r.failure_value) + " % (calibration.max_span_error)";
    case Failure::pressure_not_reached: return what + ": Tank 1 stayed " + mmhg + " mmHg below the hold pressure (no supply, or a large leak)";
    case Failure::leak: return what + ": the joined gas spaces fell during the hold, this channel the most (" + mmhg + " mmHg): a leak — a valve seat or a fitting";
    case Failure::zero_moved: return what + ": its zero moved " + mmhg + " mmHg between the two zero windows (the transducer drifts, or the liquid moved)";
    case Failure::fault: return what + ": the supervisor latched a fault";
    case Failure::stopped: return what + ": a stop command ended it";
    case Failure::none: break;
  }
  return what;
}

}  // namespace

CalibrationFailed::CalibrationFailed(const calibration::CalibrationReport<double>& report)
    : RunError(calibration_failure_message(report)), report_(report) {}

RunSummary run_scenario(const Scenario& s, const RunOutputs& outputs) {
  const SensorModel sensors(s.sensors, s.bench.atmospheric_pressure_pa, s.seed);
  const auto drive = make_drive(s, sensors);
  return run_scenario(s, outputs, *drive);
}

RunSummary run_scenario(const Scenario& s, const RunOutputs& outputs, Drive& drive) {
  const double dt = s.control_period_s;
  const long periods = s.period_count();

  BenchPlant plant(s.plant_bench(), s.plant, s.initial_state());
  SensorModel sensors(s.sensors, s.bench.atmospheric_pressure_pa, s.seed);
  OutputFile own_csv(outputs.csv ? std::nullopt : outputs.csv_path);  // whole, or kept as .partial
  OutputFile& csv = outputs.csv ? *outputs.csv : own_csv;
  if (csv.failed()) throw RunError("cannot write CSV '" + csv.path() + "'");
  if (csv.get()) std::fputs(csv_header().c_str(), csv.get());
  SummaryAccumulator acc(s.summary_beats, model::total_liquid_volume(s.initial_state()));
  ActuatorModel actuators(s);
  const double atm = s.bench.atmospheric_pressure_pa;

  double hr_bpm = s.heart_rate_bpm, r_ao = s.r_ao_dyn_s_cm5 * s.plant_mismatch.r_ao_factor,
         r_sys = s.r_sys_dyn_s_cm5 * s.plant_mismatch.r_sys_factor,
         r_m = s.r_mitral_dyn_s_cm5 * s.plant_mismatch.r_mitral_factor;
  acc.set_conditions({hr_bpm, r_ao, r_sys, r_m});
  double sensor_clock_s = 0.0;
  std::optional<calibration::CalibrationReport<double>> calibration;
  if (s.calibration.run) {
    calibration = calibrate_at_rest(s, drive, sensors, actuators, sensor_clock_s);
    if (calibration->phase != calibration::Phase::succeeded) {
      csv.abandon();
      throw CalibrationFailed(*calibration);
    }
  }
  double v_lv_min_controlled = kNotAvailable, v_lv_max_controlled = kNotAvailable;
  std::size_t next_event = 0;
  std::array<long, 3> tank_dry{}, tank_full{};
  double first_bench_event_s = kNotAvailable;
  const auto started = std::chrono::steady_clock::now();
  for (long k = 0; k < periods; ++k) {
    const double t = double(k) * dt;
    // Events due by now, in file order.
    while (next_event < s.events.size() && s.events[next_event].t_s <= t + 0.5 * dt) {
      const ScenarioEvent& e = s.events[next_event++];
      if (e.kind == ScenarioEvent::Kind::set_resistance) {
        if (e.resistance_key == "r_ao_dyn_s_cm5") r_ao = e.value;
        if (e.resistance_key == "r_sys_dyn_s_cm5") r_sys = e.value;
        if (e.resistance_key == "r_mitral_dyn_s_cm5") r_m = e.value;
        plant.set_resistances(units::dyn_s_cm5_to_pa_s_m3(r_m), units::dyn_s_cm5_to_pa_s_m3(r_ao),
                              units::dyn_s_cm5_to_pa_s_m3(r_sys));
      } else if (e.kind == ScenarioEvent::Kind::set_sensor_bias) {
        sensors.set_bias_mmhg(e.sensor_channel, e.value);
      } else if (e.kind == ScenarioEvent::Kind::set_sensor_drift) {
        sensors.set_drift_mmhg_per_min(e.sensor_channel, e.value, sensor_clock_s + t);
      } else if (e.kind == ScenarioEvent::Kind::sensor_open) {
        sensors.fail(e.sensor_channel, SensorModel::Failure::open);
      } else if (e.kind == ScenarioEvent::Kind::sensor_short) {
        sensors.fail(e.sensor_channel, SensorModel::Failure::shorted);
      } else if (e.kind == ScenarioEvent::Kind::sensor_stuck) {
        sensors.fail(e.sensor_channel, SensorModel::Failure::stuck);
      } else if (e.kind == ScenarioEvent::Kind::sensor_noise) {
        sensors.set_extra_noise_mmhg(e.sensor_channel, e.value);
      } else if (e.kind == ScenarioEvent::Kind::valve_stuck_open || e.kind == ScenarioEvent::Kind::valve_stuck_closed) {
        actuators.stick(e.valve, e.kind == ScenarioEvent::Kind::valve_stuck_open);
      } else if (e.kind == ScenarioEvent::Kind::gas_leak) {
        actuators.add_gas_leak(e.tank, e.value);
      } else if (e.kind == ScenarioEvent::Kind::supply_loss) {
        plant.set_compressor_pressure(atm);
      } else if (e.kind == ScenarioEvent::Kind::liquid_leak) {
        plant.set_liquid_leak(e.tank, units::ml_to_m3(e.value));
      } else if (e.kind == ScenarioEvent::Kind::link_garbage) {
        if (!drive.inject_link_garbage(static_cast<std::size_t>(e.value))) {
          csv.abandon();
          throw RunError(e.name + ": fault.link_garbage_bytes needs a drive with a link (hmcl-sim checks before the run)");
        }
      } else if (e.kind == ScenarioEvent::Kind::step_load) {
        const auto result = drive.command(telemetry::CommandCode::test_step_load, float(e.value));
        if (result != telemetry::CommandResult::ok) {
          csv.abandon();
          throw RunError(e.name + " (t = " + format_number(e.t_s) + " s): fault.step_load_instructions: the target " +
                         "refused test_step_load (" + telemetry::to_string(result) +
                         "): only the emulated board (--target qemu) and the host's application (--log) have the hook");
        }
      } else {
        const auto code = e.command_code;
        const auto result = drive.command(code, float(e.value));
        if (result != telemetry::CommandResult::ok) {
          csv.abandon();
          throw RunError(e.name + " (t = " + format_number(e.t_s) + " s): the controller refused the command: " +
                         telemetry::to_string(result));
        }
        if (code == telemetry::CommandCode::set_heart_rate_bpm) hr_bpm = e.value;
      }
      acc.set_conditions({hr_bpm, r_ao, r_sys, r_m});
    }
    const auto x = plant.state();
    const auto p = model::bench_pressures(s.bench, x);
    const AdcSample sample = sensors.sample(p, sensor_clock_s + t);
    DriveStep d = drive.step(k, sample);
    if (d.drives_valve_codes) d.conductances = actuators.conductances(s.bench, p, d.dac_codes);
    actuators.apply_faults(d.conductances);
    const auto theta = plant.valve_opening();
    const auto flows = model::bench_flows(plant.bench(), p, plant.conductances(), theta);
    const unsigned bench_event = bench_events(plant.bench(), x);
    for (int tank = 0; tank < 3; ++tank) {
      tank_dry[tank] += (bench_event >> tank) & 1u;
      tank_full[tank] += (bench_event >> (3 + tank)) & 1u;
    }
    if (bench_event != 0 && std::isnan(first_bench_event_s)) first_bench_event_s = t;
    if (d.status & telemetry::status_bits::kRunning) {
      const double v = x[model::kLvLiquidVolume];
      v_lv_min_controlled = std::isnan(v_lv_min_controlled) ? v : std::min(v_lv_min_controlled, v);
      v_lv_max_controlled = std::isnan(v_lv_max_controlled) ? v : std::max(v_lv_max_controlled, v);
    }
    if (csv.get()) write_row(csv.get(), t, s.bench, plant.bench(), x, p, flows, theta, d, bench_event);

    const double head_m3 = ((sample.valid_mask & 0b110) == 0b110)
                               ? sensors.pa_per_count() *
                                     (double(sample.counts[model::kLvPressure]) -
                                      double(sample.counts[model::kLvGasPressure])) /
                                     s.bench.head_per_volume(s.bench.lv)
                               : kNotAvailable;
    acc.add({.beat_index = d.beat_index,
             .p_lv_pa_gauge = p[model::kLvPressure] - atm,
             .p_ao_pa_gauge = p[model::kAoPressure] - atm,
             .p_la_pa_gauge = p[model::kLaPressure] - atm,
             .v_lv_m3 = x[model::kLvLiquidVolume],
             .total_liquid_m3 = model::total_liquid_volume(x),
             .aortic_flow_m3_per_s = flows.aortic_m3_per_s,
             .mitral_flow_m3_per_s = flows.mitral_m3_per_s,
             .v_ref_m3 = d.v_ref_m3,
             .v_lv_estimate_m3 = d.v_lv_estimate_m3,
             .v_lv_head_difference_m3 = head_m3,
             .mitral_open = theta.mitral > 0.5,
             .aortic_open = theta.aortic > 0.5,
             .lv_inlet_open = d.conductances[model::kLvInletValve] > 0.0,
             .lv_vent_open = d.conductances[model::kLvVentValve] > 0.0,
             .status = d.status,
             .fault_code = d.fault_code,
             .r_ao_estimate_pa_s_per_m3 = d.r_ao_estimate_pa_s_per_m3,
             .r_sys_estimate_pa_s_per_m3 = d.r_sys_estimate_pa_s_per_m3,
             .r_mitral_estimate_pa_s_per_m3 = d.r_mitral_estimate_pa_s_per_m3,
             .model_disagreement = d.model_disagreement,
             .t_s = t,
             .supervisor = d.supervisor});
    try {
      plant.advance(d.conductances, dt);
    } catch (const std::runtime_error& e) {
      csv.abandon();
      throw RunError(std::string(e.what()) + (csv.get() ? " (rows so far kept in " + csv.partial_path() + ")" : ""));
    }
  }
  acc.note_total_liquid(model::total_liquid_volume(plant.state()));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!own_csv.commit()) throw RunError("cannot write CSV '" + csv.path() + "' (disk full?)");
  RunSummary summary = acc.finish(double(periods) * dt, wall);
  summary.tank_dry_periods = tank_dry;
  summary.tank_full_periods = tank_full;
  summary.first_bench_event_s = first_bench_event_s;
  summary.v_lv_min_under_control_ml = units::m3_to_ml(v_lv_min_controlled);
  summary.v_lv_max_under_control_ml = units::m3_to_ml(v_lv_max_controlled);
  summary.calibration = calibration;
  const auto stats = plant.statistics();
  summary.plant_steps = stats.steps;
  summary.plant_rhs_evaluations = stats.rhs_evaluations;
  return summary;
}

}  // namespace hmcl::sim
