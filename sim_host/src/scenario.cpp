#include "hmcl/sim/scenario.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <span>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "hmcl/config/blob_error.hpp"
#include "hmcl/control/command.hpp"
#include "hmcl/config/fields.hpp"
#include "hmcl/config/validate.hpp"
#include "hmcl/config/visit_fields.hpp"
#include "hmcl/control/reference_generator.hpp"
#include "hmcl/model/tank.hpp"
#include "hmcl/sim/control_config.hpp"
#include "hmcl/units.hpp"

#ifndef HMCL_SCENARIO_DIR
#error "HMCL_SCENARIO_DIR must name the folder of the shipped scenario files"
#endif

namespace hmcl::sim {
namespace {

using nlohmann::json;

// Deeper than any key of the schema (defaults.json nests 5 levels), far
// below what the recursive copy, merge and dump of nlohmann::json take
// before the stack overflows (10⁶ levels inside `events` did).
constexpr std::size_t kMaxNesting = 64;

// Where the parser is (e.g. "events[1].t_s"), a key given twice in one
// object (nlohmann::json keeps the last silently, which would hide a typo),
// and nesting beyond kMaxNesting, refused before it is built.
class KeyTracker {
 public:
  explicit KeyTracker(std::string prefix) : prefix_(std::move(prefix)) {}

  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    using Event = json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        if (levels_.size() == kMaxNesting) {
          const std::string key = nesting_key();
          throw ConfigError(key, (key.empty() ? std::string("the JSON") : "key '" + key + "'") +
                                     " nests arrays or objects more than " + std::to_string(kMaxNesting) +
                                     " levels deep");
        }
        levels_.push_back({event == Event::object_start});
        break;
      case Event::key: {
        Level& level = levels_.back();
        level.key = parsed.get<std::string>();
        if (!level.keys.insert(level.key).second) throw ConfigError(path(), "key '" + path() + "' is given twice");
        break;
      }
      case Event::object_end:
      case Event::array_end:
        levels_.pop_back();
        next_element();
        break;
      case Event::value: next_element(); break;
    }
    return true;
  }

  // The key whose value is being read.
  std::string path() const { return path(levels_.size()); }

 private:
  // The key of the outermost `depth` levels.
  std::string path(std::size_t depth) const {
    std::string p = prefix_;
    for (const Level& level : std::span(levels_).first(depth)) {
      if (!level.object) {
        // (appended piece by piece: "[" + … + "]" trips GCC 12's false -Wrestrict here)
        p += '[';
        p += std::to_string(level.index);
        p += ']';
      } else if (!level.key.empty()) {
        p += (p.empty() ? "" : ".") + level.key;
      }
    }
    return p;
  }

  // The key whose value nests too deep: the path without the run of array
  // indices it ends in ("events", not "events[0][0][0]…").
  std::string nesting_key() const {
    std::size_t depth = levels_.size();
    while (depth > 0 && !levels_[depth - 1].object) --depth;
    return path(depth);
  }

  struct Level {
    bool object;
    std::set<std::string> keys = {};
    std::string key = {};
    std::size_t index = 0;
  };
  void next_element() {
    if (!levels_.empty() && !levels_.back().object) ++levels_.back().index;
  }
  std::string prefix_;
  std::vector<Level> levels_;
};

// What a json::exception says, without its "[json.exception.type_error.316] ".
std::string json_error_detail(const json::exception& e) {
  const std::string what = e.what();
  return what.substr(what.find("] ") + 2);
}

// json::parse, refusing what it would take silently or abort on: a key twice
// in one object, a number beyond a double, nesting beyond kMaxNesting. Those
// are ConfigErrors naming the key (`prefix`: where the text sits); bad
// syntax stays a json::parse_error.
json parse_strict(const std::string& text, const std::string& prefix) {
  KeyTracker tracker(prefix);
  try {
    return json::parse(text, [&tracker](int depth, json::parse_event_t event, json& parsed) {
      return tracker(depth, event, parsed);
    });
  } catch (const json::out_of_range& e) {  // 406: "number overflow parsing '1e400'"
    const std::string key = tracker.path();
    throw ConfigError(key, "key '" + key + "' holds a number too large for a double (" + json_error_detail(e) + ")");
  }
}

json read_json_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path, what + " '" + path + "' is a folder");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError(path, "cannot open " + what + " '" + path + "': " + std::strerror(errno));
  }
  std::string text;
  try {
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (const std::exception& e) {
    throw ConfigError(path, "cannot read " + what + " '" + path + "': " + e.what());
  }
  try {
    return parse_strict(text, "");
  } catch (const json::parse_error& e) {
    throw ConfigError(path, what + " '" + path + "' is not valid JSON: " + e.what());
  } catch (const ConfigError& e) {
    throw ConfigError(e.key(), what + " '" + path + "': " + e.what());
  }
}

