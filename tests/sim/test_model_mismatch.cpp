// The closed loop on a bench that differs from its configuration, the
// controller not told (docs/control.md §6 and §8): resistance steps as the
// paper's Figure 5, static resistance mismatch, gas valve lag, a valve map
// that is off, Mynard heart valves; and the authority limits, named where
// the bench physically cannot follow V_ref and lifted by the named setting.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <unistd.h>
#include <vector>

#include "csv_table.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace {

using namespace hmcl;
namespace sb = telemetry::status_bits;

// A pv run with overrides, its summary and the time series the tests read.
struct MismatchRun {
  sim::RunSummary summary;
  std::vector<double> t, v_ref, v_lv, status;
  std::map<std::string, std::vector<double>> resistance;  // CSV column → values
};

const MismatchRun& run_of(const std::vector<std::string>& overrides) {
  static std::map<std::vector<std::string>, MismatchRun> cache;
  auto it = cache.find(overrides);
  if (it != cache.end()) return it->second;
  sim::ScenarioRequest request;
  request.name = "pv";
  request.overrides = overrides;
  const sim::Scenario s = sim::load_scenario(request);
  const auto csv = std::filesystem::temp_directory_path() / ("hmcl-mismatch-" + std::to_string(::getpid()) + ".csv");
  MismatchRun r;
  r.summary = sim::run_scenario(s, {csv.string(), true});
  const test::CsvRows rows = test::read_csv(csv.string());
  const auto& header = rows.front();
  std::vector<std::string> names = {"t_s", "v_ref_ml", "v_lv_ml", "status"};
  for (const char* path : {"r_ao", "r_sys", "r_mitral"}) {
    names.push_back(std::string(path) + "_dyn_s_cm5");
    names.push_back(std::string(path) + "_estimate_dyn_s_cm5");
  }
  std::map<std::string, std::vector<double>> columns;
  for (const auto& name : names) {
    const std::size_t index = test::column(header, name);
    auto& values = columns[name];
    for (std::size_t row = 1; row < rows.size(); ++row) values.push_back(std::stod(rows[row].at(index)));
  }
  std::filesystem::remove(csv);
  r.t = columns["t_s"];
  r.v_ref = columns["v_ref_ml"];
  r.v_lv = columns["v_lv_ml"];
  r.status = columns["status"];
  for (auto& [name, values] : columns) {
    if (name.rfind("r_", 0) == 0) r.resistance[name] = values;
  }
  return cache.emplace(overrides, std::move(r)).first->second;
}

std::string step_to(const std::string& key, double value) {
  return "events=[{\"t_s\": 6, \"set\": \"" + key + "\", \"value\": " + sim::format_number(value) + "}]";
}

// The beats of a 60-bpm run from t_from on, as [t, t + 1 s) windows.
template <typename F>
void for_each_beat(const MismatchRun& r, double t_from, F&& per_beat) {
  for (double beat = t_from; beat + 1.0 <= r.t.back() + 1e-9; beat += 1.0) {
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      if (r.t[i] >= beat - 1e-9 && r.t[i] < beat + 1.0 - 1e-9) rows.push_back(i);
    }
    per_beat(beat, rows);
  }
}

// Each estimate against the plant: its mean over each beat from t_from on
// within `beat_mean_tolerance`, and every period within `instant_tolerance`
// (the estimate of a path moves for a few periods when its heart valve
// opens or shuts, docs/control.md §6).
void expect_estimates_within(const MismatchRun& r, double beat_mean_tolerance, double instant_tolerance,
                             double t_from) {
  for (const char* path : {"r_ao", "r_sys", "r_mitral"}) {
    const auto& truth = r.resistance.at(std::string(path) + "_dyn_s_cm5");
    const auto& estimate = r.resistance.at(std::string(path) + "_estimate_dyn_s_cm5");
    for_each_beat(r, t_from, [&](double beat, const std::vector<std::size_t>& rows) {
      double sum = 0.0, worst = 0.0;
      for (std::size_t i : rows) {
        sum += estimate[i] / truth[i];
        worst = std::max(worst, std::abs(estimate[i] / truth[i] - 1.0));
      }
      EXPECT_LE(std::abs(sum / double(rows.size()) - 1.0), beat_mean_tolerance) << path << ", beat at " << beat << " s";
      EXPECT_LE(worst, instant_tolerance) << path << ", beat at " << beat << " s";
    });
  }
}

