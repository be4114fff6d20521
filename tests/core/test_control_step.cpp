// The control step as the firmware runs it: safe state until start, the
// supervisor's latched faults, and the commands' range checks.
#include <gtest/gtest.h>

#include <cmath>

#include "core_test_support.hpp"
#include "hmcl/model/discrete_model.hpp"

namespace {

using namespace hmcl;
using control::CommandCode;
using control::CommandResult;
namespace sb = control::status_bits;

struct Bench {
  control::ControlConfig<float> config = test::test_control_config<float>();
  control::ControlState<float> state;
  model::BenchState<double> x = test::state_from(test::test_bench(), 160, 10, 118.6, 70, 300, 18, 500);
  Bench() { control::reset(state, config); }
  // One period: the controller sees the bench, then the bench moves under
  // the valves as commanded (its own Euler model, in double).
  control::ValveOutputs<float> step() { return step_with(test::sample_of(config, x)); }
  control::ValveOutputs<float> step_with(const io::SensorSample& sample) {
    const auto out = control::step(state, config, sample);
    x = model::euler_step(config.bench.cast<double>(), x, out.conductances.cast<double>().eval(), 1e-3);
    return out;
  }
};

// Inlets shut; every vent open but those the ordered venting holds, shut.
void expect_safe(const control::ValveOutputs<float>& out) {
  EXPECT_TRUE(out.status & sb::kSafeState);
  EXPECT_FALSE(out.status & sb::kRunning);
  for (int v : {model::kSupplyValve, model::kLvInletValve, model::kLaInletValve, model::kAoInletValve}) {
    EXPECT_EQ(out.dac_codes[v], 0) << "inlet " << v << " must be shut";
    EXPECT_FALSE((out.held_vents >> v) & 1u) << "only vents are held";
  }
  for (int v : {model::kLvVentValve, model::kLaVentValve, model::kAoVentValve}) {
    const bool held = (out.held_vents >> v) & 1u;
    EXPECT_EQ(out.dac_codes[v], held ? 0 : 4095) << "vent " << v << (held ? " held shut" : " open");
    if (held) {
      EXPECT_EQ(out.conductances[v], 0.0f);
    }
  }
}

TEST(ControlStep, ValvesStaySafeFromResetUntilStart) {
  Bench b;
  for (int k = 0; k < 100; ++k) expect_safe(b.step());
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::start, 0.0f).result, CommandResult::ok);
  const auto out = b.step();
  EXPECT_TRUE(out.status & sb::kRunning);
  EXPECT_FALSE(out.status & sb::kSafeState);
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::stop, 0.0f).result, CommandResult::ok);
  expect_safe(b.step());
}

// Before start, the test bench's AO cushion (70 mmHg) is above the LA and
// the LA above the LV: the safe state vents the AO and holds the LA's and
// the LV's vents (docs/control.md §7), at the measured bottom pressures.
TEST(ControlStep, TheSafeStateHoldsTheVentsOfTanksThatWouldTakeLiquid) {
  Bench b;
  const auto sample = test::sample_of(b.config, b.x);
  auto out = b.step_with(sample);
  expect_safe(out);
  EXPECT_EQ(out.held_vents, (1u << model::kLvVentValve) | (1u << model::kLaVentValve));
  EXPECT_EQ(b.state.applied[model::kLvVentValve], 0.0f) << "the estimator predicts with the vent shut";
  EXPECT_EQ(b.state.applied[model::kLaVentValve], 0.0f);
  EXPECT_GT(b.state.applied[model::kAoVentValve], 0.0f);
  // P_LA not read this step: nothing holds the LV's vent any more.
  auto without_la = sample;
  without_la.valid_mask = layout::kAllChannelsMask & ~(1u << model::kLaPressure);
  out = b.step_with(without_la);
  expect_safe(out);
  EXPECT_EQ(out.held_vents, 0u);
  // Latched and stopped, the same rule.
  control::apply_command(b.state, b.config, CommandCode::start, 0.0f);
  auto over = test::sample_of(b.config, b.x);
  over.counts[model::kAoPressure] = b.config.sensors.counts(model::kAoPressure, float(units::mmhg_to_pa(260.0)));
  out = b.step_with(over);
  ASSERT_TRUE(out.fault_code & safety::faults::kOverpressure);
  expect_safe(out);
  // The AO's jump to 260 mmHg failed the innovation gate, and still judges:
  // after a valve fault the model, not the channel, is wrong.
  ASSERT_TRUE(b.state.report.rejected_mask & (1u << model::kAoPressure)) << "the AO reading was rejected";
  EXPECT_EQ(out.held_vents, (1u << model::kLvVentValve) | (1u << model::kLaVentValve));
}