const char* kind_name(const json& v) {
  if (v.is_number()) return "a number";
  if (v.is_boolean()) return "true or false";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  if (v.is_object()) return "an object";
  return "null";
}

bool same_kind(const json& a, const json& b) {
  if (a.is_number() && b.is_number()) return true;
  return a.type() == b.type();
}

// Every key of `doc` must exist in `schema` with the same kind of value.
void check_against_schema(const json& doc, const json& schema, const std::string& prefix) {
  for (const auto& [key, value] : doc.items()) {
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (!schema.contains(key)) throw ConfigError(path, "unknown key '" + path + "'");
    const json& expected = schema.at(key);
    if (!same_kind(value, expected)) {
      throw ConfigError(path, "key '" + path + "' must be " + std::string(kind_name(expected)) +
                                  ", got " + kind_name(value));
    }
    if (value.is_object()) check_against_schema(value, expected, path);
    if (value.is_array() && !expected.empty()) {
      for (std::size_t i = 0; i < value.size(); ++i) {
        if (!same_kind(value[i], expected[0])) {
          throw ConfigError(path, "key '" + path + "[" + std::to_string(i) + "]' must be " +
                                      kind_name(expected[0]) + ", got " + kind_name(value[i]));
        }
      }
    }
  }
}

void deep_merge(json& base, const json& overlay) {
  for (const auto& [key, value] : overlay.items()) {
    if (value.is_object() && base.contains(key) && base[key].is_object()) {
      deep_merge(base[key], value);
    } else {
      base[key] = value;
    }
  }
}

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream in(path);
  std::string part;
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

void apply_override(json& doc, const json& schema, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(assignment, "--set expects key=value, got '" + assignment + "'");
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos) {
    throw ConfigError(key, "--set '" + assignment + "': key '" + key +
                               "' is malformed (a dotted path with an empty part)");
  }
  if (text.empty()) throw ConfigError(key, "--set '" + assignment + "': the value for key '" + key + "' is empty");
  json value;
  try {
    value = parse_strict(text, key);
  } catch (const json::parse_error&) {
    value = text;  // a bare word is a string: --set controller=paper
    // The parser takes only UTF-8, but a bare word is the shell's bytes; the
    // summary, which is JSON, could not hold it (dump() throws) after the run.
    try {
      (void)value.dump();
    } catch (const json::type_error& e) {
      throw ConfigError(key, "--set: the value of key '" + key + "' is not valid UTF-8 (" + json_error_detail(e) + ")");
    }
  }
  const json* s = &schema;
  json* d = &doc;
  const auto parts = split_path(key);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!s->is_object() || !s->contains(parts[i])) throw ConfigError(key, "unknown key '" + key + "' in --set");
    s = &s->at(parts[i]);
    if (i + 1 < parts.size()) {
      if (!d->contains(parts[i]) || !(*d)[parts[i]].is_object()) (*d)[parts[i]] = json::object();
      d = &(*d)[parts[i]];
    }
  }
  (*d)[parts.back()] = value;
}

// Typed, range-checked access to the validated document. Every value's kind
// is checked here too: the schema cannot say what an empty array holds.
class Reader {
 public:
  explicit Reader(const json& root) : root_(root) {}

  const json& at(const std::string& path) const {
    const json* v = &root_;
    for (const auto& part : split_path(path)) {
      if (!v->is_object() || !v->contains(part)) throw ConfigError(path, "missing key '" + path + "'");
      v = &v->at(part);
    }
    return *v;
  }

  double number(const std::string& path, double lo, double hi) const {
    return checked(path, number_at(at(path), path), lo, hi);
  }

  // Strictly above `lo` (for quantities that must be positive).
  double positive(const std::string& path, double hi) const {
    const double v = number_at(at(path), path);
    if (!(v > 0.0) || v > hi) {
      throw ConfigError(path, "key '" + path + "' = " + format_number(v) + " is out of range (0, " +
                                  format_number(hi) + "]");
    }
    return v;
  }

  long long integer(const std::string& path, long long lo, long long hi) const {
    const double d = number_at(at(path), path);
    if (std::floor(d) != d) {
      throw ConfigError(path, "key '" + path + "' must be a whole number, got " + format_number(d));
    }
    checked(path, d, double(lo), double(hi));
    return static_cast<long long>(d);
  }

