// The transducer calibration before a run and the cross-checks that stand in
// for it (docs/control.md §9), on the pv bench with transducers like real
// ones (offset, span error, drift; the controller not told): after the
// calibration the loop tracks the true V_LV as with perfect sensors; without
// it, or with a transducer drifting after it, the supervisor faults before
// the true V_LV leaves the safety window; a calibration on a broken bench
// names what is wrong.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "hmcl/safety/supervisor.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/units.hpp"

namespace {

using namespace hmcl;
using calibration::Failure;

constexpr double kRunS = 10.0;  // the summary's 5 beats are beats 5–9

std::string array_text(const std::array<double, 7>& values) {
  // (appended piece by piece: "," + std::string trips GCC 12's false -Wrestrict)
  std::string text(1, '[');
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) text += ',';
    text += std::to_string(values[i]);
  }
  text += ']';
  return text;
}

struct TransducerErrors {
  std::array<double, 7> offset_mmhg{};
  std::array<double, 7> span_percent{};
};

sim::Scenario pv_with(const TransducerErrors& e, bool calibrate, std::vector<std::string> more = {}) {
  sim::ScenarioRequest request;
  request.name = "pv";
  request.overrides = {"duration_s=" + std::to_string(kRunS), "sensors.bias_mmhg=" + array_text(e.offset_mmhg),
                       "sensors.span_error_percent=" + array_text(e.span_percent),
                       std::string("calibration.run=") + (calibrate ? "true" : "false")};
  request.overrides.insert(request.overrides.end(), more.begin(), more.end());
  return sim::load_scenario(request);
}

sim::RunSummary run(const sim::Scenario& s) { return sim::run_scenario(s, {std::nullopt, true}); }

// One channel at a time at the bounds, then the whole set at random.
std::vector<TransducerErrors> single_channel_errors() {
  std::vector<TransducerErrors> cases;
  for (int ch = 0; ch < 7; ++ch) {
    for (double offset : {2.0, -2.0}) {
      TransducerErrors e;
      e.offset_mmhg[std::size_t(ch)] = offset;
      cases.push_back(e);
    }
    for (double span : {1.0, -1.0}) {
      TransducerErrors e;
      e.span_percent[std::size_t(ch)] = span;
      cases.push_back(e);
    }
  }
  return cases;
}

TransducerErrors random_errors(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-2.0, 2.0), span(-1.0, 1.0);
  TransducerErrors e;
  for (std::size_t ch = 0; ch < 7; ++ch) {
    e.offset_mmhg[ch] = offset(rng);
    e.span_percent[ch] = span(rng);
  }
  return e;
}

std::string describe(const TransducerErrors& e) {
  return "offsets " + array_text(e.offset_mmhg) + " mmHg, spans " + array_text(e.span_percent) + " %";
}

// What a calibrated run must show: the calibration found the errors it was
// given (the equations of the procedure), and the loop tracks.
// The spans are found relative to the gas channels' median rise (docs/control.md §9).
double expected_span_found(const TransducerErrors& e, std::size_t ch) {
  std::array<double, 4> gas{e.span_percent[0], e.span_percent[1], e.span_percent[3], e.span_percent[5]};
  std::sort(gas.begin(), gas.end());
  const double median = (gas[1] + gas[2]) / 2.0;
  return 100.0 * ((1.0 + e.span_percent[ch] / 100.0) / (1.0 + median / 100.0) - 1.0);
}

void expect_calibrated_run_tracks(const TransducerErrors& e) {
  const sim::RunSummary r = run(pv_with(e, true));
  SCOPED_TRACE(describe(e));
  ASSERT_TRUE(r.calibration.has_value());
  ASSERT_EQ(r.calibration->phase, calibration::Phase::succeeded) << sim::calibration_failure_text(*r.calibration);
  for (std::size_t ch = 0; ch < 7; ++ch) {
    EXPECT_NEAR(units::pa_to_mmhg(r.calibration->offset_pa[ch]), e.offset_mmhg[ch], 0.1) << "channel " << ch;
    // 2 s windows of 0.5 mmHg noise: σ ≈ 0.02 % of the 100 mmHg hold.
    EXPECT_NEAR(100.0 * r.calibration->span_error[ch], expected_span_found(e, ch), 0.08) << "channel " << ch;
  }
  EXPECT_EQ(r.fault_code, 0u);
  EXPECT_LE(r.v_lv_tracking_rmse_ml, 2.0);
}

