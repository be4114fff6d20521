// Scenario (scenario.hpp): its derived figures (periods, the plant's bench,
// the initial and rest states), the shipped scenarios' folder, and loading
// one from a file, a name or text with the command line's --set, --duration
// and --seed.
#include "hmcl/sim/scenario/scenario.hpp"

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
#include "hmcl/config/fields.hpp"
#include "hmcl/config/validate.hpp"
#include "hmcl/config/visit_fields.hpp"
#include "hmcl/control/command.hpp"
#include "hmcl/control/reference_generator.hpp"
#include "hmcl/model/tank.hpp"
#include "hmcl/sim/scenario/control_config.hpp"
#include "hmcl/sim/scenario/scenario_json.hpp"
#include "hmcl/units.hpp"
#include "scenario_events.hpp"
#include "scenario_reader.hpp"

#ifndef HMCL_SCENARIO_DIR
#error "HMCL_SCENARIO_DIR must name the folder of the shipped scenario files"
#endif

namespace hmcl::sim {
namespace {

using nlohmann::json;
using namespace scenario_json;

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

model::BenchState<double> Scenario::rest_state() const {
  const double atm = bench.atmospheric_pressure_pa;
  const model::BenchState<double> initial = initial_state();
  const double head_pa = bench.common_head_pa(model::total_liquid_volume(initial));
  model::BenchState<double> x;
  x[model::kBalanceGasMass] = atm * bench.balance_tank_volume_m3 / bench.rt();
  for (int t = 0; t < model::kLiquidTankCount; ++t) {
    const auto& tank = bench.tank(t);
    const double liquid = head_pa / bench.head_per_volume(tank);
    x[model::tank_liquid_index(t)] = liquid;
    x[model::tank_gas_index(t)] = atm * (tank.total_volume_m3 - liquid) / bench.rt();
  }
  return x;
}

Scenario Scenario::at_heart_rate(double bpm) const {
  json doc = document;
  doc["heart_rate_bpm"] = bpm;
  doc["sweep"]["heart_rates_bpm"] = json::array();
  return scenario_from_document(doc);
}



namespace {

// What load_scenario does once it has the scenario's document: the schema,
// the --set overrides, --duration and --seed, then scenario_from_document.
// (The defaults file is read once the scenario is a JSON object: most fuzz
// inputs are not, and need not wait for it.)
Scenario scenario_from_request(json doc, const ScenarioRequest& request) {
  if (!doc.is_object()) {
    throw ConfigError(request.file.value_or("--scenario"),
                      "scenario file '" + request.file.value_or(request.name.value_or("")) +
                          "' must hold a JSON object");
  }
  const json defaults = read_json_file(path_in_scenario_dir("defaults.json"), "defaults file");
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

}  // namespace

Scenario load_scenario(const ScenarioRequest& request) {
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
  return scenario_from_request(std::move(doc), request);
}

Scenario load_scenario_text(const std::string& text, const ScenarioRequest& request) {
  if (request.name) throw ConfigError("--scenario", "give a scenario file or --scenario NAME, not both");
  return scenario_from_request(parse_json_file_text(text, request.file.value_or(""), "scenario file"), request);
}

}  // namespace hmcl::sim