  bool boolean(const std::string& path) const { return boolean_at(at(path), path); }

  // A configuration field's key, in its key's unit, in the range the field
  // table gives it (the board checks the same range).
  double field(config::Field f) const {
    const config::FieldSpec& spec = config::spec(f);
    const std::string path = spec.key;
    const double v = number_at(at(path), path);
    bool inside = true;
    switch (spec.bounds) {
      case config::Bounds::kClosed: inside = v >= spec.lo && v <= spec.hi; break;
      case config::Bounds::kOpenLow: inside = v > spec.lo && v <= spec.hi; break;
      case config::Bounds::kOpenHigh: inside = v >= spec.lo && v < spec.hi; break;
      case config::Bounds::kOpen: inside = v > spec.lo && v < spec.hi; break;
      case config::Bounds::kUnchecked: break;
    }
    if (!inside) {
      const bool open_low = spec.bounds == config::Bounds::kOpenLow || spec.bounds == config::Bounds::kOpen;
      const bool open_high = spec.bounds == config::Bounds::kOpenHigh || spec.bounds == config::Bounds::kOpen;
      throw ConfigError(path, "key '" + path + "' = " + format_number(v) + " is out of range " +
                                  (open_low ? "(" : "[") + format_number(spec.lo) + ", " + format_number(spec.hi) +
                                  (open_high ? ")" : "]"));
    }
    return v;
  }

  // The same, as the member stores it (SI; a choice's index; a whole number
  // for an integer member).
  template <class V>
  V field_as(config::Field f) const {
    const config::FieldSpec& spec = config::spec(f);
    if constexpr (std::is_enum_v<V>) {
      const auto names = control::choice_names(V{});
      const std::string v = string(spec.key);
      std::string list;
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (v == names[i]) return static_cast<V>(i);
        list += (list.empty() ? "" : ", ") + std::string(names[i]);
      }
      throw ConfigError(spec.key, "key '" + std::string(spec.key) + "' = '" + v + "' is not one of: " + list);
    } else {
      const double v = field(f);
      if constexpr (std::is_integral_v<V>) {
        if (std::floor(v) != v) {
          throw ConfigError(spec.key, "key '" + std::string(spec.key) + "' must be a whole number, got " +
                                          format_number(v));
        }
      }
      return static_cast<V>(v * config::si_per_key_unit(spec.key_unit));
    }
  }

  std::string string(const std::string& path) const {
    const json& v = at(path);
    if (!v.is_string()) throw ConfigError(path, "key '" + path + "' must be a string, got " + kind_name(v));
    return v.get<std::string>();
  }

  std::string choice(const std::string& path, std::initializer_list<const char*> options) const {
    const std::string v = string(path);
    std::string list;
    for (const char* o : options) {
      if (v == o) return v;
      list += (list.empty() ? "" : ", ") + std::string(o);
    }
    throw ConfigError(path, "key '" + path + "' = '" + v + "' is not one of: " + list);
  }

  template <std::size_t N>
  std::array<double, N> numbers(const std::string& path, double lo, double hi) const {
    const json& v = sized(path, N);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      const std::string element = path + "[" + std::to_string(i) + "]";
      out[i] = checked(element, number_at(v[i], element), lo, hi);
    }
    return out;
  }

  template <std::size_t N>
  std::array<bool, N> booleans(const std::string& path) const {
    const json& v = sized(path, N);
    std::array<bool, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = boolean_at(v[i], path + "[" + std::to_string(i) + "]");
    return out;
  }

  std::vector<double> number_list(const std::string& path, double lo, double hi) const {
    const json& v = array(path);
    std::vector<double> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string element = path + "[" + std::to_string(i) + "]";
      out.push_back(checked(element, number_at(v[i], element), lo, hi));
    }
    return out;
  }

  const json& array(const std::string& path) const {
    const json& v = at(path);
    if (!v.is_array()) throw ConfigError(path, "key '" + path + "' must be an array, got " + kind_name(v));
    return v;
  }

 private:
  static double number_at(const json& v, const std::string& path) {
    if (!v.is_number()) throw ConfigError(path, "key '" + path + "' must be a number, got " + kind_name(v));
    return v.get<double>();
  }

  static bool boolean_at(const json& v, const std::string& path) {
    if (!v.is_boolean()) throw ConfigError(path, "key '" + path + "' must be true or false, got " + kind_name(v));
    return v.get<bool>();
  }

  const json& sized(const std::string& path, std::size_t n) const {
    const json& v = array(path);
    if (v.size() != n) {
      throw ConfigError(path, "key '" + path + "' must have " + std::to_string(n) + " entries, got " +
                                  std::to_string(v.size()));
    }
    return v;
  }

  static double checked(const std::string& path, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) {
      throw ConfigError(path, "key '" + path + "' = " + format_number(v) + " is out of range [" +
                                  format_number(lo) + ", " + format_number(hi) + "]");
    }
    return v;
  }

  const json& root_;
};