TEST(ControlStep, StartNeedsAnInitialisedEstimator) {
  Bench b;
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::start, 0.0f).result,
            CommandResult::rejected_while_faulted);
  b.step();
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::start, 0.0f).result, CommandResult::ok);
}

TEST(ControlStep, AMissingSensorLatchesAFaultAndTheSafeState) {
  Bench b;
  b.step();
  control::apply_command(b.state, b.config, CommandCode::start, 0.0f);
  auto sample = test::sample_of(b.config, b.x);
  sample.valid_mask = layout::kAllChannelsMask & ~(1u << model::kLvGasPressure);
  control::ValveOutputs<float> out;
  for (int k = 0; k < b.config.safety.max_missing_steps; ++k) {
    out = b.step_with(sample);
    EXPECT_EQ(out.fault_code, 0) << "tolerated for " << b.config.safety.max_missing_steps << " steps, step " << k;
  }
  out = b.step_with(sample);
  EXPECT_TRUE(out.fault_code & safety::faults::kSensorMissing);
  EXPECT_TRUE(out.status & sb::kFaultLatched);
  EXPECT_TRUE(out.status & sb::kSensorFault);
  expect_safe(out);
  // Latched: the sensor coming back does not release the valves by itself...
  out = b.step();
  expect_safe(out);
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::start, 0.0f).result,
            CommandResult::rejected_while_faulted);
  // ...nor does clear_faults until the channel has been good for a run of
  // max_missing_steps samples (the ack names what stays latched)...
  for (int k = 2; k < b.config.safety.max_missing_steps; ++k) out = b.step();  // good for max − 1 samples
  const auto kept = control::apply_command(b.state, b.config, CommandCode::clear_faults, 0.0f);
  EXPECT_EQ(kept.result, CommandResult::rejected_cause_persists) << "good for one sample less than the run";
  EXPECT_EQ(kept.value_in_effect, float(safety::faults::kSensorMissing));
  out = b.step();
  expect_safe(out);
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::start, 0.0f).result,
            CommandResult::rejected_while_faulted);
  // ...and then it does.
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::clear_faults, 0.0f).result, CommandResult::ok);
  out = b.step();
  EXPECT_EQ(out.fault_code, 0);
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::start, 0.0f).result, CommandResult::ok);
}

// A channel gone for good: clear_faults keeps sensor_missing latched, however
// often it is sent, and the valves stay safe (a clear used to restart the
// run, and the controller drove for max_missing_steps periods blind).
TEST(ControlStep, AClearedFaultWhoseCauseStaysKeepsTheValvesSafe) {
  Bench b;
  b.step();
  control::apply_command(b.state, b.config, CommandCode::start, 0.0f);
  auto sample = test::sample_of(b.config, b.x);
  sample.valid_mask = layout::kAllChannelsMask & ~(1u << model::kLvPressure);
  control::ValveOutputs<float> out;
  for (int k = 0; k <= b.config.safety.max_missing_steps; ++k) out = b.step_with(sample);
  ASSERT_TRUE(out.fault_code & safety::faults::kSensorMissing);
  for (int k = 0; k < 200; ++k) {
    EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::clear_faults, 0.0f).result,
              CommandResult::rejected_cause_persists);
    EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::start, 0.0f).result,
              CommandResult::rejected_while_faulted);
    out = b.step_with(sample);
    ASSERT_TRUE(out.fault_code & safety::faults::kSensorMissing) << "period " << k;
    expect_safe(out);
  }
}

