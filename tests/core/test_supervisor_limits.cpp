// The supervisor's limits at their boundaries, in float (the target's core)
// and double: a value exactly at a limit latches nothing, the next float
// beyond it latches the limit's own bit, and nothing else. Each run limit is
// given its own value (missing 20, frozen 35, rejected 50) so that a run
// compared with another run's limit is caught. What the neighbouring suites
// already pin is not repeated: the frozen run per channel with its limit 0
// (test_actuator_checks.cpp), the head run ±1 Pa inside and outside the
// margin, the balance's full windows at ±0.1 % (test_transducer_checks.cpp),
// the double disagreement run (test_control_step.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core_test_support.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/units.hpp"

namespace hmcl {
namespace {

namespace faults = safety::faults;

constexpr std::uint16_t kMaxMissing = 20, kMaxFrozen = 35, kMaxRejected = 50;

template <typename T>
T above(T v) { return std::nextafter(v, std::numeric_limits<T>::infinity()); }
template <typename T>
T below(T v) { return std::nextafter(v, -std::numeric_limits<T>::infinity()); }

// The shipped pv scenario's limits (sim_host/scenarios/defaults.json), run
// limits made distinct.
template <typename T>
safety::SafetyLimits<T> limits() {
  safety::SafetyLimits<T> l;
  l.max_tank_gauge_pa = T(units::mmhg_to_pa(250.0));
  l.max_balance_gauge_pa = T(units::mmhg_to_pa(280.0));
  l.min_lv_volume_m3 = T(units::ml_to_m3(10.0));
  l.max_lv_volume_m3 = T(units::ml_to_m3(280.0));
  l.max_missing_steps = kMaxMissing;
  l.max_frozen_steps = kMaxFrozen;
  l.max_rejected_steps = kMaxRejected;
  l.max_fill_error_m3 = T(3e-6);
  return l;
}

// A still bench, every channel fitted and read at 0 gauge, the LV at 100 ml.
template <typename T>
safety::SupervisorInputs<T> still_bench() {
  safety::SupervisorInputs<T> in;
  in.measured_gauge_pa.setZero();
  in.usable_mask = in.enabled_mask = layout::kAllChannelsMask;
  in.lv_volume_estimate_m3 = T(1e-4);
  in.full_head_pa = {T(1467.0), T(2152.0), T(2447.0)};
  return in;
}

// The codes of sample k: every channel moves each sample, so no run of
// frozen codes builds up unless a test wants one.
template <typename T>
void flicker(safety::SupervisorInputs<T>& in, int k) {
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) in.counts[ch] = static_cast<std::uint16_t>(1000 + ch + (k & 1));
}

bool is_balance(int ch) { return ch == model::kBalancePressure; }

// Every channel of channel ch's tank (or P1 alone) at gauge `pa`; the head
// between a tank's two channels stays 0.
template <typename T>
void set_tank_of(safety::SupervisorInputs<T>& in, int ch, T pa) {
  if (is_balance(ch)) {
    in.measured_gauge_pa[ch] = pa;
    return;
  }
  for (int t = 0; t < model::kLiquidTankCount; ++t) {
    if (model::tank_gas_index(t) == ch || model::tank_liquid_index(t) == ch) {
      in.measured_gauge_pa[model::tank_gas_index(t)] = pa;
      in.measured_gauge_pa[model::tank_liquid_index(t)] = pa;
    }
  }
}

template <typename T>
class SupervisorLimits : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(SupervisorLimits, Scalars);

// P1 against Tank 1's limit and its own bit; the six tank channels against
// the tanks' limit (lower than Tank 1's: P1 judged by the tanks' limit would
// latch at it) and overpressure.
TYPED_TEST(SupervisorLimits, EachChannelAtItsPressureLimitLatchesNothingAndOneFloatAboveLatchesItsBit) {
  using T = TypeParam;
  const auto l = limits<T>();
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    SCOPED_TRACE(ch);
    const T limit = is_balance(ch) ? l.max_balance_gauge_pa : l.max_tank_gauge_pa;
    auto in = still_bench<T>();
    set_tank_of(in, ch, limit);
    safety::SupervisorState at;
    EXPECT_EQ(safety::evaluate(at, l, in), 0u) << "exactly at " << limit << " Pa";
    in.measured_gauge_pa[ch] = above(limit);
    safety::SupervisorState beyond;
    EXPECT_EQ(safety::evaluate(beyond, l, in), is_balance(ch) ? faults::kSupplyOverpressure : faults::kOverpressure);
  }
}