std::string path_in_scenario_dir(const std::string& file) { return scenario_directory() + "/" + file; }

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
};
constexpr const char* kEventResistances[] = {"r_ao_dyn_s_cm5", "r_sys_dyn_s_cm5", "r_mitral_dyn_s_cm5"};

// "events": [{"t_s": 6, "set": "r_sys_dyn_s_cm5", "value": 2500},
//            {"t_s": 8, "command": "set_heart_rate_bpm", "value": 90}, ...]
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
    if (set.rfind(kBias, 0) == 0) {
      // "sensors.bias_mmhg[i]": one transducer's offset becomes value (mmHg).
      const std::string index = set.substr(kBias.size());
      if (index.size() != 2 || index[0] < '0' || index[0] > '6' || index[1] != ']') {
        throw ConfigError(at + ".set", "key '" + at + ".set' = '" + set +
                                           "': a sensor bias event names sensors.bias_mmhg[0] .. sensors.bias_mmhg[6]");
      }
      ev.kind = ScenarioEvent::Kind::set_sensor_bias;
      ev.sensor_channel = index[0] - '0';
      ev.value = required_value([](double v) { return v >= -100.0 && v <= 100.0; }, "[-100, 100] mmHg");
    } else if (e.contains("set")) {
      ev.kind = ScenarioEvent::Kind::set_resistance;
      ev.resistance_key = set;
      bool known = false;
      for (const char* k : kEventResistances) known = known || ev.resistance_key == k;
      if (!known) {
        throw ConfigError(at + ".set", "key '" + at + ".set' = '" + ev.resistance_key +
                                           "' is not one of: r_ao_dyn_s_cm5, r_sys_dyn_s_cm5, r_mitral_dyn_s_cm5, "
                                           "sensors.bias_mmhg[0..6]");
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
                                               "set_v_ref_min_ml, set_p1_ref_mmhg, clear_faults");
      }
      ev.kind = ScenarioEvent::Kind::command;
      ev.command_code = spec->code;
      if (spec->takes_value) {
        ev.value = required_value([&](double v) { return v >= spec->lo && v <= spec->hi; },
                                  "[" + format_number(spec->lo) + ", " + format_number(spec->hi) + "]");
      }
    }
    events.push_back(ev);
  }
  return events;
}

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

// The summary reduces the last summary_beats complete beats, and a beat is
// complete once the next has begun.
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

// The controller's configuration must pass the validator a board applies to
// every upload (config/validate.hpp): one set of rules, so that no scenario
// runs a configuration the firmware would refuse.
void check_as_a_board_would(const Scenario& s) {
  const config::DecodeError error = config::validate(control_config<float>(s));
  if (error.ok()) return;
  std::array<char, 96> text{};
  config::describe(error, text);
  const config::FieldSpec& spec = config::spec(error.field);
  const std::string key = spec.key ? spec.key : spec.path;
  throw ConfigError(key, std::string("the controller's configuration would be refused by the board: ") + text.data() +
                             (spec.key ? " (key '" + key + "': " : " (derived: ") + spec.doc + ")");
}

}  // namespace

long Scenario::period_count() const { return std::lround(duration_s / control_period_s); }

std::string format_number(double v) {
  std::array<char, 32> text{};
  const auto end = std::to_chars(text.data(), text.data() + text.size(), v).ptr;
  return std::string(text.data(), end);
}

std::string scenario_directory() {
  if (const char* env = std::getenv("HMCL_SCENARIO_DIR"); env && *env) return env;
  return HMCL_SCENARIO_DIR;
}

model::BenchParameters<double> Scenario::plant_bench() const {
  model::BenchParameters<double> b = bench;
  b.aortic_resistance_pa_s_per_m3 *= plant_mismatch.r_ao_factor;
  b.systemic_resistance_pa_s_per_m3 *= plant_mismatch.r_sys_factor;
  b.mitral_resistance_pa_s_per_m3 *= plant_mismatch.r_mitral_factor;
  return b;
}

