// --fit (fit.hpp, docs/control.md §10): the knobs, the physics' Jacobian that
// seeds the Newton/Broyden iteration, the trials as closed-loop runs, and the
// fitted scenario file.
#include "hmcl/sim/fit/fit.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <Eigen/Dense>

#include "hmcl/control/reference_generator.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario_json.hpp"
#include "hmcl/units.hpp"

namespace hmcl::sim {
namespace {

using nlohmann::json;
// At most four figures against four knobs, held without the heap (the core's Eigen takes none).
using FitMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 4, 4>;
using FitVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1>;

// The settings the iteration moves, each with the scenario key it writes, the
// step it is rounded to (so that the file says exactly what was run) and the
// scale the iteration measures it in.
enum Knob { kVRefMax, kRSys, kAoGas, kLaGas, kKnobCount };
struct KnobSpec {
  const char* key;   // dotted scenario key
  const char* what;  // for messages
  const char* unit;
  double steps_per_unit, scale;  // rounded to 1/steps_per_unit
};
constexpr KnobSpec kKnobs[kKnobCount] = {
    {"v_ref_max_ml", "V_ref max", "ml", 100.0, 10.0},
    {"r_sys_dyn_s_cm5", "R_sys, the systemic clamp", "dyn·s/cm⁵", 10.0, 100.0},
    {"initial.ao_gas_mmhg", "the AO cushion's gas, as its pressure at initial.ao_liquid_ml", "mmHg", 100.0, 10.0},
    {"initial.la_gas_mmhg", "the LA cushion's gas, as its pressure at initial.la_liquid_ml", "mmHg", 100.0, 10.0},
};
// The measured figures the iteration drives, in this order.
enum Measured { kCo, kMap, kSbp, kDbp, kMeasuredCount };
constexpr FitQuantity kMeasuredQuantity[kMeasuredCount] = {FitQuantity::co_l_min, FitQuantity::map_mmhg,
                                                           FitQuantity::sbp_mmhg, FitQuantity::dbp_mmhg};
// One step of the iteration moves a knob at most this far from `now` (a
// Jacobian seeded far from the answer must not throw the bench out of its
// range): 40 ml or mmHg, half of R_sys.
double max_step(int knob, double now) { return knob == kRSys ? 0.5 * now : 40.0; }
// This many runs in a row no closer to the targets than the best: stalled.
constexpr int kStalledRuns = 3;
// 1 mmHg·s/ml in dyn·s/cm⁵.
const double kDynPerMmhgSPerMl = units::pa_s_m3_to_dyn_s_cm5(units::mmhg_to_pa(1.0) / units::ml_to_m3(1.0));


double tolerance(int m, double target) {
  return m == kCo ? kFitFlowToleranceRelative * target : kFitPressureToleranceMmhg;
}

json& at_path(json& doc, const std::string& dotted) {
  json* node = &doc;
  for (const auto& part : scenario_json::split_path(dotted)) node = &(*node)[part];
  return *node;
}

// To `steps` per unit; dividing by an integer rounds correctly (1239.8, not
// 1239.8000000000002 as multiplying by 0.1 would give).
double round_to(double v, double steps) { return std::round(v * steps) / steps; }

std::string number(double v, int decimals) {
  char text[48];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

// The keys of `doc` whose values differ from `defaults` (objects compared
// key by key, anything else as a whole).
json differing_keys(const json& doc, const json& defaults) {
  json out = json::object();
  for (const auto& [key, value] : doc.items()) {
    const auto d = defaults.find(key);
    if (d != defaults.end() && value.is_object() && d->is_object()) {
      json inner = differing_keys(value, *d);
      if (!inner.empty()) out[key] = std::move(inner);
    } else if (d == defaults.end() || value != *d) {
      out[key] = value;
    }
  }
  return out;
}

// The bench's physics around a measured run: how each figure moves with
// each knob (rows kCo…kDbp, columns kVRefMax…kLaGas, in the figures' and the
// knobs' units). The cushions are isothermal gas springs, C = V_gas/P_abs,
// with their masses fixed by the initial pressure at the stated liquid; the
// liquid the AO and LA share moves between them so that P_AO − P_LA = CO·R_sys.
Eigen::Matrix4d physics_jacobian(const Scenario& s, const RunSummary& r) {
  using units::m3_to_ml;
  const double atm = units::pa_to_mmhg(s.bench.atmospheric_pressure_pa);
  const double sv_ref = s.v_ref_max_ml - s.v_ref_min_ml;
  // The share of V_ref's stroke that leaves through the aortic valve.
  const double stroke_share = r.co_l_min * 1000.0 / (s.heart_rate_bpm * sv_ref);
  const double dq_dv = stroke_share * s.heart_rate_bpm / 60.0;  // ml/s of CO per ml of V_ref max
  const double q = r.co_l_min * 1000.0 / 60.0;                   // ml/s
  const double p_ao = r.p_ao_mean_mmhg + atm, p_la = r.p_la_mean_mmhg + atm;
  const double gas0_ao = m3_to_ml(s.bench.ao.total_volume_m3) - s.initial.ao_liquid_ml;
  const double gas0_la = m3_to_ml(s.bench.la.total_volume_m3) - s.initial.la_liquid_ml;
  const double p0_ao = s.initial.ao_gas_mmhg + atm, p0_la = s.initial.la_gas_mmhg + atm;
  const double c_ao = p0_ao * gas0_ao / (p_ao * p_ao), c_la = p0_la * gas0_la / (p_la * p_la);  // ml/mmHg
  // A change of P_AO − P_LA shows on P_AO by this share; gas added to either
  // cushion lifts both by its volume over the two compliances.
  const double ao_share = c_la / (c_ao + c_la);
  Eigen::Vector4d map;
  map[kVRefMax] = ao_share * s.r_sys_dyn_s_cm5 / kDynPerMmhgSPerMl * dq_dv;
  map[kRSys] = ao_share * q / kDynPerMmhgSPerMl;
  map[kAoGas] = gas0_ao / (p_ao * (c_ao + c_la));
  map[kLaGas] = gas0_la / (p_la * (c_ao + c_la));
  // Pulse pressure ∝ SV / C_AO, and C_AO = m·R·T / P_abs² falls as the level rises.
  const double pp = r.p_ao_max_mmhg - r.p_ao_min_mmhg;
  const double systolic_share = (r.p_ao_max_mmhg - r.p_ao_mean_mmhg) / pp;
  Eigen::Vector4d pulse = 2.0 * pp / p_ao * map;
  pulse[kVRefMax] += pp / sv_ref;
  pulse[kAoGas] -= pp / p0_ao;
  Eigen::Matrix4d j = Eigen::Matrix4d::Zero();
  j(kCo, kVRefMax) = dq_dv * 60.0 / 1000.0;
  j.row(kMap) = map.transpose();
  j.row(kSbp) = (map + systolic_share * pulse).transpose();
  j.row(kDbp) = (map - (1.0 - systolic_share) * pulse).transpose();
  return j;
}

}  // namespace

std::string describe_trial(const FitTrial& t) {
  const RunSummary& r = t.summary;
  std::string line = "fit run " + std::to_string(t.index) + ": V_ref max " + number(t.v_ref_max_ml, 2) +
                     " ml, R_sys " + number(t.r_sys_dyn_s_cm5, 1) + " dyn·s/cm⁵, AO gas " +
                     number(t.ao_gas_mmhg, 2) + ", LA gas " + number(t.la_gas_mmhg, 2) + " mmHg -> ";
  if (r.beats == 0) return line + "no complete beat";
  line += "CO " + number(r.co_l_min, 3) + " L/min, MAP " + number(r.p_ao_mean_mmhg, 1) + ", " +
          number(r.p_ao_max_mmhg, 1) + "/" + number(r.p_ao_min_mmhg, 1) + " mmHg, P_LA " + number(r.p_la_mean_mmhg, 1);
  if (const auto limit = r.authority_limit()) line += ", " + std::string(limit->name) + " " + number(100.0 * limit->fraction, 0) + " %";
  if (r.fault_code != 0) line += ", FAULT: " + r.fault_list();
  return line;
}

FitOutcome fit_scenario(const Scenario& start, const FitTargets& targets, const std::string& output_name,
                        const std::string& start_label, const std::function<void(const std::string&)>& progress) {
  const auto clock_start = std::chrono::steady_clock::now();
  FitOutcome outcome;
  auto finish = [&](std::string failure) {
    outcome.failure = std::move(failure);
    outcome.reached = outcome.failure.empty();
    outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
    return outcome;
  };
  if (start.drive != DriveKind::closed_loop) {
    throw ConfigError("drive", "--fit needs the closed-loop drive (key 'drive' is open_loop: no V_ref to set)");
  }

  // Heart rate and the ejection's share of the beat are set, not searched:
  // the reference's ejection lasts ejection_s_per_sqrt_s·√T (docs/control.md §5).
  json doc = start.document;
  if (const auto& hr = targets[FitQuantity::heart_rate_bpm]) doc["heart_rate_bpm"] = *hr;
  const double hr = doc["heart_rate_bpm"].get<double>();
  if (const auto& fraction = targets[FitQuantity::systolic_fraction]) {
    const double ejection = round_to(*fraction * std::sqrt(60.0 / hr), 1.0e5);
    if (!(ejection >= 0.05 && ejection <= double(control::kMaxEjectionSPerSqrtS))) {
      return finish("systolic_fraction=" + format_number(*fraction) + " at " + format_number(hr) +
                    " bpm needs reference.ejection_s_per_sqrt_s = " + format_number(ejection) +
                    ", outside the reference's range 0.05.." + format_number(double(control::kMaxEjectionSPerSqrtS)));
    }
    doc["reference"]["ejection_s_per_sqrt_s"] = ejection;
  }

  // What the iteration drives and with which knob: CO with V_ref max (the
  // stroke); one pressure with R_sys; a second with the AO cushion (pulse
  // pressure ∝ 1/C_AO); a third with the LA cushion (the level both share).
  std::vector<int> figures, knobs;
  if (targets[FitQuantity::co_l_min]) {
    figures.push_back(kCo);
    knobs.push_back(kVRefMax);
  }
  constexpr int kPressureKnobs[3] = {kRSys, kAoGas, kLaGas};
  int pressures = 0;
  for (int m : {kMap, kSbp, kDbp}) {
    if (!targets[kMeasuredQuantity[m]]) continue;
    figures.push_back(m);
    knobs.push_back(kPressureKnobs[pressures++]);
  }
  const int n = static_cast<int>(figures.size());

  // Each knob's range: what the validator and the bench allow. V_ref max
  // stays below the LV tank and safety.max_lv_volume_ml; a cushion can be
  // vented to atmospheric and filled from Tank 1 (P1), within the overpressure limit.
  const double v_min = doc["v_ref_min_ml"].get<double>();
  const double cushion_max =
      std::min(doc["p1_ref_mmhg"].get<double>(), doc["safety"]["max_tank_mmhg"].get<double>());
  const double lower[kKnobCount] = {v_min + 1.0, 1.0, 0.0, 0.0};
  const double upper[kKnobCount] = {
      std::min(doc["safety"]["max_lv_volume_ml"].get<double>(), 1000.0 * doc["bench"]["lv_tank_volume_l"].get<double>()) - 1.0,
      1.0e6, cushion_max, cushion_max};
  const std::string upper_reason[kKnobCount] = {
      "1 ml below the smaller of safety.max_lv_volume_ml and the LV tank", "the largest R_sys a scenario takes",
      "P1 (p1_ref_mmhg: the inlet fills the cushion from Tank 1) or safety.max_tank_mmhg",
      "P1 (p1_ref_mmhg: the inlet fills the cushion from Tank 1) or safety.max_tank_mmhg"};
  const std::string lower_reason[kKnobCount] = {"1 ml above v_ref_min_ml", "1 dyn·s/cm⁵",
                                                "atmospheric (the vent cannot take it lower)",
                                                "atmospheric (the vent cannot take it lower)"};

  Eigen::Vector4d x;
  for (int k = 0; k < kKnobCount; ++k) x[k] = at_path(doc, kKnobs[k].key).get<double>();

  auto run = [&](const Eigen::Vector4d& settings, Scenario& scenario) {
    FitTrial trial;
    trial.index = ++outcome.runs;
    for (int k = 0; k < kKnobCount; ++k) at_path(doc, kKnobs[k].key) = settings[k];
    scenario = scenario_from_document(doc);
    trial.v_ref_max_ml = settings[kVRefMax];
    trial.r_sys_dyn_s_cm5 = settings[kRSys];
    trial.ao_gas_mmhg = settings[kAoGas];
    trial.la_gas_mmhg = settings[kLaGas];
    trial.summary = run_scenario(scenario, {std::nullopt, true});
    progress(describe_trial(trial));
    return trial;
  };
  auto residual = [&](const RunSummary& r) {
    FitVector e(n);
    for (int i = 0; i < n; ++i) {
      const FitQuantity q = kMeasuredQuantity[figures[i]];
      e[i] = achieved(r, q) - *targets[q];
    }
    return e;
  };
  auto met = [&](const FitVector& e) {
    for (int i = 0; i < n; ++i) {
      if (!(std::abs(e[i]) <= tolerance(figures[i], *targets[kMeasuredQuantity[figures[i]]]))) return false;
    }
    return true;
  };
  auto distance = [&](const FitVector& e) {  // in tolerances
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += std::pow(e[i] / tolerance(figures[i], *targets[kMeasuredQuantity[figures[i]]]), 2);
    return sum;
  };
  auto unmet = [&](const RunSummary& r) {
    std::string text;
    for (int i = 0; i < n; ++i) {
      const FitQuantity q = kMeasuredQuantity[figures[i]];
      const double target = *targets[q], got = achieved(r, q);
      if (std::abs(got - target) <= tolerance(figures[i], target)) continue;
      text += (text.empty() ? "" : ", ") + std::string(fit_quantity_name(q)) + "=" + format_number(target) +
              " (got " + number(got, figures[i] == kCo ? 3 : 1) + ")";
    }
    return text;
  };

  Scenario scenario;
  for (int k = 0; k < kKnobCount; ++k) x[k] = round_to(x[k], kKnobs[k].steps_per_unit);
  try {
    outcome.final_trial = run(x, scenario);
  } catch (const ConfigError& e) {
    return finish("the targets need a setting the scenario validator refuses: " + std::string(e.what()));
  }
  // The iteration in scaled knobs (so that Broyden's update weighs them alike).
  FitMatrix jacobian(n, n);
  {
    const Eigen::Matrix4d physics = physics_jacobian(scenario, outcome.final_trial.summary);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) jacobian(i, j) = physics(figures[i], knobs[j]) * kKnobs[knobs[j]].scale;
  }
  FitTrial best = outcome.final_trial;  // the closest to the targets so far
  int runs_since_best = 0;
  std::optional<AuthorityLimit> limit_since_best;  // the first a run since the best met
  std::array<int, kKnobCount> pinned{};  // +1 / −1: the last step wanted the knob past its upper / lower end
  while (true) {
    const RunSummary& r = outcome.final_trial.summary;
    if (r.fault_code != 0 || r.beats == 0) {
      return finish("fit run " + std::to_string(outcome.final_trial.index) + " " +
                    (r.fault_code != 0 ? "latched " + r.fault_list() : std::string("completed no beat")) +
                    ": the bench cannot run the settings these targets lead to");
    }
    const FitVector e = residual(r);
    if (met(e)) break;
    if (outcome.final_trial.index == best.index || distance(e) < distance(residual(best.summary))) {
      best = outcome.final_trial;
      runs_since_best = 0;
      limit_since_best.reset();
    } else {
      ++runs_since_best;
      if (!limit_since_best) limit_since_best = r.authority_limit();
    }
    if (runs_since_best >= kStalledRuns) {
      // The knobs move but the figures do not follow: something else binds.
      std::string why = unmet(best.summary) + " (the closest, fit run " + std::to_string(best.index) + "): " +
                        std::to_string(kStalledRuns) + " runs since brought it no closer";
      if (limit_since_best) {
        why += "; the bench's authority limit in those runs: " + std::string(limit_since_best->name) + " (" +
               number(100.0 * limit_since_best->fraction, 0) + " % of the summary beats) — " + limit_since_best->hint;
      }
      return finish(why);
    }
    if (outcome.runs >= kMaxFitRuns) {
      return finish("not reached in " + std::to_string(kMaxFitRuns) + " runs: " + unmet(best.summary) +
                    " (the closest, fit run " + std::to_string(best.index) + ")");
    }
    FitVector step = jacobian.fullPivLu().solve(-e);
    // Scaled back to the knobs' units, then limited in size (same direction).
    double shrink = 1.0;
    for (int j = 0; j < n; ++j) {
      const int k = knobs[j];
      step[j] *= kKnobs[k].scale;
      const double limit = max_step(k, x[k]);
      if (std::abs(step[j]) > limit) shrink = std::min(shrink, limit / std::abs(step[j]));
    }
    step *= shrink;
    Eigen::Vector4d next = x;
    for (int j = 0; j < n; ++j) {
      const int k = knobs[j];
      const double wanted = x[k] + step[j];
      const int side = wanted > upper[k] ? 1 : wanted < lower[k] ? -1 : 0;
      // Pinned at an end twice running: the bench has no more of this setting.
      if (side != 0 && pinned[k] == side) {
        return finish(unmet(best.summary) + " (the closest, fit run " + std::to_string(best.index) +
                      "): limiting setting " + kKnobs[k].key + " (" + kKnobs[k].what + ") at its " +
                      (side > 0 ? "upper" : "lower") + " end " + format_number(side > 0 ? upper[k] : lower[k]) + " " +
                      kKnobs[k].unit + ", " + (side > 0 ? upper_reason[k] : lower_reason[k]) +
                      "; the next step wanted " + number(wanted, 2));
      }
      pinned[k] = side;
      next[k] = round_to(std::clamp(wanted, lower[k], upper[k]), kKnobs[k].steps_per_unit);
    }
    FitTrial trial;
    try {
      trial = run(next, scenario);
    } catch (const ConfigError& err) {
      return finish("the targets need a setting the scenario validator refuses: " + std::string(err.what()));
    }
    // Broyden's update: the Jacobian learns what the physics left out.
    FitVector dx(n);
    for (int j = 0; j < n; ++j) dx[j] = (next[knobs[j]] - x[knobs[j]]) / kKnobs[knobs[j]].scale;
    if (trial.summary.beats > 0 && dx.squaredNorm() > 0.0) {
      const FitVector de = residual(trial.summary) - e;
      jacobian += (de - jacobian * dx) * dx.transpose() / dx.squaredNorm();
    }
    x = next;
    outcome.final_trial = std::move(trial);
  }