// A run of exactly max_missing_steps unusable samples is allowed, the next
// latches sensor_missing; while unusable, a reading far above the limit is
// not judged (it is not a reading). A usable sample ends the run.
TYPED_TEST(SupervisorLimits, MissingRunLatchesOneSampleAfterItsLimitAndAnUnusableReadingIsNotJudged) {
  using T = TypeParam;
  const auto l = limits<T>();
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    SCOPED_TRACE(ch);
    safety::SupervisorState s;
    auto in = still_bench<T>();
    in.usable_mask = static_cast<std::uint8_t>(layout::kAllChannelsMask & ~(1u << ch));
    in.measured_gauge_pa[ch] = T(2) * l.max_balance_gauge_pa;
    int k = 0;
    for (; k < kMaxMissing; ++k) {
      flicker(in, k);
      ASSERT_EQ(safety::evaluate(s, l, in), 0u) << "unusable sample " << k + 1;
    }
    flicker(in, k++);
    EXPECT_EQ(safety::evaluate(s, l, in), faults::kSensorMissing);
    in = still_bench<T>();
    flicker(in, k++);
    EXPECT_EQ(safety::evaluate(s, l, in), 0u) << "a usable sample ends the run";
    EXPECT_EQ(s.missing_run[ch], 0u);
  }
}

// The frozen run is judged by max_frozen_steps, not max_missing_steps: 35
// repeats pass where 20 would not. The first sample has nothing to repeat.
TYPED_TEST(SupervisorLimits, FrozenRunIsJudgedByItsOwnLimit) {
  using T = TypeParam;
  const auto l = limits<T>();
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    SCOPED_TRACE(ch);
    safety::SupervisorState s;
    auto in = still_bench<T>();
    int k = 0;
    auto step = [&] {
      const std::uint16_t frozen_code = 2000;
      flicker(in, k++);
      in.counts[ch] = frozen_code;
      return safety::evaluate(s, l, in);
    };
    for (int repeats = 0; repeats <= kMaxFrozen; ++repeats) ASSERT_EQ(step(), 0u) << repeats << " repeats";
    EXPECT_EQ(step(), faults::kSensorMissing) << kMaxFrozen + 1 << " repeats";
  }
}

// Gate rejections in a row: max_rejected_steps pass, the next latches
// sensor_implausible; every one is counted in the channel's total.
TYPED_TEST(SupervisorLimits, RejectedRunLatchesOneSampleAfterItsLimit) {
  using T = TypeParam;
  const auto l = limits<T>();
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    SCOPED_TRACE(ch);
    safety::SupervisorState s;
    auto in = still_bench<T>();
    in.rejected_mask = static_cast<std::uint8_t>(1u << ch);
    int k = 0;
    for (; k < kMaxRejected; ++k) {
      flicker(in, k);
      ASSERT_EQ(safety::evaluate(s, l, in), 0u) << "rejection " << k + 1;
    }
    flicker(in, k);
    EXPECT_EQ(safety::evaluate(s, l, in), faults::kSensorImplausible);
    EXPECT_EQ(s.rejected_total[ch], std::uint32_t(kMaxRejected) + 1);
    for (int other = 0; other < layout::kPressureChannelCount; ++other) {
      if (other != ch) {
        EXPECT_EQ(s.rejected_total[other], 0u) << "channel " << other;
      }
    }
  }
}

// The LV window is closed: either bound is inside, the next float outside
// (and NaN) is volume_out_of_range.
TYPED_TEST(SupervisorLimits, LvVolumeWindowIncludesItsBoundsAndNotTheFloatBeyond) {
  using T = TypeParam;
  const auto l = limits<T>();
  auto judge = [&](T volume) {
    auto in = still_bench<T>();
    flicker(in, 0);
    in.lv_volume_estimate_m3 = volume;
    safety::SupervisorState s;
    return safety::evaluate(s, l, in);
  };
  EXPECT_EQ(judge(l.min_lv_volume_m3), 0u);
  EXPECT_EQ(judge(l.max_lv_volume_m3), 0u);
  EXPECT_EQ(judge(below(l.min_lv_volume_m3)), faults::kVolumeOutOfRange);
  EXPECT_EQ(judge(above(l.max_lv_volume_m3)), faults::kVolumeOutOfRange);
  EXPECT_EQ(judge(std::numeric_limits<T>::quiet_NaN()), faults::kVolumeOutOfRange);
}