// V_LV against V_ref in each beat from t_from on: RMS and worst.
void expect_tracking_per_beat(const MismatchRun& r, double t_from, double rms_ml, double worst_ml) {
  for_each_beat(r, t_from, [&](double beat, const std::vector<std::size_t>& rows) {
    double sum_sq = 0.0, worst = 0.0;
    for (std::size_t i : rows) {
      const double e = r.v_ref[i] - r.v_lv[i];
      sum_sq += e * e;
      worst = std::max(worst, std::abs(e));
    }
    EXPECT_LE(std::sqrt(sum_sq / double(rows.size())), rms_ml) << "beat at " << beat << " s";
    EXPECT_LE(worst, worst_ml) << "beat at " << beat << " s";
  });
}

double fraction_with(const MismatchRun& r, unsigned bit, double t_from) {
  long n = 0, set = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] < t_from) continue;
    ++n;
    set += (static_cast<unsigned>(r.status[i]) & bit) != 0;
  }
  return n ? double(set) / double(n) : 0.0;
}

// ---------------------------------------------------------------------------
// Steps mid-run (Figure 5): R_sys, R_AO or R_mitral changes at 6 s.

struct Step {
  const char* key;
  double value;
  bool within_authority;  // false: an authority limit binds at the default settings
};
const Step kSteps[] = {
    {"r_sys_dyn_s_cm5", 1000, true},     {"r_sys_dyn_s_cm5", 2500, false},     {"r_sys_dyn_s_cm5", 3000, false},
    {"r_ao_dyn_s_cm5", 144, true},       {"r_ao_dyn_s_cm5", 300, false},       {"r_mitral_dyn_s_cm5", 33.33, true},
    {"r_mitral_dyn_s_cm5", 133.32, false},
};

class ResistanceStep : public ::testing::TestWithParam<Step> {};

TEST_P(ResistanceStep, IsLearnedWithoutAFault) {
  const Step& step = GetParam();
  const MismatchRun& noisy = run_of({step_to(step.key, step.value)});
  EXPECT_EQ(noisy.summary.fault_code, 0u) << noisy.summary.to_json().dump();
  // From 5 beats after the step on: each beat's mean within 10 % with the
  // default noise, within 5 % without noise; every period within 15 %.
  expect_estimates_within(noisy, 0.10, 0.15, 11.0);
  const MismatchRun& quiet = run_of({step_to(step.key, step.value), "sensors.noise_mmhg=0"});
  EXPECT_EQ(quiet.summary.fault_code, 0u);
  expect_estimates_within(quiet, 0.05, 0.15, 11.0);
}

TEST_P(ResistanceStep, TracksWithinItsAuthorityOrNamesTheLimit) {
  const Step& step = GetParam();
  const MismatchRun& r = run_of({step_to(step.key, step.value)});
  RecordProperty("tracking_rmse_ml", std::to_string(r.summary.v_lv_tracking_rmse_ml));
  if (step.within_authority) {
    EXPECT_LE(r.summary.v_lv_tracking_rmse_ml, 1.0);
    // From the third beat after the step: within 1 ml RMS in each beat, and
    // within 2.5 ml at every period (the configured AS bench itself peaks at
    // 2.1 ml at each ejection onset, with g2 saturated in the isovolumic
    // contraction).
    expect_tracking_per_beat(r, 9.0, 1.0, 2.5);
  } else {
    const double limited =
        fraction_with(r, sb::kFillLimited, 15.0) + fraction_with(r, sb::kEjectLimited, 15.0);
    EXPECT_GE(limited, 0.02) << "a limit binds, and it is named";
  }
}

INSTANTIATE_TEST_SUITE_P(Figure5, ResistanceStep, ::testing::ValuesIn(kSteps), [](const auto& info) {
  std::string name = std::string(info.param.key).substr(0, std::string(info.param.key).find("_dyn")) + "_to_" +
                     std::to_string(static_cast<int>(info.param.value));
  for (auto& c : name) {
    if (c == '.') c = '_';
  }
  return name;
});

