// The summary's authority limits and resistance estimates from samples laid
// out by hand; the ranges of the scenario keys that make a bench differ from
// its controller's model (plant.*_factor, plant.valve_map_error_percent) and
// tune the estimator's resistances (ekf.path_conductance_*); the Figure 5
// step scenarios.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "hmcl/sim/run/run_summary.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace {

using namespace hmcl;
using Accumulator = sim::SummaryAccumulator;
namespace status_bits = telemetry::status_bits;

constexpr int kSamplesPerBeat = 100;
constexpr int kWindowBeats = 2;

// One control period of beat `beat`: nothing but its status bits and the
// estimator's resistances (Pa·s/m³) matter here.
Accumulator::Sample sample(int beat, unsigned status, double r_ao = NAN, double r_sys = NAN, double r_mitral = NAN,
                           bool model_disagreement = false) {
  return {.beat_index = beat,
          .p_lv_pa_gauge = 0,
          .p_ao_pa_gauge = 0,
          .p_la_pa_gauge = 0,
          .v_lv_m3 = 0,
          .total_liquid_m3 = 1.0e-3,
          .aortic_flow_m3_per_s = 0,
          .mitral_flow_m3_per_s = 0,
          .v_ref_m3 = NAN,
          .v_lv_estimate_m3 = NAN,
          .v_lv_head_difference_m3 = NAN,
          .mitral_open = false,
          .aortic_open = false,
          .lv_inlet_open = false,
          .lv_vent_open = false,
          .status = status,
          .fault_code = 0,
          .r_ao_estimate_pa_s_per_m3 = r_ao,
          .r_sys_estimate_pa_s_per_m3 = r_sys,
          .r_mitral_estimate_pa_s_per_m3 = r_mitral,
          .model_disagreement = model_disagreement,
          .t_s = 0,
          .supervisor = std::nullopt};
}

Accumulator accumulator() {
  Accumulator acc(kWindowBeats, 1.0e-3);
  acc.set_conditions({.hr_bpm = 60, .r_ao_dyn_s_cm5 = 34, .r_sys_dyn_s_cm5 = 1500, .r_mitral_dyn_s_cm5 = 66.66});
  return acc;
}

// Beats 0..3, of which 1 and 2 are the window (3 never completes). Beat 0
// is all `outside_status`; in beats 1 and 2 together the first
// `limited_periods[i]` periods carry `bits[i]`.
sim::RunSummary summary_of(const std::vector<unsigned>& bits, const std::vector<int>& limited_periods,
                           unsigned outside_status = 0) {
  Accumulator acc = accumulator();
  for (int k = 0; k < kSamplesPerBeat; ++k) acc.add(sample(0, outside_status));
  for (int k = 0; k < kWindowBeats * kSamplesPerBeat; ++k) {
    unsigned status = status_bits::kRunning;
    for (std::size_t i = 0; i < bits.size(); ++i) status |= k < limited_periods[i] ? bits[i] : 0u;
    acc.add(sample(1 + k / kSamplesPerBeat, status));
  }
  acc.add(sample(3, outside_status));
  return acc.finish(4.0, 0.1);
}

TEST(RunSummaryLimits, AShareOfTenPercentOfTheWindowIsALimitAndLessIsNot) {
  // 20 of the window's 200 periods are 10 %; beat 0, outside it, is all eject-limited.
  const auto limited = summary_of({status_bits::kEjectLimited}, {20}, status_bits::kEjectLimited);
  EXPECT_DOUBLE_EQ(limited.eject_limited_fraction, 0.10);
  ASSERT_TRUE(limited.authority_limit());
  EXPECT_STREQ(limited.authority_limit()->name, "eject_limited");
  const auto json = limited.to_json();
  EXPECT_EQ(json["authority_limit"], "eject_limited");
  EXPECT_NE(json["authority_hint"].get<std::string>().find("p1_ref_mmhg"), std::string::npos) << json["authority_hint"];

  const auto touched = summary_of({status_bits::kEjectLimited}, {19}, status_bits::kEjectLimited);
  EXPECT_DOUBLE_EQ(touched.eject_limited_fraction, 0.095);
  EXPECT_FALSE(touched.authority_limit());
  EXPECT_TRUE(touched.to_json()["authority_limit"].is_null());
  EXPECT_TRUE(touched.to_json()["authority_hint"].is_null());
}