// A filter that diverged would latch the same fault again at once; after
// clear_faults it starts again from the next sample.
TEST(ControlStep, ClearFaultsRestartsAFilterThatDiverged) {
  Bench b;
  b.step();
  control::apply_command(b.state, b.config, CommandCode::start, 0.0f);
  b.state.ekf.reset_to(b.state.ekf.state(), -b.state.ekf.covariance());
  auto out = b.step();
  EXPECT_TRUE(out.fault_code & safety::faults::kEstimatorDiverged);
  expect_safe(out);
  control::apply_command(b.state, b.config, CommandCode::clear_faults, 0.0f);
  out = b.step();
  EXPECT_EQ(out.fault_code, 0) << "the filter started again from this sample";
  EXPECT_TRUE(b.state.ekf.healthy(b.config.bench));
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::start, 0.0f).result, CommandResult::ok);
}

// P1 must stay below the compressor, or g1 could never lift it there.
TEST(ControlStep, AP1TargetAboveTheCompressorIsRefused) {
  Bench b;
  b.config.safety.max_balance_gauge_pa = float(units::mmhg_to_pa(2000.0));
  b.config.safety.max_tank_gauge_pa = float(units::mmhg_to_pa(2000.0));
  const float compressor_mmhg =
      float(units::pa_to_mmhg(b.config.bench.compressor_pressure_pa - b.config.bench.atmospheric_pressure_pa));
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::set_p1_ref_mmhg, compressor_mmhg + 1.0f).result,
            CommandResult::rejected_out_of_range);
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::set_p1_ref_mmhg, compressor_mmhg - 10.0f).result,
            CommandResult::ok);
}

// No inlet feeds a tank from above its limit: P1_ref stays below it, at it
// refused, one float below taken.
TEST(ControlStep, AP1TargetAtTheTankLimitIsRefused) {
  Bench b;
  b.config.safety.max_tank_gauge_pa = float(units::mmhg_to_pa(200.0));
  const float limit_mmhg = float(units::pa_to_mmhg(b.config.safety.max_tank_gauge_pa));
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::set_p1_ref_mmhg, limit_mmhg + 0.01f).result,
            CommandResult::rejected_out_of_range);
  EXPECT_EQ(control::apply_command(b.state, b.config, CommandCode::set_p1_ref_mmhg, limit_mmhg - 0.01f).result,
            CommandResult::ok);
}

TEST(ControlStep, OverpressureLatchesImmediately) {
  Bench b;
  b.step();
  control::apply_command(b.state, b.config, CommandCode::start, 0.0f);
  auto sample = test::sample_of(b.config, b.x);
  sample.counts[model::kAoPressure] = b.config.sensors.counts(model::kAoPressure, float(units::mmhg_to_pa(260.0)));
  const auto out = control::step(b.state, b.config, sample);
  EXPECT_TRUE(out.fault_code & safety::faults::kOverpressure);
  expect_safe(out);
}

// A reading at the top rail is above the range, so above the limit however
// close the limit lies to the rail: overpressure (supply_overpressure on P1)
// at once, on every channel; one code below the rail is a measurement.
TEST(ControlStep, AReadingAtTheTopRailLatchesOverpressureAtOnceOnEveryChannel) {
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    Bench b;
    b.step();
    auto sample = test::sample_of(b.config, b.x);
    sample.counts[ch] = b.config.sensors.full_scale_counts;
    const auto out = control::step(b.state, b.config, sample);
    const std::uint16_t expected = ch == model::kBalancePressure ? safety::faults::kSupplyOverpressure
                                                                 : safety::faults::kOverpressure;
    EXPECT_EQ(out.fault_code & (safety::faults::kOverpressure | safety::faults::kSupplyOverpressure), expected)
        << "channel " << ch;
    expect_safe(out);
    Bench below;
    below.config.safety.max_tank_gauge_pa = below.config.sensors.gauge_pa(ch, std::uint16_t(below.config.sensors.full_scale_counts - 1));
    below.config.safety.max_balance_gauge_pa = below.config.safety.max_tank_gauge_pa;
    below.step();
    auto just_below = test::sample_of(below.config, below.x);
    just_below.counts[ch] = std::uint16_t(below.config.sensors.full_scale_counts - 1);
    EXPECT_EQ(control::step(below.state, below.config, just_below).fault_code &
                  (safety::faults::kOverpressure | safety::faults::kSupplyOverpressure),
              0)
        << "channel " << ch << ": one code below the rail, at the limit";
  }
}

