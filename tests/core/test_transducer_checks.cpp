// The transducer calibration's command rules and the supervisor's
// cross-checks, each limit on both sides (docs/control.md §9). The
// procedure's physics, on the simulated bench, is tests/sim/test_sensor_calibration.cpp.
#include <gtest/gtest.h>

#include <limits>
#include <utility>

#include "core_test_support.hpp"
#include "hmcl/control/control_step.hpp"

namespace hmcl {
namespace {

using control::CommandCode;
using control::CommandResult;

constexpr double kToleranceForLimits = 3e-6;

safety::SafetyLimits<double> limits() {
  safety::SafetyLimits<double> l = test::wide_safety_limits();
  l.max_fill_error_m3 = kToleranceForLimits;
  return l;
}

safety::SupervisorInputs<double> quiet_bench() { return test::still_supervisor_inputs(); }

constexpr double kFill = 918.6e-6, kTolerance = 3e-6, kPeriod = 1e-3;

TEST(LiquidBalance, OutOnlyBeyondItsToleranceOnceTheWindowsAreFull) {
  // Noise-free samples: once both windows hold their samples the allowance
  // is the tolerance itself.
  for (double sign : {1.0, -1.0}) {
    for (const auto& [factor, out] : {std::pair{0.999, false}, std::pair{1.001, true}}) {
      safety::LiquidBalance<double> balance;
      bool any = false;
      for (int k = 0; k < 20000; ++k) any = balance.add(kFill + sign * factor * kTolerance, 0.0, kFill, kTolerance, kPeriod);
      EXPECT_EQ(any, out) << sign << " " << factor;
    }
  }
}

TEST(LiquidBalance, AllowsTheNoiseOfAFewSamplesAndCatchesALargeErrorFast) {
  // 110 ml per sample is the default bench's scatter: the first sample's 4σ
  // is 440 ml, so 50 ml off is not judged on one sample — but within 0.1 s.
  safety::LiquidBalance<double> balance;
  EXPECT_FALSE(balance.add(kFill + 50e-6, 110e-6, kFill, kTolerance, kPeriod));
  int first_out = -1;
  for (int k = 1; k < 500 && first_out < 0; ++k) {
    if (balance.add(kFill + 50e-6, 110e-6, kFill, kTolerance, kPeriod)) first_out = k;
  }
  EXPECT_GT(first_out, 10);
  EXPECT_LT(first_out, 100);
}

TEST(LiquidBalance, ANonFiniteSampleIsOutNotAPass) {
  safety::LiquidBalance<double> balance;
  EXPECT_TRUE(balance.add(std::numeric_limits<double>::quiet_NaN(), 1e-6, kFill, kTolerance, kPeriod));
}

TEST(LiquidBalance, ItsVerdictLatchesAsLiquidImbalance) {
  auto in = quiet_bench();
  safety::SupervisorState s;
  EXPECT_EQ(safety::evaluate(s, limits(), in), 0u);
  in.liquid_imbalance = true;
  EXPECT_EQ(safety::evaluate(s, limits(), in), safety::faults::kLiquidImbalance);
}

TEST(HeadLimits, AnImpossibleHeadLatchesAfterItsRunAndNamesTheTank) {
  const auto l = limits();
  for (int t = 0; t < model::kLiquidTankCount; ++t) {
    for (double head : {-safety::kHeadMarginPa - 1.0, quiet_bench().full_head_pa[t] + safety::kHeadMarginPa + 1.0}) {
      auto in = quiet_bench();
      in.measured_gauge_pa[model::tank_gas_index(t)] = 1000.0;
      in.measured_gauge_pa[model::tank_liquid_index(t)] = 1000.0 + head;
      safety::SupervisorState s;
      for (int k = 0; k < l.max_rejected_steps; ++k) ASSERT_EQ(safety::evaluate(s, l, in), 0u) << t << " " << k;
      EXPECT_EQ(safety::evaluate(s, l, in), safety::faults::kSensorImplausible) << "tank " << t << " head " << head;
      EXPECT_EQ(s.implausible_head_mask, 1u << t);
    }
    // Just inside either end: never.
    for (double head : {-safety::kHeadMarginPa + 1.0, quiet_bench().full_head_pa[t] + safety::kHeadMarginPa - 1.0}) {
      auto in = quiet_bench();
      in.measured_gauge_pa[model::tank_gas_index(t)] = 1000.0;
      in.measured_gauge_pa[model::tank_liquid_index(t)] = 1000.0 + head;
      safety::SupervisorState s;
      for (int k = 0; k < 3 * l.max_rejected_steps; ++k) ASSERT_EQ(safety::evaluate(s, l, in), 0u) << t << " " << k;
    }
  }
}

TEST(HeadLimits, AreNotJudgedWhileCalibrating) {
  const auto l = limits();
  auto in = quiet_bench();
  in.estimating = false;
  in.measured_gauge_pa[model::kLvPressure] = -10000.0;  // a head of −75 mmHg
  safety::SupervisorState s;
  for (int k = 0; k < 3 * l.max_rejected_steps; ++k) ASSERT_EQ(safety::evaluate(s, l, in), 0u) << k;
}

// The control step's calibrate command.
struct Rig {
  control::ControlConfig<double> config = test::test_control_config<double>();
  control::ControlState<double> state;
  io::SensorSample rest;
  Rig() {
    config.calibration = {918.6e-6, units::mmhg_to_pa(100.0), units::mmhg_to_pa(5.0), 0.05, units::mmhg_to_pa(0.2)};
    config.safety.max_fill_error_m3 = 3e-6;
    control::reset(state, config);
    const auto b = config.bench;
    model::BenchState<double> x = test::state_from(b, 0.0, 0.0, 118.6, 0.0, 300.0, 0.0, 500.0);
    rest = test::sample_of(config, x);
  }
};

TEST(CalibrateCommand, RefusedWhileRunningCalibratingOrFaultedAndStopAbortsIt) {
  Rig r;
  control::step(r.state, r.config, r.rest);
  ASSERT_EQ(control::apply_command(r.state, r.config, CommandCode::start, 0.0f).result, CommandResult::ok);
  EXPECT_EQ(control::apply_command(r.state, r.config, CommandCode::calibrate, 0.0f).result,
            CommandResult::rejected_while_running);
  control::apply_command(r.state, r.config, CommandCode::stop, 0.0f);

  const auto begun = control::apply_command(r.state, r.config, CommandCode::calibrate, 0.0f);
  EXPECT_EQ(begun.result, CommandResult::ok);
  EXPECT_EQ(begun.value_in_effect, 1.0f);
  EXPECT_TRUE(r.state.calibration.active());
  const auto out = control::step(r.state, r.config, r.rest);
  EXPECT_NE(out.status & control::status_bits::kCalibrating, 0u);
  EXPECT_EQ(out.status & control::status_bits::kRunning, 0u);
  EXPECT_EQ(control::apply_command(r.state, r.config, CommandCode::start, 0.0f).result,
            CommandResult::rejected_while_calibrating);
  EXPECT_EQ(control::apply_command(r.state, r.config, CommandCode::calibrate, 0.0f).result,
            CommandResult::rejected_while_calibrating);

  const auto before = r.config.sensors;
  control::apply_command(r.state, r.config, CommandCode::stop, 0.0f);
  EXPECT_FALSE(r.state.calibration.active());
  EXPECT_EQ(r.state.calibration.report().failure, calibration::Failure::stopped);
  EXPECT_FALSE(control::take_calibration(r.state, r.config)) << "a failed calibration changes nothing";
  for (int ch = 0; ch < 7; ++ch) {
    EXPECT_EQ(r.config.sensors.channels[ch].offset_pa, before.channels[ch].offset_pa);
    EXPECT_EQ(r.config.sensors.channels[ch].gain_pa_per_count, before.channels[ch].gain_pa_per_count);
  }

  r.state.supervisor.latched = safety::faults::kOverpressure;
  EXPECT_EQ(control::apply_command(r.state, r.config, CommandCode::calibrate, 0.0f).result,
            CommandResult::rejected_while_faulted);
}

TEST(CalibrateCommand, WithoutAStatedFillItEndsAtOnceAndSaysSo) {
  Rig r;
  r.config.calibration.total_fill_m3 = 0.0;
  const auto reply = control::apply_command(r.state, r.config, CommandCode::calibrate, 0.0f);
  EXPECT_EQ(reply.result, CommandResult::ok);
  EXPECT_EQ(reply.value_in_effect, 0.0f);
  EXPECT_EQ(r.state.calibration.report().phase, calibration::Phase::failed);
  EXPECT_EQ(r.state.calibration.report().failure, calibration::Failure::fill_not_stated);
}

TEST(CalibrateCommand, AChannelThatGivesNoSampleIsNamedByTheSupervisorsRun) {
  Rig r;
  control::apply_command(r.state, r.config, CommandCode::calibrate, 0.0f);
  io::SensorSample broken = r.rest;
  broken.valid_mask = static_cast<std::uint8_t>(layout::kAllChannelsMask & ~(1u << layout::kAoPressure));
  for (int k = 0; k <= r.config.safety.max_missing_steps; ++k) control::step(r.state, r.config, broken);
  EXPECT_EQ(r.state.calibration.report().failure, calibration::Failure::channel_missing);
  EXPECT_EQ(r.state.calibration.report().channel, layout::kAoPressure);
  EXPECT_EQ(r.state.supervisor.latched, safety::faults::kSensorMissing);
}

}  // namespace
}  // namespace hmcl