// Where the limit binds, the settings the summary names lift it: a higher
// P1 (ejection) and a higher LA filling pressure (filling).
TEST(ResistanceStepBeyondAuthority, TracksOnceTheNamedSettingsAreRaised) {
  struct Case {
    std::string step;
    std::vector<std::string> lift;
  };
  const Case cases[] = {
      {step_to("r_sys_dyn_s_cm5", 2500), {"initial.la_gas_mmhg=30", "p1_ref_mmhg=200"}},
      {step_to("r_sys_dyn_s_cm5", 3000), {"initial.la_gas_mmhg=50", "p1_ref_mmhg=230"}},
      {step_to("r_ao_dyn_s_cm5", 300), {"p1_ref_mmhg=200"}},
      {step_to("r_mitral_dyn_s_cm5", 133.32), {"initial.la_gas_mmhg=30"}},
  };
  for (const Case& c : cases) {
    std::vector<std::string> overrides = c.lift;
    overrides.push_back(c.step);
    const MismatchRun& before = run_of({c.step});
    const MismatchRun& after = run_of(overrides);
    EXPECT_EQ(after.summary.fault_code, 0u) << c.step;
    EXPECT_GT(before.summary.v_lv_tracking_rmse_ml, 2.0) << c.step;
    ASSERT_TRUE(before.summary.authority_limit()) << c.step << ": the summary names the limit";
    EXPECT_FALSE(after.summary.authority_limit()) << c.step;
    EXPECT_LE(after.summary.v_lv_tracking_rmse_ml, 1.0) << c.step;
    EXPECT_LE(fraction_with(after, sb::kFillLimited | sb::kEjectLimited, 15.0),
              0.5 * fraction_with(before, sb::kFillLimited | sb::kEjectLimited, 15.0))
        << c.step;
  }
}

// ---------------------------------------------------------------------------
// Static mismatch from the start: ±20 % and ±50 % on each resistance.

struct Mismatch {
  const char* key;
  double factor;
};
class StaticMismatch : public ::testing::TestWithParam<Mismatch> {};

TEST_P(StaticMismatch, TracksAndLearnsTheResistance) {
  const Mismatch& m = GetParam();
  std::vector<std::string> overrides = {std::string(m.key) + "=" + sim::format_number(m.factor)};
  // R_sys +50 % moves liquid into the AO until filling and ejection reach
  // their limits (named, see TracksOnceTheNamedSettingsAreRaised); the LA
  // filling pressure and P1 are raised for it.
  const bool beyond_authority = std::string(m.key) == "plant.r_sys_factor" && m.factor > 1.4;
  if (beyond_authority) {
    EXPECT_GE(fraction_with(run_of(overrides), sb::kFillLimited | sb::kEjectLimited, 15.0), 0.02);
    overrides.insert(overrides.end(), {"initial.la_gas_mmhg=30", "p1_ref_mmhg=200"});
  }
  const MismatchRun& r = run_of(overrides);
  EXPECT_EQ(r.summary.fault_code, 0u);
  EXPECT_LE(r.summary.v_lv_tracking_rmse_ml, 1.0) << r.summary.to_json().dump();
  expect_estimates_within(r, 0.10, 0.15, 15.0);
}

INSTANTIATE_TEST_SUITE_P(
    PlantResistances, StaticMismatch,
    ::testing::Values(Mismatch{"plant.r_sys_factor", 0.5}, Mismatch{"plant.r_sys_factor", 0.8},
                      Mismatch{"plant.r_sys_factor", 1.2}, Mismatch{"plant.r_sys_factor", 1.5},
                      Mismatch{"plant.r_ao_factor", 0.5}, Mismatch{"plant.r_ao_factor", 0.8},
                      Mismatch{"plant.r_ao_factor", 1.2}, Mismatch{"plant.r_ao_factor", 1.5},
                      Mismatch{"plant.r_mitral_factor", 0.5}, Mismatch{"plant.r_mitral_factor", 0.8},
                      Mismatch{"plant.r_mitral_factor", 1.2}, Mismatch{"plant.r_mitral_factor", 1.5}),
    [](const auto& info) {
      std::string name = std::string(info.param.key).substr(6) + "_" + std::to_string(int(info.param.factor * 100));
      return name;
    });

// ---------------------------------------------------------------------------
// What the filter's model leaves out.