// A sensor stuck 40 mmHg high: the filter cannot explain it with the others,
// and within a second the supervisor latches a fault — which one depends on
// how the estimate is pulled (the channel's innovations gated out, or the
// volume driven out of its window) — and the valves go safe.
TEST(ControlStep, ASensorThatKeepsLyingLatchesAFaultAndTheSafeState) {
  Bench b;
  b.step();
  control::apply_command(b.state, b.config, CommandCode::start, 0.0f);
  control::ValveOutputs<float> out;
  int steps = 0;
  while (out.fault_code == 0 && steps < 1000) {
    auto sample = test::sample_of(b.config, b.x);
    sample.counts[model::kLvGasPressure] = std::uint16_t(
        sample.counts[model::kLvGasPressure] + b.config.sensors.counts(0, float(units::mmhg_to_pa(40.0))));
    out = b.step_with(sample);
    ++steps;
  }
  EXPECT_TRUE(out.fault_code & (safety::faults::kSensorImplausible | safety::faults::kEstimatorDiverged |
                                safety::faults::kVolumeOutOfRange))
      << "fault " << out.fault_code;
  EXPECT_LT(steps, 1000);
  expect_safe(out);
}

TEST(ControlStep, CommandsAreRangeChecked) {
  Bench b;
  auto& s = b.state;
  const auto& c = b.config;
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_heart_rate_bpm, 19.0f).result,
            CommandResult::rejected_out_of_range);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_heart_rate_bpm, 251.0f).result,
            CommandResult::rejected_out_of_range);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_heart_rate_bpm, std::nanf("")).result,
            CommandResult::rejected_out_of_range);
  const auto ok = control::apply_command(s, c, CommandCode::set_heart_rate_bpm, 75.0f);
  EXPECT_EQ(ok.result, CommandResult::ok);
  EXPECT_EQ(ok.value_in_effect, 75.0f);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_v_ref_max_ml, 40.0f).result,
            CommandResult::rejected_out_of_range) << "below V_min";
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_v_ref_max_ml, 290.0f).result,
            CommandResult::rejected_out_of_range) << "beyond the safety window";
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_v_ref_min_ml, 55.0f).result, CommandResult::ok);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_p1_ref_mmhg, -5.0f).result,
            CommandResult::rejected_out_of_range);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_p1_ref_mmhg, 150.0f).result, CommandResult::ok);
  EXPECT_EQ(control::apply_command(s, c, static_cast<CommandCode>(200), 0.0f).result, CommandResult::unknown_command);
  EXPECT_EQ(s.requested.heart_rate_bpm, 75.0f);
  EXPECT_FLOAT_EQ(s.requested.v_min_m3, 55e-6f);
}