TEST(SensorCalibration, PerfectSensorsCalibrateToNothing) {
  const sim::RunSummary r = run(pv_with({}, true));
  ASSERT_TRUE(r.calibration.has_value());
  ASSERT_EQ(r.calibration->phase, calibration::Phase::succeeded);
  for (std::size_t ch = 0; ch < 7; ++ch) {
    EXPECT_NEAR(units::pa_to_mmhg(r.calibration->offset_pa[ch]), 0.0, 0.05) << ch;
    EXPECT_NEAR(r.calibration->span_error[ch], 0.0, 5e-4) << ch;
  }
  // The hold reached its pressure; the head is the stated fill's.
  EXPECT_NEAR(units::pa_to_mmhg(r.calibration->hold_gauge_pa), 100.0, 2.0);
  EXPECT_NEAR(r.calibration->head_pa, 918.6e-6 / (1 / 4.89e6 + 1 / 1.957e6 + 1 / 0.9786e6), 2.0);
}

// The run after a calibration starts its estimator from one sample's heads,
// the LV's liquid σ ≈ 20 ml (50 ml off on seed 6): the gas balance waits for
// the estimate before it judges the LV cushion (it latched gas_imbalance at
// 0.1 s on seeds 6–8 before). Over seeds 1–8 nothing latches and each run
// tracks within the calibration's 2 ml. Their mean, 0.48 ml on these 10 s
// runs (0.37 on 16 s ones: the summary beats of a run that starts from the
// bench at rest still settle), is held below 0.6.
TEST(SensorCalibration, PerfectSensorsCalibratedTrackOnEverySeedAndLatchNothing) {
  double sum = 0.0;
  constexpr int kSeeds = 8;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    const sim::RunSummary r = run(pv_with({}, true, {"seed=" + std::to_string(seed)}));
    EXPECT_EQ(r.fault_code, 0u);
    EXPECT_LE(r.v_lv_tracking_rmse_ml, 2.0);
    sum += r.v_lv_tracking_rmse_ml;
  }
  EXPECT_LE(sum / kSeeds, 0.6) << "measured 0.48";
}

TEST(SensorCalibration, EachChannelsOffsetAndSpanAtTheBoundsIsCalibratedOut) {
  for (const auto& e : single_channel_errors()) expect_calibrated_run_tracks(e);
}

TEST(SensorCalibration, RandomErrorsOnAllSevenChannelsAreCalibratedOut) {
  for (unsigned seed = 1; seed <= 20; ++seed) expect_calibrated_run_tracks(random_errors(seed));
}

// Without calibration: tracking within 3 ml, or a fault; and never the true
// V_LV outside the safety window while the controller drives the valves.
void expect_tracks_or_faults_safely(const sim::Scenario& s, const std::string& what) {
  const sim::RunSummary r = run(s);
  SCOPED_TRACE(what);
  if (r.fault_code == 0) {
    EXPECT_LE(r.v_lv_tracking_rmse_ml, 3.0);
  }
  if (std::isfinite(r.v_lv_min_under_control_ml)) {
    EXPECT_GE(r.v_lv_min_under_control_ml, 10.0);   // safety.min_lv_volume_ml
    EXPECT_LE(r.v_lv_max_under_control_ml, 280.0);  // safety.max_lv_volume_ml
  }
}

TEST(SensorCrossChecks, WithoutCalibrationEveryErrorTracksOrFaultsBeforeTheLvLeavesItsWindow) {
  int faulted = 0;
  for (const auto& e : single_channel_errors()) {
    expect_tracks_or_faults_safely(pv_with(e, false), describe(e));
    faulted += run(pv_with(e, false)).fault_code != 0;
  }
  for (unsigned seed = 1; seed <= 20; ++seed) {
    expect_tracks_or_faults_safely(pv_with(random_errors(seed), false), describe(random_errors(seed)));
  }
  // The checks are not idle: every error but P1's (no head) faults the run.
  EXPECT_GE(faulted, 24);
}

TEST(SensorCrossChecks, ADriftOfThreeMmHgAfterTheCalibrationTracksOrFaults) {
  // 18 mmHg/min for the 10 s run: 3 mmHg at its end, from t = 0 (after the calibration).
  for (int ch = 0; ch < 7; ++ch) {
    for (double rate : {18.0, -18.0}) {
      std::string event = "events=[{\"t_s\": 0, \"set\": \"sensors.drift_mmhg_per_min[";
      event += std::to_string(ch);
      event += "]\", \"value\": ";
      event += std::to_string(rate);
      event += "}]";
      expect_tracks_or_faults_safely(pv_with({}, true, {event}),
                                     "channel " + std::to_string(ch) + " drifting " + std::to_string(rate) + " mmHg/min");
    }
  }
}

