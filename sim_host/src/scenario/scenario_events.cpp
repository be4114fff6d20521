// A scenario's events read from its document and checked (scenario_events.hpp),
// and the check that a run is long enough for its summary window.
#include "scenario_events.hpp"

#include <cmath>
#include <string_view>

#include "hmcl/control/command.hpp"
#include "hmcl/control/reference_generator.hpp"

namespace hmcl::sim {
namespace {

using nlohmann::json;

struct CommandSpec {
  const char* name;
  control::CommandCode code;
  bool takes_value;
  double lo, hi;  // accepted values (the control step checks again)
};
constexpr CommandSpec kEventCommands[] = {
    {"start", control::CommandCode::start, false, 0, 0},
    {"stop", control::CommandCode::stop, false, 0, 0},
    {"set_heart_rate_bpm", control::CommandCode::set_heart_rate_bpm, true, hmcl::control::kMinHeartRateBpm, hmcl::control::kMaxHeartRateBpm},
    {"set_v_ref_max_ml", control::CommandCode::set_v_ref_max_ml, true, 1.0, 10000.0},
    {"set_v_ref_min_ml", control::CommandCode::set_v_ref_min_ml, true, 1.0, 10000.0},
    {"set_p1_ref_mmhg", control::CommandCode::set_p1_ref_mmhg, true, 0.0, 1000.0},
    {"clear_faults", control::CommandCode::clear_faults, false, 0, 0},
    {"set_ao_cushion_mmhg", control::CommandCode::set_ao_cushion_mmhg, true, 0.0, 1000.0},
    {"set_la_cushion_mmhg", control::CommandCode::set_la_cushion_mmhg, true, 0.0, 1000.0},
};
constexpr const char* kEventResistances[] = {"r_ao_dyn_s_cm5", "r_sys_dyn_s_cm5", "r_mitral_dyn_s_cm5"};

// The fault keys (docs/formats.md "Faults"): `fault.<name>[i]`, i a sensor
// channel (0..6), a gas valve (0 = g1 .. 6 = g7) or a tank (0 LV, 1 AO, 2 LA);
// supply_loss has no index. Those with a value take it in (0, max].
struct FaultSpec {
  const char* name;
  ScenarioEvent::Kind kind;
  int indices;  // how many the brackets may name; 0: no brackets
  double max_value;  // 0: takes no value
  const char* unit;
};
constexpr FaultSpec kFaults[] = {
    {"sensor_open", ScenarioEvent::Kind::sensor_open, 7, 0.0, ""},
    {"sensor_short", ScenarioEvent::Kind::sensor_short, 7, 0.0, ""},
    {"sensor_stuck", ScenarioEvent::Kind::sensor_stuck, 7, 0.0, ""},
    {"sensor_noise_mmhg", ScenarioEvent::Kind::sensor_noise, 7, 100.0, " mmHg"},
    {"valve_stuck_open", ScenarioEvent::Kind::valve_stuck_open, 7, 0.0, ""},
    {"valve_stuck_closed", ScenarioEvent::Kind::valve_stuck_closed, 7, 0.0, ""},
    {"supply_loss", ScenarioEvent::Kind::supply_loss, 0, 0.0, ""},
    {"gas_leak_kg_per_pa_s", ScenarioEvent::Kind::gas_leak, 3, 1e-6, " kg/(Pa s)"},
    {"liquid_leak_ml_per_s", ScenarioEvent::Kind::liquid_leak, 3, 100.0, " ml/s"},
    {"link_garbage_bytes", ScenarioEvent::Kind::link_garbage, 0, 100000.0, " bytes"},
    {"step_load_instructions", ScenarioEvent::Kind::step_load, 0, 1.0e6, " instructions"},
};
constexpr const char* kFaultList =
    "fault.sensor_open[0..6], fault.sensor_short[0..6], fault.sensor_stuck[0..6], fault.sensor_noise_mmhg[0..6], "
    "fault.valve_stuck_open[0..6], fault.valve_stuck_closed[0..6], fault.supply_loss, "
    "fault.gas_leak_kg_per_pa_s[0..2], fault.liquid_leak_ml_per_s[0..2], fault.link_garbage_bytes, "
    "fault.step_load_instructions";

}  // namespace

std::vector<ScenarioEvent> parse_events(const json& list, const Scenario& s) {
  std::vector<ScenarioEvent> events;
  double previous_t = 0.0;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = "events[" + std::to_string(i) + "]";
    const json& e = list[i];
    if (!e.is_object()) throw ConfigError(at, "key '" + at + "' must be an object");
    for (const auto& [key, value] : e.items()) {
      if (key != "t_s" && key != "set" && key != "command" && key != "value") {
        throw ConfigError(at + "." + key, "unknown key '" + at + "." + key + "' (an event has t_s, set or command, value)");
      }
      if ((key == "set" || key == "command") && !value.is_string()) {
        throw ConfigError(at + "." + key, "key '" + at + "." + key + "' must be a string");
      }
      if ((key == "t_s" || key == "value") && !value.is_number()) {
        throw ConfigError(at + "." + key, "key '" + at + "." + key + "' must be a number");
      }
    }
    ScenarioEvent ev;
    ev.name = at;
    if (!e.contains("t_s")) throw ConfigError(at + ".t_s", "key '" + at + ".t_s' is missing");
    ev.t_s = e["t_s"].get<double>();
    if (!(ev.t_s >= previous_t)) {
      throw ConfigError(at + ".t_s", "key '" + at + ".t_s' = " + format_number(ev.t_s) +
                                         " is before the previous event (" + format_number(previous_t) + " s)");
    }
    // The run applies an event at the first period starting after t_s − Δt/2 (run.cpp).
    const double last_period_s = double(s.period_count() - 1) * s.control_period_s;
    if (!(ev.t_s <= last_period_s + 0.5 * s.control_period_s)) {
      const double shown_s = std::round(last_period_s * 1e9) / 1e9;  // 6.999, not 6.9990000000000006
      throw ConfigError(at + ".t_s", "key '" + at + ".t_s' = " + format_number(ev.t_s) +
                                         " s is after the end of the run (its last period starts at " +
                                         format_number(shown_s) + " s): it would never happen");
    }
    previous_t = ev.t_s;
    if (e.contains("set") == e.contains("command")) {
      throw ConfigError(at, "key '" + at + "' needs exactly one of 'set' (a resistance or a sensor bias) or 'command'");
    }
    // An event's value, which must be there and inside `range` (its text for the message).
    auto required_value = [&](auto inside, const std::string& range) {
      if (!e.contains("value")) throw ConfigError(at + ".value", "key '" + at + ".value' is missing");
      const double value = e["value"].get<double>();
      if (!inside(value)) {
        throw ConfigError(at + ".value",
                          "key '" + at + ".value' = " + format_number(value) + " is out of range " + range);
      }
      return value;
    };
    const std::string set = e.contains("set") ? e["set"].get<std::string>() : std::string();
    constexpr std::string_view kBias = "sensors.bias_mmhg[";
    constexpr std::string_view kDrift = "sensors.drift_mmhg_per_min[";
    const bool bias = set.rfind(kBias, 0) == 0, drift = set.rfind(kDrift, 0) == 0;
    if (set.rfind("fault.", 0) == 0) {
      const std::string rest = set.substr(6);
      const FaultSpec* spec = nullptr;
      int index = 0;
      for (const auto& f : kFaults) {
        const std::string name = f.name;
        if (rest.rfind(name, 0) != 0) continue;
        const std::string tail = rest.substr(name.size());
        const bool no_index = f.indices == 0 && tail.empty();
        const bool one_index = f.indices > 0 && tail.size() == 3 && tail[0] == '[' && tail[2] == ']' &&
                               tail[1] >= '0' && tail[1] < char('0' + f.indices);
        if (no_index || one_index) {
          spec = &f;
          index = one_index ? tail[1] - '0' : 0;
        }
      }
      if (!spec) {
        throw ConfigError(at + ".set", "key '" + at + ".set' = '" + set + "' is not one of: " + kFaultList);
      }
      ev.kind = spec->kind;
      ev.sensor_channel = ev.valve = ev.tank = index;
      if (spec->kind == ScenarioEvent::Kind::step_load) {
        // A whole number of instructions; 0 ends the load (the command's own range).
        ev.value = required_value([max = spec->max_value](double v) { return v >= 0.0 && v <= max && v == std::floor(v); },
                                  "a whole number in [0, " + format_number(spec->max_value) + "] instructions");
      } else if (spec->max_value > 0.0) {
        std::string range = "(0, ";
        range += format_number(spec->max_value);
        range += ']';
        range += spec->unit;
        const double max = spec->max_value;
        ev.value = required_value([max](double v) { return v > 0.0 && v <= max; }, range);
      } else if (e.contains("value")) {
        throw ConfigError(at + ".value", "key '" + at + ".value': " + set + " takes no value (the fault is on from t_s)");
      }
    } else if (bias || drift) {
      // "sensors.bias_mmhg[i]": one transducer's offset becomes value (mmHg);
      // "sensors.drift_mmhg_per_min[i]": it drifts at value from then on.
      const std::string_view prefix = bias ? kBias : kDrift;
      const std::string index = set.substr(prefix.size());
      if (index.size() != 2 || index[0] < '0' || index[0] > '6' || index[1] != ']') {
        const std::string base(prefix.substr(0, prefix.size() - 1));
        throw ConfigError(at + ".set", "key '" + at + ".set' = '" + set + "': a sensor event names " + base +
                                           "[0] .. " + base + "[6]");
      }
      ev.kind = bias ? ScenarioEvent::Kind::set_sensor_bias : ScenarioEvent::Kind::set_sensor_drift;
      ev.sensor_channel = index[0] - '0';
      ev.value = bias ? required_value([](double v) { return v >= -100.0 && v <= 100.0; }, "[-100, 100] mmHg")
                      : required_value([](double v) { return v >= -60.0 && v <= 60.0; }, "[-60, 60] mmHg/min");
    } else if (e.contains("set")) {
      ev.kind = ScenarioEvent::Kind::set_resistance;
      ev.resistance_key = set;
      bool known = false;
      for (const char* k : kEventResistances) known = known || ev.resistance_key == k;
      if (!known) {
        throw ConfigError(at + ".set", "key '" + at + ".set' = '" + ev.resistance_key +
                                           "' is not one of: r_ao_dyn_s_cm5, r_sys_dyn_s_cm5, r_mitral_dyn_s_cm5, "
                                           "sensors.bias_mmhg[0..6], sensors.drift_mmhg_per_min[0..6], " + kFaultList);
      }
      ev.value = required_value([](double v) { return v > 0.0 && v <= 1.0e6; }, "(0, 1e6]");
    } else {
      if (s.drive != DriveKind::closed_loop) {
        throw ConfigError(at + ".command", "key '" + at + ".command': commands need drive = closed_loop");
      }
      const std::string name = e["command"].get<std::string>();
      const CommandSpec* spec = nullptr;
      for (const auto& c : kEventCommands) if (name == c.name) spec = &c;
      if (!spec) {
        throw ConfigError(at + ".command", "key '" + at + ".command' = '" + name +
                                               "' is not one of: start, stop, set_heart_rate_bpm, set_v_ref_max_ml, "
                                               "set_v_ref_min_ml, set_p1_ref_mmhg, clear_faults, set_ao_cushion_mmhg, set_la_cushion_mmhg");
      }
      ev.kind = ScenarioEvent::Kind::command;
      ev.command_code = spec->code;
      if (spec->takes_value) {
        // (appended piece by piece: "[" + … trips GCC 12's false -Wrestrict here)
        std::string range(1, '[');
        range += format_number(spec->lo);
        range += ", ";
        range += format_number(spec->hi);
        range += ']';
        ev.value = required_value([&](double v) { return v >= spec->lo && v <= spec->hi; }, range);
      }
    }
    events.push_back(ev);
  }
  return events;
}