model::BenchState<double> Scenario::initial_state() const {
  using units::ml_to_m3;
  using units::mmhg_to_pa;
  const double atm = bench.atmospheric_pressure_pa;
  model::BenchState<double> x;
  x[model::kBalanceGasMass] = (atm + mmhg_to_pa(initial.p1_mmhg)) * bench.balance_tank_volume_m3 / bench.rt();
  x[model::kLvLiquidVolume] = ml_to_m3(initial.lv_liquid_ml);
  x[model::kAoLiquidVolume] = ml_to_m3(initial.ao_liquid_ml);
  x[model::kLaLiquidVolume] = ml_to_m3(initial.la_liquid_ml);
  x[model::kLvGasMass] = model::cushion_gas_mass(bench, bench.lv, atm + mmhg_to_pa(initial.lv_gas_mmhg),
                                                 x[model::kLvLiquidVolume]);
  x[model::kAoGasMass] = model::cushion_gas_mass(bench, bench.ao, atm + mmhg_to_pa(initial.ao_gas_mmhg),
                                                 x[model::kAoLiquidVolume]);
  x[model::kLaGasMass] = model::cushion_gas_mass(bench, bench.la, atm + mmhg_to_pa(initial.la_gas_mmhg),
                                                 x[model::kLaLiquidVolume]);
  return x;
}

Scenario Scenario::at_heart_rate(double bpm) const {
  json doc = document;
  doc["heart_rate_bpm"] = bpm;
  doc["sweep"]["heart_rates_bpm"] = json::array();
  return scenario_from_document(doc);
}

