// A scenario's document into a Scenario (scenario_from_document): the
// defaults merged in, every key read and range-checked (scenario_reader.hpp),
// the events and targets read, and the controller's configuration checked
// as a board would check an upload.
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

namespace hmcl::sim {
namespace {

using nlohmann::json;
using namespace scenario_json;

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

Scenario scenario_from_document(const json& document) {
  using units::dyn_s_cm5_to_pa_s_m3;
  using units::litre_to_m3;
  using units::mmhg_to_pa;
  const json defaults = read_json_file(path_in_scenario_dir("defaults.json"), "defaults file");
  if (!document.is_object()) throw ConfigError("", "a scenario must be a JSON object");
  check_against_schema(document, defaults, "");
  json merged = defaults;
  deep_merge(merged, document);
  const ScenarioReader r(merged);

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
  const std::string integrator = r.choice("plant.integrator", {"rk4", "cvode", "arkode_erk"});
  p.integrator = integrator == "cvode"        ? PlantIntegrator::cvode
                 : integrator == "arkode_erk" ? PlantIntegrator::arkode_erk
                                              : PlantIntegrator::rk4;
  p.substeps_per_period = static_cast<int>(r.integer("plant.substeps_per_period", 1, 1000));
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
  p.relief_valve_gauge_pa = units::mmhg_to_pa(r.number("plant.relief_valve_mmhg", 0.0, 5000.0));
  p.relief_valve_kg_per_pa_s = r.number("plant.relief_valve_kg_per_pa_s", 0.0, 1.0e-3);
  p.relative_tolerance = r.number("plant.relative_tolerance", 1.0e-10, 1.0e-3);
  p.restart_each_period = r.boolean("plant.restart_each_period");
  auto& pm = s.plant_mismatch;
  pm.r_ao_factor = r.number("plant.r_ao_factor", 0.05, 20.0);
  pm.r_sys_factor = r.number("plant.r_sys_factor", 0.05, 20.0);
  pm.r_mitral_factor = r.number("plant.r_mitral_factor", 0.05, 20.0);
  pm.valve_map_error_percent = r.number("plant.valve_map_error_percent", -50.0, 100.0);
  pm.valve_leak_kg_per_pa_s = r.numbers<7>("plant.valve_leak_kg_per_pa_s", 0.0, 1.0e-3);
  s.calibration.run = r.boolean("calibration.run");
  s.calibration.fill_error_ml = r.number("calibration.fill_error_ml", -1.0e4, 1.0e4);
  if (s.calibration.run && s.drive != DriveKind::closed_loop) {
    throw ConfigError("calibration.run", "key 'calibration.run' needs drive = closed_loop (the controller calibrates)");
  }
  if (pm.valve_map_error_percent != 0.0 && s.drive == DriveKind::open_loop) {
    // The open loop sets conductances directly: no valve map to be off.
    throw ConfigError("plant.valve_map_error_percent",
                      "key 'plant.valve_map_error_percent' needs drive = closed_loop (the open loop drives no valve map)");
  }

  auto& sn = s.sensors;
  sn.noise_mmhg = r.number("sensors.noise_mmhg", 0.0, 100.0);
  sn.bias_mmhg = r.numbers<7>("sensors.bias_mmhg", -100.0, 100.0);
  sn.span_error_percent = r.numbers<7>("sensors.span_error_percent", -100.0, 20.0);  // -100: sees no pressure
  sn.drift_mmhg_per_min = r.numbers<7>("sensors.drift_mmhg_per_min", -60.0, 60.0);
  sn.enabled = r.booleans<7>("sensors.enabled");
  sn.adc_bits = static_cast<int>(r.integer("sensors.adc_bits", 8, 16));
  sn.range_min_mmhg = r.number("sensors.range_min_mmhg", -760.0, 5000.0);
  sn.range_max_mmhg = r.number("sensors.range_max_mmhg", -760.0, 5000.0);
  if (!(sn.range_max_mmhg > sn.range_min_mmhg)) {
    throw ConfigError("sensors.range_max_mmhg", "key 'sensors.range_max_mmhg' must exceed sensors.range_min_mmhg");
  }
  // The chain of a real board (sensor_chain.hpp, docs/model.md §11): the
  // simulator's own keys, every one off by default.
  auto& ch = sn.chain;
  ch.zero_walk_mmhg_per_sqrt_h = r.number("sensors.zero_walk_mmhg_per_sqrt_h", 0.0, 100.0);
  ch.liquid_start_degc = r.number("sensors.liquid_start_degc", 0.0, 60.0);
  ch.liquid_end_degc = r.number("sensors.liquid_end_degc", 0.0, 60.0);
  ch.liquid_warming_time_constant_s = r.positive("sensors.liquid_warming_time_constant_s", 1.0e6);
  ch.zero_tempco_mmhg_per_degc = r.numbers<7>("sensors.zero_tempco_mmhg_per_degc", -10.0, 10.0);
  ch.span_tempco_percent_per_degc = r.numbers<7>("sensors.span_tempco_percent_per_degc", -5.0, 5.0);
  ch.adc_inl_bow_lsb = r.number("sensors.adc_inl_bow_lsb", 0.0, 64.0);
  ch.adc_dnl_lsb = r.number("sensors.adc_dnl_lsb", 0.0, 1.0);  // above 1 a code would vanish: not a shift any more
  ch.adc_offset_lsb = r.numbers<7>("sensors.adc_offset_lsb", -64.0, 64.0);
  ch.mains_mmhg = r.number("sensors.mains_mmhg", 0.0, 100.0);
  ch.mains_hz = r.positive("sensors.mains_hz", 1000.0);
  ch.mains_phase_deg = r.numbers<7>("sensors.mains_phase_deg", -360.0, 360.0);
  ch.spikes_per_hour = r.number("sensors.spikes_per_hour", 0.0, 3.6e6);
  ch.spike_mmhg = r.number("sensors.spike_mmhg", -1000.0, 1000.0);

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

  if (!(r.field(F::safety_min_lv_volume_m3) < s.v_ref_min_ml && s.v_ref_max_ml < r.field(F::safety_max_lv_volume_m3))) {
    throw ConfigError("safety.min_lv_volume_ml", "V_ref range [v_ref_min_ml, v_ref_max_ml] must lie inside "
                                                 "[safety.min_lv_volume_ml, safety.max_lv_volume_ml]");
  }

  s.events = parse_events(r.array("events"), s);
  try {
    s.targets = targets_from_object(merged["targets"]);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("targets", "key 'targets': " + std::string(e.what()) + " (0: no target)");
  }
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

}  // namespace hmcl::sim