// CommandAck's value is the value now in effect (docs/formats.md): for an
// accepted set-point the one held, read back in the command's unit (which
// may round differently from the request), for a refused one the old one.
TEST(ControlStep, AcksSayTheValueNowInEffect) {
  Bench b;
  auto& s = b.state;
  const auto& c = b.config;
  const auto p1 = control::apply_command(s, c, CommandCode::set_p1_ref_mmhg, 150.3f);
  ASSERT_EQ(p1.result, CommandResult::ok);
  EXPECT_EQ(p1.value_in_effect, float(units::pa_to_mmhg(s.p1_ref_pa - c.bench.atmospheric_pressure_pa)));
  EXPECT_NEAR(p1.value_in_effect, 150.3f, 1e-3f);
  const auto refused_p1 = control::apply_command(s, c, CommandCode::set_p1_ref_mmhg, -0.001f);
  EXPECT_EQ(refused_p1.result, CommandResult::rejected_out_of_range);
  EXPECT_EQ(refused_p1.value_in_effect, p1.value_in_effect);
  const auto v_max = control::apply_command(s, c, CommandCode::set_v_ref_max_ml, 117.3f);
  ASSERT_EQ(v_max.result, CommandResult::ok);
  EXPECT_EQ(v_max.value_in_effect, float(units::m3_to_ml(s.requested.v_max_m3)));
  const auto v_min = control::apply_command(s, c, CommandCode::set_v_ref_min_ml, 51.7f);
  ASSERT_EQ(v_min.result, CommandResult::ok);
  EXPECT_EQ(v_min.value_in_effect, float(units::m3_to_ml(s.requested.v_min_m3)));
  // The heart-rate bounds, on both sides.
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_heart_rate_bpm, 20.0f).result, CommandResult::ok);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_heart_rate_bpm, 250.0f).result, CommandResult::ok);
  const auto below = control::apply_command(s, c, CommandCode::set_heart_rate_bpm, std::nextafter(20.0f, 0.0f));
  EXPECT_EQ(below.result, CommandResult::rejected_out_of_range);
  EXPECT_EQ(below.value_in_effect, 250.0f) << "the old value";
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_heart_rate_bpm, std::nextafter(250.0f, 300.0f)).result,
            CommandResult::rejected_out_of_range);
  // start: 1 running; stop: 0; clear_faults: 0 (nothing latched); ping: echoed.
  EXPECT_EQ(control::apply_command(s, c, CommandCode::stop, 5.0f).value_in_effect, 0.0f);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::clear_faults, 5.0f).value_in_effect, 0.0f);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::ping, 5.0f).value_in_effect, 5.0f);
}

TEST(ControlStep, AppliedConductancesAreWhatTheCodesGive) {
  Bench b;
  b.step();
  control::apply_command(b.state, b.config, CommandCode::start, 0.0f);
  for (int k = 0; k < 50; ++k) {
    const auto out = b.step();
    for (int v = 0; v < 7; ++v) {
      const float current = io::current_for_code(b.config.valves[v], out.dac_codes[v]);
      const float drop = model::gas_valve_pressure_differences(b.config.bench, b.state.report.estimated_pressures_pa)[v];
      EXPECT_EQ(out.conductances[v], io::conductance_for_current(b.config.valve_characteristic, b.config.valves[v],
                                                                 current, drop));
      EXPECT_EQ(b.state.applied[v], out.conductances[v]) << "the next prediction uses them";
    }
  }
}

}  // namespace

namespace hmcl {
namespace {

// control::authority_limits (docs/control.md §8): each flag on both sides of
// its threshold, and only for the loop's own valve in its own phase.
TEST(AuthorityLimits, EachFlagNeedsItsSaturationItsPhaseAndOneMillilitre) {
  namespace sb = control::status_bits;
  const double ml = 1e-6;
  auto fbl = [&](bool ejecting, double wanted_rate, bool saturated, double e_v_m3) {
    control::FblCommand<double> c;
    c.ejecting = ejecting;
    c.wanted_lv_gas_rate_kg_per_s = wanted_rate;
    c.lv_valve_saturated = saturated;
    c.volume_error_next_m3 = e_v_m3;
    return c;
  };
  const double p1_ref = 101325.0 + 21331.0, g1_max = 3e-8;
  auto limits = [&](const control::FblCommand<double>& c, double wanted_g1 = 0.0, double p1 = 101325.0 + 21331.0) {
    return control::authority_limits(c, wanted_g1, g1_max, p1, p1_ref);
  };
  // Filling: V_LV below V_ref by more than 1 ml with the vent saturated.
  EXPECT_EQ(limits(fbl(false, -1e-3, true, 1.01 * ml)), sb::kFillLimited);
  EXPECT_EQ(limits(fbl(false, -1e-3, true, 0.99 * ml)), 0u) << "inside the 1 ml budget";
  EXPECT_EQ(limits(fbl(false, -1e-3, false, 5 * ml)), 0u) << "vent not saturated";
  EXPECT_EQ(limits(fbl(false, -1e-3, true, -5 * ml)), 0u) << "ahead of V_ref, not behind";
  EXPECT_EQ(limits(fbl(false, +1e-3, true, 5 * ml)), 0u) << "the inlet, not the vent";
  // Ejecting: V_LV above V_ref by more than 1 ml with the inlet saturated.
  EXPECT_EQ(limits(fbl(true, +1e-3, true, -1.01 * ml)), sb::kEjectLimited);
  EXPECT_EQ(limits(fbl(true, +1e-3, true, -0.99 * ml)), 0u);
  EXPECT_EQ(limits(fbl(true, -1e-3, true, -5 * ml)), 0u) << "the vent, not the inlet";
  // Supply: g1 at its limit and P1 more than 2 mmHg short.
  const auto none = fbl(false, 0.0, false, 0.0);
  EXPECT_EQ(limits(none, g1_max, p1_ref - 267.0), sb::kSupplyLimited);
  EXPECT_EQ(limits(none, g1_max, p1_ref - 266.0), 0u) << "within 2 mmHg";
  EXPECT_EQ(limits(none, 0.99 * g1_max, p1_ref - 1000.0), 0u) << "g1 not at its limit";
}

}  // namespace
}  // namespace hmcl