// A head of exactly −margin or full + margin is possible; the next float
// beyond is not, and latches after the rejected run. The gas channel reads
// 0 so that the head is the bottom reading exactly.
TYPED_TEST(SupervisorLimits, HeadIsPossibleExactlyAtItsMarginsAndImpossibleOneFloatBeyond) {
  using T = TypeParam;
  const auto l = limits<T>();
  for (int t = 0; t < model::kLiquidTankCount; ++t) {
    SCOPED_TRACE(t);
    const T full = still_bench<T>().full_head_pa[t];
    const T lowest = -T(safety::kHeadMarginPa), highest = full + T(safety::kHeadMarginPa);
    auto run = [&](T head, int samples) {
      safety::SupervisorState s;
      auto in = still_bench<T>();
      in.measured_gauge_pa[model::tank_liquid_index(t)] = head;
      std::uint16_t latched = 0;
      for (int k = 0; k < samples; ++k) {
        flicker(in, k);
        latched = static_cast<std::uint16_t>(latched | safety::evaluate(s, l, in));
      }
      return latched;
    };
    EXPECT_EQ(run(lowest, 3 * kMaxRejected), 0u);
    EXPECT_EQ(run(highest, 3 * kMaxRejected), 0u);
    EXPECT_EQ(run(below(lowest), kMaxRejected), 0u) << "within the run";
    EXPECT_EQ(run(below(lowest), kMaxRejected + 1), faults::kSensorImplausible);
    EXPECT_EQ(run(above(highest), kMaxRejected + 1), faults::kSensorImplausible);
  }
}

// kMaxStepsWithParameterAtBound samples on a bound pass, the next latches
// estimator_diverged; a sample off the bound starts the run again.
TYPED_TEST(SupervisorLimits, ParameterAtBoundRunLatchesOneSampleAfterItsLimitAndRestarts) {
  using T = TypeParam;
  const auto l = limits<T>();
  safety::SupervisorState s;
  auto in = still_bench<T>();
  int k = 0;
  auto step = [&](bool at_bound) {
    flicker(in, k++);
    in.parameters_at_bound = at_bound;
    return safety::evaluate(s, l, in);
  };
  for (int n = 0; n < safety::kMaxStepsWithParameterAtBound; ++n) ASSERT_EQ(step(true), 0u) << n;
  ASSERT_EQ(step(false), 0u);
  for (int n = 0; n < safety::kMaxStepsWithParameterAtBound; ++n) ASSERT_EQ(step(true), 0u) << "again " << n;
  EXPECT_EQ(step(true), faults::kEstimatorDiverged);
}

// A channel not fitted is skipped whole, read or not: above its limit, gate-
// rejected and frozen on one code for three rejected runs, it latches
// nothing and counts no run or rejection. (The head check reads usable_mask
// alone: the tank's other channel is held exactly at the limit, which is
// allowed, so that the head stays one float.)
TYPED_TEST(SupervisorLimits, ADisabledChannelIsNotJudgedWhetherOrNotItIsRead) {
  using T = TypeParam;
  const auto l = limits<T>();
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    SCOPED_TRACE(ch);
    for (const bool read : {false, true}) {
      SCOPED_TRACE(read ? "read" : "unread");
      safety::SupervisorState s;
      auto in = still_bench<T>();
      in.enabled_mask = static_cast<std::uint8_t>(layout::kAllChannelsMask & ~(1u << ch));
      if (!read) in.usable_mask = in.enabled_mask;
      in.rejected_mask = static_cast<std::uint8_t>(1u << ch);
      const T limit = is_balance(ch) ? l.max_balance_gauge_pa : l.max_tank_gauge_pa;
      set_tank_of(in, ch, limit);
      in.measured_gauge_pa[ch] = above(limit);
      for (int k = 0; k < 3 * kMaxRejected; ++k) {
        flicker(in, k);
        in.counts[ch] = 2000;
        ASSERT_EQ(safety::evaluate(s, l, in), 0u) << "sample " << k;
      }
      EXPECT_EQ(s.missing_run[ch], 0u);
      EXPECT_EQ(s.frozen_run[ch], 0u);
      EXPECT_EQ(s.rejected_run[ch], 0u);
      EXPECT_EQ(s.rejected_total[ch], 0u);
    }
  }
}

