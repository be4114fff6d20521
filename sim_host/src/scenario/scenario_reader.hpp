// Typed, range-checked reads of a merged scenario document, each error a
// ConfigError naming the key; configuration fields take their key, unit and
// range from the field table (config/field_table.hpp).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <vector>

#include "hmcl/config/fields.hpp"
#include "hmcl/control/control_config.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/sim/scenario/scenario_json.hpp"

namespace hmcl::sim {

// A file in the shipped scenarios' folder (defaults.json, NAME.json).
inline std::string path_in_scenario_dir(const std::string& file) { return scenario_directory() + "/" + file; }

// Typed, range-checked access to the validated document. Every value's kind
// is checked here too: the schema cannot say what an empty array holds.
class ScenarioReader {
  using json = nlohmann::json;

 public:
  explicit ScenarioReader(const scenario_json::json& root) : root_(root) {}

  const json& at(const std::string& path) const {
    const json* v = &root_;
    for (const auto& part : scenario_json::split_path(path)) {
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
    if (!config::within(v, spec.lo, spec.hi, spec.bounds)) {
      throw ConfigError(path, "key '" + path + "' = " + format_number(v) + " is out of range " +
                                  (config::excludes_low(spec.bounds) ? "(" : "[") + format_number(spec.lo) + ", " +
                                  format_number(spec.hi) + (config::excludes_high(spec.bounds) ? ")" : "]"));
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
    if (!v.is_string()) throw ConfigError(path, "key '" + path + "' must be a string, got " + scenario_json::kind_name(v));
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
    if (!v.is_array()) throw ConfigError(path, "key '" + path + "' must be an array, got " + scenario_json::kind_name(v));
    return v;
  }

 private:
  static double number_at(const json& v, const std::string& path) {
    if (!v.is_number()) throw ConfigError(path, "key '" + path + "' must be a number, got " + scenario_json::kind_name(v));
    return v.get<double>();
  }

  static bool boolean_at(const json& v, const std::string& path) {
    if (!v.is_boolean()) throw ConfigError(path, "key '" + path + "' must be true or false, got " + scenario_json::kind_name(v));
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

}  // namespace hmcl::sim