  // The file: what differs from defaults.json, and every key the fit sets.
  const json defaults =
      scenario_json::read_json_file(scenario_directory() + "/defaults.json", "defaults file");
  const RunSummary& r = outcome.final_trial.summary;
  doc["name"] = output_name;
  doc["description"] = "Fitted by hmcl-sim --fit " + targets_text(targets) + " from " + start_label +
                       " in " + std::to_string(outcome.runs) + " runs: HR " + format_number(hr) + " bpm, CO " +
                       number(r.co_l_min, 2) + " L/min, MAP " + number(r.p_ao_mean_mmhg, 1) + ", " +
                       number(r.p_ao_max_mmhg, 1) + "/" + number(r.p_ao_min_mmhg, 1) + " mmHg, systolic " +
                       number(100.0 * doc["reference"]["ejection_s_per_sqrt_s"].get<double>() * std::sqrt(hr / 60.0), 1) +
                       " % of the beat.";
  json file = differing_keys(doc, defaults);
  for (const char* key : {"heart_rate_bpm", "reference.ejection_s_per_sqrt_s", "v_ref_max_ml", "v_ref_min_ml",
                          "r_sys_dyn_s_cm5", "initial.ao_gas_mmhg", "initial.la_gas_mmhg", "initial.ao_liquid_ml",
                          "initial.la_liquid_ml"}) {
    at_path(file, key) = at_path(doc, key);
  }
  // What it was fitted for, in place of any the start had.
  file["targets"] = targets_object(targets);
  outcome.scenario_file = std::move(file);
  return finish("");
}

}  // namespace hmcl::sim