TEST(RunSummaryLimits, TheLimitThatHeldLongestIsNamedWithTheSettingsThatLiftIt) {
  const struct {
    std::vector<int> periods;  // fill, eject, supply
    const char* limit;
    const char* hint_names;
  } cases[] = {
      {{60, 30, 5}, "fill_limited", "initial.la_gas_mmhg"},
      {{30, 60, 5}, "eject_limited", "valves.g_max_kg_per_pa_s[1]"},
      {{5, 30, 60}, "supply_limited", "bench.compressor_mmhg"},
  };
  for (const auto& c : cases) {
    const auto r =
        summary_of({status_bits::kFillLimited, status_bits::kEjectLimited, status_bits::kSupplyLimited}, c.periods);
    const auto json = r.to_json();
    EXPECT_DOUBLE_EQ(json["fill_limited_fraction"].get<double>(), c.periods[0] / 200.0) << c.limit;
    EXPECT_DOUBLE_EQ(json["eject_limited_fraction"].get<double>(), c.periods[1] / 200.0) << c.limit;
    EXPECT_DOUBLE_EQ(json["supply_limited_fraction"].get<double>(), c.periods[2] / 200.0) << c.limit;
    EXPECT_EQ(json["authority_limit"], c.limit);
    EXPECT_NE(json["authority_hint"].get<std::string>().find(c.hint_names), std::string::npos)
        << c.limit << ": " << json["authority_hint"];
  }
}

TEST(RunSummaryLimits, ResistanceEstimatesAreAveragedOverTheWindowAndDisagreementsOverTheRun) {
  Accumulator acc = accumulator();
  // 1 dyn·s/cm⁵ = 1e5 Pa·s/m³. Beat 0 (before the window) is far off and disagrees.
  for (int k = 0; k < kSamplesPerBeat; ++k) acc.add(sample(0, 0, 1.0e6, 1.0e8, 1.0e6, k < 7));
  for (int k = 0; k < kWindowBeats * kSamplesPerBeat; ++k) {
    const bool second_half = k >= kSamplesPerBeat;
    acc.add(sample(1 + k / kSamplesPerBeat, 0, second_half ? 3.6e6 : 3.2e6, 1.5e8, k == 0 ? NAN : 6.666e6,
                   k == 150));
  }
  acc.add(sample(3, 0, 1.0e6, 1.0e8, 1.0e6, true));
  const auto json = acc.finish(4.0, 0.1).to_json();
  EXPECT_NEAR(json["r_ao_estimate_mean_dyn_s_cm5"].get<double>(), 34.0, 1e-9);
  EXPECT_NEAR(json["r_sys_estimate_mean_dyn_s_cm5"].get<double>(), 1500.0, 1e-9);
  EXPECT_NEAR(json["r_mitral_estimate_mean_dyn_s_cm5"].get<double>(), 66.66, 1e-9);  // the NaN sample left out
  EXPECT_EQ(json["r_mitral_dyn_s_cm5"], 66.66);
  EXPECT_EQ(json["model_disagreement_steps"], 7 + 1 + 1);
}

TEST(RunSummaryLimits, WithoutAnEstimatorOrAWindowNothingIsMeasured) {
  Accumulator open_loop = accumulator();
  for (int beat = 0; beat < 3; ++beat) {
    for (int k = 0; k < kSamplesPerBeat; ++k) open_loop.add(sample(beat, 0));
  }
  const auto open_json = open_loop.finish(3.0, 0.1).to_json();
  for (const char* key : {"r_ao_estimate_mean_dyn_s_cm5", "r_sys_estimate_mean_dyn_s_cm5",
                          "r_mitral_estimate_mean_dyn_s_cm5", "authority_limit"}) {
    EXPECT_TRUE(open_json[key].is_null()) << key << " = " << open_json[key];
  }
  EXPECT_EQ(open_json["fill_limited_fraction"], 0.0);

  // A heart stopped in its first beat: no complete beat, nothing measured.
  Accumulator stopped = accumulator();
  for (int k = 0; k < kSamplesPerBeat; ++k) stopped.add(sample(0, status_bits::kFillLimited, 3.4e6, 1.5e8, 6.666e6));
  const auto r = stopped.finish(1.0, 0.1);
  EXPECT_EQ(r.beats, 0);
  EXPECT_FALSE(r.authority_limit());
  const auto json = r.to_json();
  for (const char* key : {"fill_limited_fraction", "eject_limited_fraction", "supply_limited_fraction",
                          "r_ao_estimate_mean_dyn_s_cm5", "authority_limit", "authority_hint"}) {
    EXPECT_TRUE(json[key].is_null()) << key << " = " << json[key];
  }
  EXPECT_EQ(json["model_disagreement_steps"], 0);
}

sim::Scenario load(const std::string& name, std::vector<std::string> overrides = {}) {
  sim::ScenarioRequest request;
  request.name = name;
  request.overrides = std::move(overrides);
  return sim::load_scenario(request);
}