// The liquid balance's allowance: the tolerance plus 4σ of the mean, σ of
// the mean σ/√n while a window fills. Dyadic values (a 2⁻¹⁰ m³ ≈ 977 ml
// fill, 2⁻¹⁸ m³ ≈ 3.8 ml tolerance, 2⁻¹⁴ m³ ≈ 61 ml per sample) make every
// sum exact in float, so "exactly at" is exact.
constexpr double kFill = 0x1p-10, kTolerance = 0x1p-18, kSampleSigma = 0x1p-14, kPeriod = 1e-3;

template <typename T>
bool balance_out(safety::LiquidBalance<T>& balance, T total) {
  return balance.add(total, T(kSampleSigma), T(kFill), T(kTolerance), T(kPeriod));
}

TYPED_TEST(SupervisorLimits, LiquidBalanceFirstSampleIsInExactlyAtItsAllowanceEitherSideAndOutOneFloatBeyond) {
  using T = TypeParam;
  const T allowance = T(kTolerance + 4.0 * kSampleSigma);
  for (const T sign : {T(1), T(-1)}) {
    SCOPED_TRACE(sign);
    const T at = T(kFill) + sign * allowance;
    const T beyond = sign > 0 ? above(at) : below(at);
    safety::LiquidBalance<T> on_edge, off_edge;
    EXPECT_FALSE(balance_out(on_edge, at));
    EXPECT_TRUE(balance_out(off_edge, beyond));
  }
}

// Four equal samples: σ of the mean is σ/2, so the allowance is tolerance +
// 2σ; a total exactly there is in for the first four, out at the fifth.
TYPED_TEST(SupervisorLimits, LiquidBalanceAllowanceShrinksWithTheSigmaOfTheMean) {
  using T = TypeParam;
  const T allowance_of_four = T(kTolerance + 2.0 * kSampleSigma);
  for (const T sign : {T(1), T(-1)}) {
    SCOPED_TRACE(sign);
    const T at = T(kFill) + sign * allowance_of_four;
    safety::LiquidBalance<T> on_edge, off_edge;
    for (int n = 1; n <= 4; ++n) EXPECT_FALSE(balance_out(on_edge, at)) << "sample " << n;
    EXPECT_TRUE(balance_out(on_edge, at)) << "sample 5: σ/√5";
    const T beyond = sign > 0 ? above(at) : below(at);
    for (int n = 1; n <= 3; ++n) EXPECT_FALSE(balance_out(off_edge, beyond)) << "sample " << n;
    EXPECT_TRUE(balance_out(off_edge, beyond)) << "sample 4";
  }
}

// With the windows full the exponential mean's variance is σ²·w/(2 − w),
// the slow window's (w = 10⁻⁴) the tighter. No tolerance, so the allowance
// is 4σ of that mean alone; ±10⁻⁵ of it either way (w/(2 + w) would move it
// 5·10⁻⁵). Double only: a float total cannot resolve 10⁻⁵ of it.
TEST(SupervisorLimitsDouble, LiquidBalanceFullWindowAllowanceIsTheExponentialMeansSigma) {
  const double w = kPeriod / safety::LiquidBalance<double>::kWindowsS[1];
  const double allowance = 4.0 * kSampleSigma * std::sqrt(w / (2.0 - w));
  const int samples = 2 * int(std::lround(1.0 / w));
  for (const double sign : {1.0, -1.0}) {
    for (const double factor : {1.0 - 1e-5, 1.0 + 1e-5}) {
      SCOPED_TRACE(testing::Message() << sign << " " << factor);
      safety::LiquidBalance<double> balance;
      const double total = kFill + sign * factor * allowance;
      bool last = false;
      for (int n = 0; n < samples; ++n) {
        last = balance.add(total, kSampleSigma, kFill, 0.0, kPeriod);
        if (factor < 1.0) {
          ASSERT_FALSE(last) << "sample " << n + 1;
        }
      }
      EXPECT_EQ(last, factor > 1.0);
    }
  }
}

}  // namespace
}  // namespace hmcl