Scenario scenario_from_document(const json& document) {
  using units::dyn_s_cm5_to_pa_s_m3;
  using units::litre_to_m3;
  using units::mmhg_to_pa;
  const json defaults = read_json_file(path_in_scenario_dir("defaults.json"), "defaults file");
  if (!document.is_object()) throw ConfigError("", "a scenario must be a JSON object");
  check_against_schema(document, defaults, "");
  json merged = defaults;
  deep_merge(merged, document);
  const Reader r(merged);

  Scenario s;
  s.document = merged;
  s.name = r.string("name");
  s.description = r.string("description");
  s.drive = r.choice("drive", {"closed_loop", "open_loop"}) == "open_loop" ? DriveKind::open_loop : DriveKind::closed_loop;
  // Every field the simulator only hands to the controller, straight from the table.
  config::visit_fields(
      [&](config::Field f, std::uint8_t, auto& value) {
        if (config::spec(f).source == config::Source::kForwarded) {
          value = r.field_as<std::remove_cvref_t<decltype(value)>>(f);
        }
      },
      s.tuning);
  s.duration_s = r.positive("duration_s", 86400.0);
  s.control_period_s = r.field(config::Field::control_period_s);
  s.seed = static_cast<std::uint64_t>(r.integer("seed", 0, 4294967295LL));
  s.summary_beats = static_cast<int>(r.integer("summary_beats", 1, 1000));
  s.heart_rate_bpm = r.field(config::Field::reference_heart_rate_bpm);
  s.v_ref_max_ml = r.field(config::Field::reference_v_max_m3);
  s.v_ref_min_ml = r.field(config::Field::reference_v_min_m3);
  s.p1_ref_mmhg = r.field(config::Field::p1_ref_gauge_pa);
  s.r_ao_dyn_s_cm5 = r.field(config::Field::bench_aortic_resistance_pa_s_per_m3);
  s.r_sys_dyn_s_cm5 = r.field(config::Field::bench_systemic_resistance_pa_s_per_m3);
  s.r_mitral_dyn_s_cm5 = r.field(config::Field::bench_mitral_resistance_pa_s_per_m3);

  auto& b = s.bench;
  using F = config::Field;
  b.temperature_k = r.field(F::bench_temperature_k);
  b.gas_constant_j_per_kg_k = r.field(F::bench_gas_constant_j_per_kg_k);
  b.liquid_density_kg_per_m3 = r.field(F::bench_liquid_density_kg_per_m3);
  b.gravity_m_per_s2 = r.field(F::bench_gravity_m_per_s2);
  b.atmospheric_pressure_pa = r.field(F::bench_atmospheric_pressure_pa);
  b.compressor_pressure_pa = b.atmospheric_pressure_pa + mmhg_to_pa(r.field(F::bench_compressor_pressure_pa));
  b.balance_tank_volume_m3 = litre_to_m3(r.field(F::bench_balance_tank_volume_m3));
  b.lv = {litre_to_m3(r.field(F::bench_lv_total_volume_m3)), r.field(F::bench_lv_cross_section_m2)};
  b.ao = {litre_to_m3(r.field(F::bench_ao_total_volume_m3)), r.field(F::bench_ao_cross_section_m2)};
  b.la = {litre_to_m3(r.field(F::bench_la_total_volume_m3)), r.field(F::bench_la_cross_section_m2)};
  b.mitral_resistance_pa_s_per_m3 = dyn_s_cm5_to_pa_s_m3(s.r_mitral_dyn_s_cm5);
  b.aortic_resistance_pa_s_per_m3 = dyn_s_cm5_to_pa_s_m3(s.r_ao_dyn_s_cm5);
  b.systemic_resistance_pa_s_per_m3 = dyn_s_cm5_to_pa_s_m3(s.r_sys_dyn_s_cm5);

  const double atm_mmhg = units::pa_to_mmhg(b.atmospheric_pressure_pa);
  auto gauge = [&](const char* key) { return r.number(key, -atm_mmhg * 0.99, 5000.0); };
  auto liquid = [&](const char* key, double tank_m3) {
    const double tank_ml = units::m3_to_ml(tank_m3);
    const double v = r.number(key, 0.0, tank_ml);
    if (!(v < tank_ml)) {
      throw ConfigError(key, std::string("key '") + key + "' = " + format_number(v) +
                                 " ml fills its tank (" + format_number(tank_ml) + " ml): no gas left");
    }
    return v;
  };
  s.initial.p1_mmhg = gauge("initial.p1_mmhg");
  s.initial.lv_liquid_ml = liquid("initial.lv_liquid_ml", b.lv.total_volume_m3);
  s.initial.ao_liquid_ml = liquid("initial.ao_liquid_ml", b.ao.total_volume_m3);
  s.initial.la_liquid_ml = liquid("initial.la_liquid_ml", b.la.total_volume_m3);
  s.initial.lv_gas_mmhg = gauge("initial.lv_gas_mmhg");
  s.initial.ao_gas_mmhg = gauge("initial.ao_gas_mmhg");
  s.initial.la_gas_mmhg = gauge("initial.la_gas_mmhg");

  const auto g_max = r.numbers<7>("valves.g_max_kg_per_pa_s", 0.0, 1.0e-3);
  for (int i = 0; i < 7; ++i) s.g_max[i] = g_max[i];

  auto& p = s.plant;
  p.heart_valves = r.choice("plant.heart_valves", {"ideal", "mynard"}) == "mynard" ? HeartValveLaw::mynard
                                                                                   : HeartValveLaw::ideal;
  const double per_mmhg_s = 1.0 / units::kPaPerMmHg;
  p.mitral.opening_rate_per_pa_s = per_mmhg_s * r.positive("plant.mynard_opening_rate_per_mmhg_s", 1.0e4);
  p.mitral.closing_rate_per_pa_s = per_mmhg_s * r.positive("plant.mynard_closing_rate_per_mmhg_s", 1.0e4);
  p.mitral.max_leaflet_angle_deg = r.number("plant.max_leaflet_angle_deg", 10.0, 90.0);
  p.mitral.min_flow_angle_deg = r.number("plant.min_flow_angle_deg", 0.0, 89.0);
  if (!(p.mitral.min_flow_angle_deg < p.mitral.max_leaflet_angle_deg)) {
    throw ConfigError("plant.min_flow_angle_deg",
                      "key 'plant.min_flow_angle_deg' must be below plant.max_leaflet_angle_deg");
  }
  p.aortic = p.mitral;
  p.gas_valve_lag_s = r.number("plant.gas_valve_lag_s", 0.0, 1.0);
  p.relative_tolerance = r.number("plant.relative_tolerance", 1.0e-10, 1.0e-3);
  p.restart_each_period = r.boolean("plant.restart_each_period");
  auto& pm = s.plant_mismatch;
  pm.r_ao_factor = r.number("plant.r_ao_factor", 0.05, 20.0);
  pm.r_sys_factor = r.number("plant.r_sys_factor", 0.05, 20.0);
  pm.r_mitral_factor = r.number("plant.r_mitral_factor", 0.05, 20.0);
  pm.valve_map_error_percent = r.number("plant.valve_map_error_percent", -50.0, 100.0);
  if (pm.valve_map_error_percent != 0.0 && s.drive == DriveKind::open_loop) {
    // The open loop sets conductances directly: no valve map to be off.
    throw ConfigError("plant.valve_map_error_percent",
                      "key 'plant.valve_map_error_percent' needs drive = closed_loop (the open loop drives no valve map)");
  }

  auto& sn = s.sensors;
  sn.noise_mmhg = r.number("sensors.noise_mmhg", 0.0, 100.0);
  sn.bias_mmhg = r.numbers<7>("sensors.bias_mmhg", -100.0, 100.0);
  sn.enabled = r.booleans<7>("sensors.enabled");
  sn.adc_bits = static_cast<int>(r.integer("sensors.adc_bits", 8, 16));
  sn.range_min_mmhg = r.number("sensors.range_min_mmhg", -760.0, 5000.0);
  sn.range_max_mmhg = r.number("sensors.range_max_mmhg", -760.0, 5000.0);
  if (!(sn.range_max_mmhg > sn.range_min_mmhg)) {
    throw ConfigError("sensors.range_max_mmhg", "key 'sensors.range_max_mmhg' must exceed sensors.range_min_mmhg");
  }

  auto& ol = s.open_loop;
  ol.systole_fraction = r.number("open_loop.systole_fraction", 0.05, 0.95);
  ol.g2_open_kg_per_pa_s = r.number("open_loop.g2_open_kg_per_pa_s", 0.0, 1.0e-3);
  ol.g3_open_kg_per_pa_s = r.number("open_loop.g3_open_kg_per_pa_s", 0.0, 1.0e-3);
  ol.a_p1 = r.number("open_loop.a_p1", 0.0, 0.999);

  s.sweep_heart_rates_bpm = r.number_list("sweep.heart_rates_bpm", hmcl::control::kMinHeartRateBpm, hmcl::control::kMaxHeartRateBpm);

  s.core_scalar = r.choice("core_scalar", {"double", "float"}) == "float" ? CoreScalar::float32 : CoreScalar::float64;

  auto& v = s.valves;
  v.full_scale_current_ma = r.positive("valves.full_scale_current_ma", 10000.0);
  v.dac_bits = static_cast<int>(r.integer("valves.dac_bits", 8, 16));
  v.characteristic_current_ma = r.number_list("valves.characteristic.current_ma", 0.0, 10000.0);
  v.characteristic_pressure_difference_mmhg =
      r.number_list("valves.characteristic.pressure_difference_mmhg", 0.0, 10000.0);
  const std::size_t n_current = v.characteristic_current_ma.size();
  const std::size_t n_pressure = v.characteristic_pressure_difference_mmhg.size();
  if (n_current < 2 || n_current > 12) {
    throw ConfigError("valves.characteristic.current_ma", "key 'valves.characteristic.current_ma' needs 2 to 12 points");
  }
  if (n_pressure < 1 || n_pressure > 6) {
    throw ConfigError("valves.characteristic.pressure_difference_mmhg",
                      "key 'valves.characteristic.pressure_difference_mmhg' needs 1 to 6 points");
  }
  auto ascending = [](const std::vector<double>& a) {
    for (std::size_t i = 1; i < a.size(); ++i) if (!(a[i] > a[i - 1])) return false;
    return true;
  };
  if (!ascending(v.characteristic_current_ma) || v.characteristic_current_ma.front() != 0.0) {
    throw ConfigError("valves.characteristic.current_ma",
                      "key 'valves.characteristic.current_ma' must start at 0 and rise strictly");
  }
  if (!ascending(v.characteristic_pressure_difference_mmhg)) {
    throw ConfigError("valves.characteristic.pressure_difference_mmhg",
                      "key 'valves.characteristic.pressure_difference_mmhg' must rise strictly");
  }
  if (v.characteristic_current_ma.back() > v.full_scale_current_ma) {
    throw ConfigError("valves.characteristic.current_ma",
                      "key 'valves.characteristic.current_ma' goes beyond valves.full_scale_current_ma");
  }
  const json& rows = r.array("valves.characteristic.conductance_fraction");
  if (rows.size() != n_pressure) {
    throw ConfigError("valves.characteristic.conductance_fraction",
                      "key 'valves.characteristic.conductance_fraction' needs one row per pressure point");
  }
  v.characteristic_fraction.clear();
  for (std::size_t p_i = 0; p_i < n_pressure; ++p_i) {
    const std::string row_key = "valves.characteristic.conductance_fraction[" + std::to_string(p_i) + "]";
    if (!rows[p_i].is_array() || rows[p_i].size() != n_current) {
      throw ConfigError(row_key, "key '" + row_key + "' needs one fraction per current point");
    }
    std::vector<double> row;
    for (std::size_t i = 0; i < n_current; ++i) {
      const json& e = rows[p_i][i];
      if (!e.is_number() || !(e.get<double>() >= 0.0 && e.get<double>() <= 1.0) ||
          (i > 0 && e.get<double>() < row.back())) {
        throw ConfigError(row_key, "key '" + row_key + "' must hold non-decreasing fractions in [0, 1]");
      }
      row.push_back(e.get<double>());
    }
    if (row.front() != 0.0) throw ConfigError(row_key, "key '" + row_key + "' must start at 0 (valve shut at 0 mA)");
    v.characteristic_fraction.push_back(row);
  }

  sn.model_error_mmhg = r.number("ekf.model_error_mmhg", 0.0, 100.0);

  // The overpressure check reads the sensors; a limit at or above the top of
  // their range could never trip (the channel would sit at its rail first).
  for (const auto field : {F::safety_max_tank_gauge_pa, F::safety_max_balance_gauge_pa}) {
    const char* key = config::spec(field).key;
    const double limit = r.field(field);
    if (!(limit < sn.range_max_mmhg)) {
      throw ConfigError(key, std::string("key '") + key + "' = " + format_number(limit) +
                                 " mmHg must be below sensors.range_max_mmhg = " +
                                 format_number(sn.range_max_mmhg) + ", or the sensors cannot see it");
    }
  }
  if (!(r.field(F::safety_min_lv_volume_m3) < s.v_ref_min_ml && s.v_ref_max_ml < r.field(F::safety_max_lv_volume_m3))) {
    throw ConfigError("safety.min_lv_volume_ml", "V_ref range [v_ref_min_ml, v_ref_max_ml] must lie inside "
                                                 "[safety.min_lv_volume_ml, safety.max_lv_volume_ml]");
  }

  s.events = parse_events(r.array("events"), s);
  check_summary_window(s, s.heart_rate_bpm, "");
  for (std::size_t i = 0; i < s.sweep_heart_rates_bpm.size(); ++i) {
    check_summary_window(s, s.sweep_heart_rates_bpm[i],
                         " in the sweep run sweep.heart_rates_bpm[" + std::to_string(i) + "]");
  }

  if (!(s.v_ref_min_ml < s.v_ref_max_ml)) {
    throw ConfigError("v_ref_min_ml", "key 'v_ref_min_ml' = " + format_number(s.v_ref_min_ml) +
                                          " must be below v_ref_max_ml = " + format_number(s.v_ref_max_ml));
  }
  if (!(units::ml_to_m3(s.v_ref_max_ml) < b.lv.total_volume_m3)) {
    throw ConfigError("v_ref_max_ml", "key 'v_ref_max_ml' = " + format_number(s.v_ref_max_ml) +
                                          " ml does not fit the LV tank");
  }
  if (s.drive == DriveKind::closed_loop) check_as_a_board_would(s);
  return s;
}

