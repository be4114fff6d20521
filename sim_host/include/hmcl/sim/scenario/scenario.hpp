// Scenario files: JSON with units in the key names (docs/formats.md).
// A scenario is the defaults file, overlaid by a scenario file, overlaid by
// command-line --set key=value overrides (dotted paths). Unknown keys, wrong
// types and out-of-range values are ConfigErrors naming the key.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hmcl/control/command.hpp"
#include "hmcl/control/control_config.hpp"
#include "hmcl/model/bench_model.hpp"
#include "hmcl/sim/plant/bench_plant.hpp"
#include "hmcl/sim/plant/sensor_model.hpp"
#include "hmcl/sim/scenario/hemodynamic_targets.hpp"

namespace hmcl::sim {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string key, const std::string& message)
      : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

enum class DriveKind { closed_loop, open_loop };
enum class CoreScalar { float32, float64 };

struct InitialConditions {
  double p1_mmhg = 0.0;
  double lv_liquid_ml = 0.0, ao_liquid_ml = 0.0, la_liquid_ml = 0.0;
  double lv_gas_mmhg = 0.0, ao_gas_mmhg = 0.0, la_gas_mmhg = 0.0;
};

struct OpenLoopSettings {
  double systole_fraction = 0.0;
  double g2_open_kg_per_pa_s = 0.0;
  double g3_open_kg_per_pa_s = 0.0;
  double a_p1 = 0.0;
};

struct ValveSettings {
  double full_scale_current_ma = 0.0;
  int dac_bits = 12;
  std::vector<double> characteristic_current_ma;
  std::vector<double> characteristic_pressure_difference_mmhg;
  std::vector<std::vector<double>> characteristic_fraction;  // [pressure][current]
};

// How the simulated bench differs from what the controller is configured
// with (the controller is not told): its path resistances are these factors
// times the configured ones from the start, and its gas valves pass this much
// more than the valve map says.
struct PlantMismatch {
  double r_ao_factor = 1.0, r_sys_factor = 1.0, r_mitral_factor = 1.0;
  double valve_map_error_percent = 0.0;
  // Each gas valve passes this much even when shut (a worn seat: a leak).
  std::array<double, 7> valve_leak_kg_per_pa_s{};
};

// The transducer calibration before the run (docs/control.md §9): on the
// simulated bench at rest, through the controller's calibrate command.
struct CalibrationRun {
  bool run = false;
  // The user states the fill this far from the truth (calibration.total_fill_m3).
  double fill_error_ml = 0.0;
};

// Something that happens during a run at a given time: a plant resistance
// changes (a clamp on a tube: the controller is not told), or a command
// arrives as it would over the serial link.
struct ScenarioEvent {
  double t_s = 0.0;
  enum class Kind {
    set_resistance, set_sensor_bias, set_sensor_drift, command,
    // Faults (the `fault.` keys, docs/formats.md "Faults"): the bench changes, the controller is not told.
    sensor_open, sensor_short, sensor_stuck, sensor_noise, valve_stuck_open, valve_stuck_closed, supply_loss,
    gas_leak, liquid_leak, link_garbage, step_load,
  } kind = Kind::command;
  std::string resistance_key;  // r_ao_dyn_s_cm5, r_sys_dyn_s_cm5 or r_mitral_dyn_s_cm5
  // set_sensor_bias: sensors.bias_mmhg[channel] becomes value; set_sensor_drift:
  // sensors.drift_mmhg_per_min[channel] does, from then on
  int sensor_channel = 0;
  int valve = 0;  // valve_stuck_*: the gas valve, 0 = g1 … 6 = g7
  int tank = 0;   // gas_leak, liquid_leak: 0 LV, 1 AO, 2 LA
  control::CommandCode command_code = control::CommandCode::start;
  double value = 0.0;
  std::string name;            // "events[i]", for messages
};

struct Scenario {
  std::string name;
  std::string description;
  DriveKind drive = DriveKind::closed_loop;
  double duration_s = 0.0;
  double control_period_s = 0.0;
  std::uint64_t seed = 0;
  int summary_beats = 0;
  double heart_rate_bpm = 0.0;
  double v_ref_max_ml = 0.0;
  double v_ref_min_ml = 0.0;
  double p1_ref_mmhg = 0.0;
  double r_ao_dyn_s_cm5 = 0.0;
  double r_sys_dyn_s_cm5 = 0.0;
  double r_mitral_dyn_s_cm5 = 0.0;
  model::BenchParameters<double> bench;  // SI, with the three resistances
  InitialConditions initial;
  model::GasConductances<double> g_max = model::GasConductances<double>::Zero();
  PlantOptions plant;
  PlantMismatch plant_mismatch;
  CalibrationRun calibration;
  SensorSettings sensors;
  OpenLoopSettings open_loop;
  CoreScalar core_scalar = CoreScalar::float64;
  ValveSettings valves;
  // The controller's fields the simulator only hands on (the field table's
  // kForwarded rows: estimator tuning, reference shape, control law and
  // gains, safety limits), in SI; control_config() copies them.
  control::ControlConfig<double> tuning;
  std::vector<double> sweep_heart_rates_bpm;
  std::vector<ScenarioEvent> events;  // in time order
  // What the scenario was made for (`targets`, 0: none; the fit writes the
  // ones it met): only compared and plotted, they set nothing.
  FitTargets targets;
  nlohmann::json document;  // the merged, validated document

  model::BenchState<double> initial_state() const;
  // The bench at rest before a run (the transducer calibration's start):
  // every gas space at atmospheric pressure, the initial liquid at one head.
  model::BenchState<double> rest_state() const;
  // The bench as built: the configured one with the plant's resistance factors.
  model::BenchParameters<double> plant_bench() const;
  // Control periods in the run: t = k·control_period_s for k < period_count().
  long period_count() const;
  // The same scenario at another heart rate (for sweeps).
  Scenario at_heart_rate(double bpm) const;
};

struct ScenarioRequest {
  std::optional<std::string> file;           // a scenario file path
  std::optional<std::string> name;           // or a shipped scenario: pv, as, svr, hr, as-step, svr-step
  std::vector<std::string> overrides;        // "key.path=value"
  std::optional<double> duration_s;
  std::optional<std::uint64_t> seed;
};

// The shortest text that reads back as `v`, for messages: a value just out
// of range never shows as the bound it broke (250.000001, not 250).
std::string format_number(double v);

// Folder of the shipped scenario files (HMCL_SCENARIO_DIR overrides it).
std::string scenario_directory();

Scenario load_scenario(const ScenarioRequest& request);
// load_scenario for a scenario file already in memory: `text` is what the
// file `request.file` holds (it is not read; it names the file in messages).
Scenario load_scenario_text(const std::string& text, const ScenarioRequest& request);

// Builds a Scenario from an already merged document (validates it).
Scenario scenario_from_document(const nlohmann::json& document);

}  // namespace hmcl::sim