namespace hmcl {
namespace {

// The supervisor's two latches on the estimator's verdicts, each on both
// sides of its limit: a model disagreement that persists (sensors failing
// together) and a path conductance scale held on its bound.
TEST(SupervisorVerdicts, PersistentDisagreementAndAScaleOnItsBoundLatch) {
  const safety::SafetyLimits<double> limits = test::wide_safety_limits();
  safety::SupervisorInputs<double> in = test::still_supervisor_inputs();

  safety::SupervisorState s;
  in.model_disagreement = true;
  for (int k = 0; k < limits.max_rejected_steps; ++k) EXPECT_EQ(safety::evaluate(s, limits, in), 0u) << k;
  EXPECT_EQ(safety::evaluate(s, limits, in), safety::faults::kSensorImplausible) << "one more than the limit";
  in.model_disagreement = false;
  EXPECT_EQ(safety::evaluate(s, limits, in), 0u) << "a sample that agrees ends the run";

  safety::SupervisorState b;
  in.parameters_at_bound = true;
  for (int k = 0; k < safety::kMaxStepsWithParameterAtBound; ++k) EXPECT_EQ(safety::evaluate(b, limits, in), 0u);
  EXPECT_EQ(safety::evaluate(b, limits, in), safety::faults::kEstimatorDiverged);
}

}  // namespace
}  // namespace hmcl

namespace {

// The gas mass a cushion command aims at: `gauge_mmhg` at the stated liquid.
double cushion_target_kg(const control::ControlConfig<float>& c, int tank, double gauge_mmhg) {
  const auto bench = c.bench.cast<double>();
  return model::cushion_gas_mass(bench, bench.tank(tank), bench.atmospheric_pressure_pa + units::mmhg_to_pa(gauge_mmhg),
                                 double(c.ekf.prior_liquid_m3[tank]));
}

// A gas mass error as the pressure it makes at the stated liquid.
double mass_error_mmhg(const control::ControlConfig<float>& c, int tank, double error_kg) {
  const auto bench = c.bench.cast<double>();
  return units::pa_to_mmhg(error_kg * bench.rt() /
                           (bench.tank(tank).total_volume_m3 - double(c.ekf.prior_liquid_m3[tank])));
}

}  // namespace