// Both ends of each new key's range are accepted and reach the scenario (the
// values just past them are refused: HmclSimCli.EveryBadInputExitsTwo...).
TEST(RunSummaryLimits, EveryNewKeyTakesBothEndsOfItsRange) {
  const struct {
    const char* key;
    double low, high;
    double (*read)(const sim::Scenario&);
  } keys[] = {
      {"plant.r_ao_factor", 0.05, 20, [](const sim::Scenario& s) { return s.plant_mismatch.r_ao_factor; }},
      {"plant.r_sys_factor", 0.05, 20, [](const sim::Scenario& s) { return s.plant_mismatch.r_sys_factor; }},
      {"plant.r_mitral_factor", 0.05, 20, [](const sim::Scenario& s) { return s.plant_mismatch.r_mitral_factor; }},
      {"plant.valve_map_error_percent", -50, 100,
       [](const sim::Scenario& s) { return s.plant_mismatch.valve_map_error_percent; }},
      {"ekf.path_conductance_prior_sigma", 0, 10,
       [](const sim::Scenario& s) { return s.tuning.ekf.path_conductance_prior_sigma; }},
      {"ekf.path_conductance_walk_per_sqrt_s", 0, 10,
       [](const sim::Scenario& s) { return s.tuning.ekf.path_conductance_walk_per_sqrt_s; }},
      {"ekf.path_conductance_min", 1e-3, 1, [](const sim::Scenario& s) { return s.tuning.ekf.path_conductance_min; }},
      {"ekf.path_conductance_max", 1, 1e3, [](const sim::Scenario& s) { return s.tuning.ekf.path_conductance_max; }},
  };
  for (const auto& k : keys) {
    for (const double value : {k.low, k.high}) {
      const std::string assignment = std::string(k.key) + "=" + sim::format_number(value);
      try {
        EXPECT_EQ(k.read(load("pv", {assignment})), value) << assignment;
      } catch (const sim::ConfigError& e) {
        ADD_FAILURE() << assignment << " refused: " << e.what();
      }
    }
  }
}

// The bench's resistance is factor × configured; the controller's is the configured one.
TEST(RunSummaryLimits, ThePlantResistanceFactorsChangeTheBenchNotTheModel) {
  const auto s = load("pv", {"plant.r_sys_factor=1.2", "plant.r_ao_factor=2", "plant.r_mitral_factor=0.5"});
  EXPECT_DOUBLE_EQ(s.plant_bench().systemic_resistance_pa_s_per_m3, 1.2 * s.bench.systemic_resistance_pa_s_per_m3);
  EXPECT_DOUBLE_EQ(s.plant_bench().aortic_resistance_pa_s_per_m3, 2.0 * s.bench.aortic_resistance_pa_s_per_m3);
  EXPECT_DOUBLE_EQ(s.plant_bench().mitral_resistance_pa_s_per_m3, 0.5 * s.bench.mitral_resistance_pa_s_per_m3);
  EXPECT_DOUBLE_EQ(s.bench.systemic_resistance_pa_s_per_m3, 1500.0e5);
}

// Figure 5's two steps: a resistance clamped at 6 s of a 20 s run.
TEST(RunSummaryLimits, TheStepScenariosHoldTheirEvent) {
  const struct {
    const char* name;
    double r_ao, r_sys;
    const char* stepped;
    double to;
  } steps[] = {{"as-step", 34, 1500, "r_ao_dyn_s_cm5", 144}, {"svr-step", 144, 1500, "r_sys_dyn_s_cm5", 2500}};
  for (const auto& step : steps) {
    const auto s = load(step.name);
    EXPECT_EQ(s.name, step.name);
    EXPECT_FALSE(s.description.empty()) << step.name;
    EXPECT_EQ(s.r_ao_dyn_s_cm5, step.r_ao) << step.name;
    EXPECT_EQ(s.r_sys_dyn_s_cm5, step.r_sys) << step.name;
    EXPECT_EQ(s.duration_s, 20.0) << step.name;
    EXPECT_EQ(s.summary_beats, 5) << step.name;
    ASSERT_EQ(s.events.size(), 1u) << step.name;
    EXPECT_EQ(s.events[0].kind, sim::ScenarioEvent::Kind::set_resistance) << step.name;
    EXPECT_EQ(s.events[0].resistance_key, step.stepped) << step.name;
    EXPECT_EQ(s.events[0].value, step.to) << step.name;
    EXPECT_EQ(s.events[0].t_s, 6.0) << step.name;
  }
}

}  // namespace