TEST(SensorCrossChecks, TheLiquidBalanceTripsJustBeyondItsLimitAndNotBefore) {
  // A stated fill off by more than safety.max_fill_error_ml latches
  // liquid_imbalance (plus 4σ of the estimate's total); within it, nothing.
  const auto faults_with_fill_error = [](double ml) {
    return run(pv_with({}, false, {"calibration.fill_error_ml=" + std::to_string(ml)})).fault_code;
  };
  EXPECT_EQ(faults_with_fill_error(2.0), 0u);
  EXPECT_EQ(faults_with_fill_error(-2.0), 0u);
  EXPECT_EQ(faults_with_fill_error(8.0), safety::faults::kLiquidImbalance);
  EXPECT_EQ(faults_with_fill_error(-8.0), safety::faults::kLiquidImbalance);
}

// A calibration on a broken bench ends with the failure and the channel.
Failure failure_of(const sim::Scenario& s, std::uint8_t& channel) {
  try {
    run(s);
  } catch (const sim::CalibrationFailed& e) {
    channel = e.report().channel;
    return e.report().failure;
  }
  return Failure::none;
}

TEST(SensorCalibration, AStuckTransducerIsNamed) {
  for (int ch = 0; ch < 7; ++ch) {
    TransducerErrors e;
    e.span_percent[std::size_t(ch)] = -100.0;  // sees no pressure: stuck, or its line open
    std::uint8_t channel = calibration::kNoChannel;
    EXPECT_EQ(failure_of(pv_with(e, true), channel), Failure::stuck) << ch;
    EXPECT_EQ(channel, ch);
  }
}

TEST(SensorCalibration, ADisconnectedTransducerIsNamed) {
  // Its ADC input pulled to ground: it reads the bottom rail (−20 mmHg),
  // whatever the pressure — no usable sample.
  for (int ch = 0; ch < 7; ++ch) {
    TransducerErrors e;
    e.span_percent[std::size_t(ch)] = -100.0;
    e.offset_mmhg[std::size_t(ch)] = -30.0;
    std::uint8_t channel = calibration::kNoChannel;
    EXPECT_EQ(failure_of(pv_with(e, true), channel), Failure::channel_missing) << ch;
    EXPECT_EQ(channel, ch);
  }
}

TEST(SensorCalibration, ALeakDuringTheHoldIsNamed) {
  // A vent seat that passes 2 % of the valve: the connected gas falls during the hold.
  for (const char* leak : {"[0,0,4e-9,0,0,0,0]", "[0,0,0,0,0,2e-9,0]", "[0,0,0,0,0,0,2e-9]"}) {
    std::uint8_t channel = calibration::kNoChannel;
    const Failure f = failure_of(pv_with({}, true, {std::string("plant.valve_leak_kg_per_pa_s=") + leak}), channel);
    EXPECT_EQ(f, Failure::leak) << leak << ": " << calibration::to_string(f);
    EXPECT_NE(channel, calibration::kNoChannel) << leak;
  }
}

TEST(SensorCalibration, ATransducerDriftingDuringItIsNamed) {
  TransducerErrors none;
  const std::string event = "sensors.drift_mmhg_per_min=[0,0,0,0,6,0,0]";  // 1 mmHg over the calibration
  std::uint8_t channel = calibration::kNoChannel;
  const Failure f = failure_of(pv_with(none, true, {event}), channel);
  EXPECT_EQ(f, Failure::zero_moved) << calibration::to_string(f);
  EXPECT_EQ(channel, layout::kAoPressure);
}

// A transducer error just inside a calibration limit is taken, just beyond
// it refused with the limit's failure and the channel.
void expect_limit(std::array<double, 7> TransducerErrors::*error, int channel, double inside, double beyond,
                  Failure failure) {
  TransducerErrors e;
  (e.*error)[std::size_t(channel)] = inside;
  EXPECT_EQ(run(pv_with(e, true)).calibration->phase, calibration::Phase::succeeded) << inside;
  (e.*error)[std::size_t(channel)] = beyond;
  std::uint8_t named = calibration::kNoChannel;
  EXPECT_EQ(failure_of(pv_with(e, true), named), failure) << beyond;
  EXPECT_EQ(named, channel);
}

TEST(SensorCalibration, AnOffsetBeyondItsLimitIsRefusedAndOneWithinIsTaken) {
  // calibration.max_offset_mmhg = 5
  expect_limit(&TransducerErrors::offset_mmhg, layout::kLvGasPressure, 4.9, 5.1, Failure::offset_out_of_range);
  expect_limit(&TransducerErrors::offset_mmhg, layout::kLvPressure, -4.9, -5.1, Failure::offset_out_of_range);
}

TEST(SensorCalibration, ASpanBeyondItsLimitIsRefusedAndOneWithinIsTaken) {
  // calibration.max_span_error = 0.05
  expect_limit(&TransducerErrors::span_percent, layout::kLaPressure, 4.8, 5.2, Failure::span_out_of_range);
  expect_limit(&TransducerErrors::span_percent, layout::kAoPressure, -4.8, -5.2, Failure::span_out_of_range);
}

}  // namespace