// set_ao_cushion_mmhg (code 11) and set_la_cushion_mmhg (12): the target in
// mmHg gauge at the stated liquid; the ack says the cushion's target now in
// effect (NaN: none).
TEST(ControlStep, ACushionTargetIsRangeCheckedAndAcked) {
  Bench b;
  auto& s = b.state;
  const auto& c = b.config;
  EXPECT_TRUE(std::isnan(control::apply_command(s, c, CommandCode::set_ao_cushion_mmhg, -1.0f).value_in_effect))
      << "refused with no target yet: none in effect";
  const auto ao = control::apply_command(s, c, CommandCode::set_ao_cushion_mmhg, 90.0f);
  EXPECT_EQ(ao.result, CommandResult::ok);
  EXPECT_NEAR(ao.value_in_effect, 90.0f, 1e-4f);
  const auto la = control::apply_command(s, c, CommandCode::set_la_cushion_mmhg, 10.5f);
  EXPECT_EQ(la.result, CommandResult::ok);
  EXPECT_NEAR(la.value_in_effect, 10.5f, 1e-4f);
  EXPECT_NEAR(double(s.cushion_charge.cushions[0].gas_mass_kg), cushion_target_kg(c, model::kAoTank, 90.0), 1e-9);
  EXPECT_NEAR(double(s.cushion_charge.cushions[1].gas_mass_kg), cushion_target_kg(c, model::kLaTank, 10.5), 1e-9);
  // Not finite, below 0, at P1 (160 mmHg: the inlet could not get there):
  // refused, the old target stays and is what the ack says.
  for (float value : {-0.01f, 160.0f, std::nanf(""), INFINITY}) {
    const auto r = control::apply_command(s, c, CommandCode::set_ao_cushion_mmhg, value);
    EXPECT_EQ(r.result, CommandResult::rejected_out_of_range) << value;
    EXPECT_NEAR(r.value_in_effect, 90.0f, 1e-4f) << value;
  }
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_la_cushion_mmhg, 159.9f).result, CommandResult::ok);
  EXPECT_EQ(control::apply_command(s, c, CommandCode::set_la_cushion_mmhg, 0.0f).result, CommandResult::ok)
      << "0 mmHg: atmospheric at the stated liquid";
  EXPECT_NEAR(double(s.cushion_charge.cushions[0].gas_mass_kg), cushion_target_kg(c, model::kAoTank, 90.0), 1e-9);
}

// While running, the inlet raises the AO cushion's gas and the vent lowers
// the LA's, each to its target at the stated liquid; stopped, nothing moves
// but the safe state's vents, and the charge waits for the run.
TEST(ControlStep, ACushionChargeMovesTheGasToItsTargetWhileRunning) {
  Bench b;
  auto& s = b.state;
  const auto& c = b.config;
  ASSERT_EQ(control::apply_command(s, c, CommandCode::set_ao_cushion_mmhg, 85.0f).result, CommandResult::ok);
  ASSERT_EQ(control::apply_command(s, c, CommandCode::set_la_cushion_mmhg, 12.0f).result, CommandResult::ok);
  for (int k = 0; k < 50; ++k) expect_safe(b.step());
  EXPECT_TRUE(s.cushion_charge.cushions[0].active);
  EXPECT_TRUE(s.cushion_charge.cushions[1].active);
  ASSERT_EQ(control::apply_command(s, c, CommandCode::start, 0.0f).result, CommandResult::ok);
  bool inlet_opened = false, vent_opened = false;
  int periods = 0;
  for (; periods < 20000 && (s.cushion_charge.cushions[0].active || s.cushion_charge.cushions[1].active); ++periods) {
    const auto out = b.step();
    ASSERT_EQ(out.fault_code, 0) << "period " << periods;
    inlet_opened = inlet_opened || out.dac_codes[model::kAoInletValve] > 0;
    vent_opened = vent_opened || out.dac_codes[model::kLaVentValve] > 0;
    EXPECT_EQ(out.dac_codes[model::kAoVentValve], 0) << "the AO cushion only fills";
    EXPECT_EQ(out.dac_codes[model::kLaInletValve], 0) << "the LA cushion only vents";
  }
  EXPECT_TRUE(inlet_opened);
  EXPECT_TRUE(vent_opened);
  EXPECT_LT(periods, 20000) << "the charges never ended";
  // Both done: the true masses within 0.2 mmHg of the targets at the stated liquid.
  EXPECT_LT(std::abs(mass_error_mmhg(c, model::kAoTank, b.x[model::kAoGasMass] - cushion_target_kg(c, model::kAoTank, 85.0))), 0.2);
  EXPECT_LT(std::abs(mass_error_mmhg(c, model::kLaTank, b.x[model::kLaGasMass] - cushion_target_kg(c, model::kLaTank, 12.0))), 0.2);
  // And the cushions closed again (the configuration holds them shut).
  for (int k = 0; k < 100; ++k) {
    const auto out = b.step();
    for (int v : {model::kLaInletValve, model::kAoInletValve, model::kLaVentValve, model::kAoVentValve}) {
      EXPECT_EQ(out.dac_codes[v], 0) << "valve " << v;
    }
  }
}