TEST(UnmodelledPlant, GasValveLagMapErrorAndMynardValvesTrackWithinTheirBudget) {
  struct Case {
    std::string overrides;
    double budget_ml;
  };
  const Case cases[] = {
      {"plant.gas_valve_lag_s=0.005", 1.0},        {"plant.gas_valve_lag_s=0.01", 2.0},
      {"plant.valve_map_error_percent=20", 1.0},   {"plant.valve_map_error_percent=-20", 1.0},
      {"plant.heart_valves=mynard", 1.0},
  };
  for (const Case& c : cases) {
    const MismatchRun& r = run_of({c.overrides});
    RecordProperty(c.overrides, std::to_string(r.summary.v_lv_tracking_rmse_ml));
    EXPECT_EQ(r.summary.fault_code, 0u) << c.overrides;
    EXPECT_LE(r.summary.v_lv_tracking_rmse_ml, c.budget_ml) << c.overrides;
  }
}

// ---------------------------------------------------------------------------
// Authority limits on the configured bench: named, and lifted where the
// named setting can lift them.

TEST(AuthorityLimit, LowP1IsEjectionLimitedAndTheDefaultP1LiftsIt) {
  const MismatchRun& low = run_of({"p1_ref_mmhg=80"});
  EXPECT_GE(fraction_with(low, sb::kEjectLimited, 15.0), 0.05);
  EXPECT_GT(low.summary.v_lv_tracking_rmse_ml, 5.0);
  const MismatchRun& raised = run_of({"p1_ref_mmhg=160"});
  EXPECT_LE(fraction_with(raised, sb::kEjectLimited | sb::kFillLimited, 15.0), 0.02);
  EXPECT_LE(raised.summary.v_lv_tracking_rmse_ml, 1.0);
}

TEST(AuthorityLimit, HighHeartRateAndDeepVrefAreNamed) {
  for (const std::string& overrides : {std::string("heart_rate_bpm=120"), std::string("v_ref_min_ml=10.5")}) {
    const MismatchRun& r = run_of({overrides});
    EXPECT_EQ(r.summary.fault_code, 0u) << overrides;
    EXPECT_GE(fraction_with(r, sb::kFillLimited, 15.0), 0.05) << overrides;
    EXPECT_GT(r.summary.v_lv_tracking_rmse_ml, 2.0) << overrides;
  }
}

TEST(AuthorityLimit, NothingBindsOnTheConfiguredPvBench) {
  const MismatchRun& r = run_of({});
  EXPECT_LE(fraction_with(r, sb::kFillLimited | sb::kEjectLimited | sb::kSupplyLimited, 15.0), 0.0);
  EXPECT_EQ(fraction_with(r, sb::kModelDisagreement, 1.0), 0.0);
}

// A step is a model disagreement for a moment, not a sensor fault.
TEST(AuthorityLimit, AStepIsFlaggedAsAModelDisagreementForAMomentOnly) {
  const MismatchRun& r = run_of({step_to("r_ao_dyn_s_cm5", 300)});
  double before = 0, after = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (static_cast<unsigned>(r.status[i]) & sb::kModelDisagreement) (r.t[i] < 6.0 ? before : after) += 1;
  }
  EXPECT_EQ(before, 0);
  EXPECT_GE(after, 1);
  EXPECT_LT(after, 50) << "periods flagged after the step: fewer than the supervisor's persistence limit";
}

}  // namespace

namespace {

// One transducer that fails mid-run disagrees with the other six: a sensor
// fault, latched as before (docs/control.md §7) — where a clamp that all
// channels agree on is learned (ResistanceStep above).
TEST(SensorOrModel, OneChannelThatJumpsIsLatchedAsASensorFault) {
  for (int channel = 0; channel < 7; ++channel) {
    const std::string event = "events=[{\"t_s\": 6, \"set\": \"sensors.bias_mmhg[" + std::to_string(channel) +
                              "]\", \"value\": 10}]";
    const MismatchRun& r = run_of({event});
    EXPECT_NE(r.summary.fault_code & hmcl::safety::faults::kSensorImplausible, 0u)
        << "channel " << channel << ": " << r.summary.to_json().dump();
    EXPECT_GE(r.summary.first_fault_s, 6.0) << channel;
    EXPECT_LE(r.summary.first_fault_s, 6.2) << channel;
  }
}

}  // namespace