Scenario load_scenario(const ScenarioRequest& request) {
  const json defaults = read_json_file(path_in_scenario_dir("defaults.json"), "defaults file");
  json doc = json::object();
  if (request.file && request.name) {
    throw ConfigError("--scenario", "give a scenario file or --scenario NAME, not both");
  }
  if (request.file) {
    doc = read_json_file(*request.file, "scenario file");
  } else {
    const std::string name = request.name.value_or("pv");
    // defaults.json is the schema every scenario is read against, not a scenario.
    if (name.empty() || name == "defaults" || name.find_first_of("/\\.") != std::string::npos) {
      throw ConfigError("--scenario", "unknown scenario '" + name + "'");
    }
    const std::string path = path_in_scenario_dir(name + ".json");
    if (std::ifstream probe(path); !probe) {
      throw ConfigError("--scenario", "unknown scenario '" + name + "' (no file " + path + ")");
    }
    doc = read_json_file(path, "scenario file");
  }
  if (!doc.is_object()) {
    throw ConfigError(request.file.value_or("--scenario"),
                      "scenario file '" + request.file.value_or(request.name.value_or("")) +
                          "' must hold a JSON object");
  }
  check_against_schema(doc, defaults, "");
  std::set<std::string> keys_given;
  for (const auto& assignment : request.overrides) {
    const std::string key = assignment.substr(0, assignment.find('='));
    if (!keys_given.insert(key).second) throw ConfigError(key, "--set gives key '" + key + "' twice");
    apply_override(doc, defaults, assignment);
  }
  if (request.duration_s) doc["duration_s"] = *request.duration_s;
  if (request.seed) doc["seed"] = *request.seed;
  try {
    return scenario_from_document(doc);
  } catch (const ConfigError& e) {
    if (e.key() != "duration_s" || !request.duration_s) throw;
    throw ConfigError("--duration", std::string("--duration: ") + e.what());
  }
}

}  // namespace hmcl::sim