namespace {

// Beats the run begins, as its drive makes them: the open loop's from t = 0,
// the core's from its start after period 0, each at the rate requested when
// it begins (set_heart_rate_bpm events). A stop event ends the beats on
// purpose and is not counted against the summary (hmcl-sim says when its
// window came out short). A beat beginning within two periods of the end is
// not counted: the run's period grid may place it one period later.
int beats_begun(const Scenario& s, double heart_rate_bpm) {
  const double last_counted_s = double(s.period_count() - 2) * s.control_period_s;
  double requested_bpm = heart_rate_bpm;
  auto event = s.events.begin();
  int begun = 0;
  for (double beat_s = s.drive == DriveKind::closed_loop ? s.control_period_s : 0.0; beat_s <= last_counted_s;
       beat_s += 60.0 / requested_bpm) {
    for (; event != s.events.end() && event->t_s <= beat_s; ++event) {
      if (event->kind == ScenarioEvent::Kind::command && event->command_code == control::CommandCode::set_heart_rate_bpm) {
        requested_bpm = event->value;
      }
    }
    ++begun;
  }
  return begun;
}

}  // namespace

void check_summary_window(const Scenario& s, double heart_rate_bpm, const std::string& which_run) {
  const int begun = beats_begun(s, heart_rate_bpm);
  if (begun >= s.summary_beats + 1) return;
  throw ConfigError("duration_s", "key 'duration_s' = " + format_number(s.duration_s) + " s begins " +
                                      std::to_string(begun) + " beats at " + format_number(heart_rate_bpm) +
                                      " bpm" + (s.events.empty() ? "" : " (with its events)") + which_run +
                                      "; summary_beats = " + std::to_string(s.summary_beats) + " needs " +
                                      std::to_string(s.summary_beats + 1) +
                                      " (a beat is complete once the next has begun)");
}

}  // namespace hmcl::sim
