// The supervisor's checks of what the bench's parts do rather than what
// they read: a transducer frozen on one code, and the gas balance of Tank 1
// and the LV cushion against the valves' commanded flows (docs/control.md
// §7), each limit on both sides. Their closed-loop figures (which stuck
// valve latches when) are the fault matrix, tests/sim/test_fault_matrix.cpp.
#include <gtest/gtest.h>

#include <utility>

#include "core_test_support.hpp"
#include "hmcl/safety/gas_balance.hpp"
#include "hmcl/safety/supervisor.hpp"

namespace hmcl {
namespace {

safety::SafetyLimits<double> limits(std::uint16_t max_frozen_steps) {
  safety::SafetyLimits<double> l = test::wide_safety_limits();
  l.max_frozen_steps = max_frozen_steps;
  return l;
}

safety::SupervisorInputs<double> still_bench() { return test::still_supervisor_inputs(); }

TEST(FrozenReading, OneCodeForMoreThanTheLimitIsMissingNotBefore) {
  const auto l = limits(20);
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    SCOPED_TRACE(ch);
    safety::SupervisorState s;
    auto in = still_bench();
    // Every other channel flickers; channel ch repeats its code.
    auto step = [&](int k) {
      for (int other = 0; other < layout::kPressureChannelCount; ++other) {
        if (other != ch) in.counts[other] = static_cast<std::uint16_t>(1000 + (k & 1));
      }
      return safety::evaluate(s, l, in);
    };
    // The first sample has nothing to repeat; then 20 repeats are allowed.
    for (int k = 0; k <= 20; ++k) ASSERT_EQ(step(k), 0u) << k;
    EXPECT_EQ(step(21), safety::faults::kSensorMissing) << "the 21st repeat";
    EXPECT_TRUE(safety::channel_missing(s, l, ch));
  }
}

TEST(FrozenReading, AFlickeringCodeOrAnUnusableChannelOrALimitOfZeroNeverLatches) {
  safety::SupervisorState flickering;
  auto in = still_bench();
  const auto still = in.counts;
  for (int k = 0; k < 1000; ++k) {
    // Every channel repeats its code twice in three samples, for good.
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
      in.counts[ch] = static_cast<std::uint16_t>(still[ch] + (k % 3 == 0));
    }
    ASSERT_EQ(safety::evaluate(flickering, limits(20), in), 0u) << k;
  }
  safety::SupervisorState off;
  in = still_bench();
  for (int k = 0; k < 1000; ++k) ASSERT_EQ(safety::evaluate(off, limits(0), in), 0u) << "0: not checked";
  EXPECT_FALSE(safety::channel_missing(off, limits(0), 0));
  // A channel that is not fitted is not judged, whatever its code does.
  safety::SupervisorState unfitted;
  in.enabled_mask = 0x7F & ~0x04;
  for (int k = 0; k < 1000; ++k) {
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
      if (ch != 2) in.counts[ch] = static_cast<std::uint16_t>(still[ch] + (k & 1));
    }
    ASSERT_EQ(safety::evaluate(unfitted, limits(20), in), 0u) << k;
  }
}

// Tank 1 fed through g1 alone; the LV cushion still (no valve open), so only
// Tank 1's balance can move. `delivered` is the fraction of g1's commanded
// flow that reaches the tank's measured pressure.
struct TankOneFeed {
  model::BenchParameters<double> bench = test::test_bench();
  model::GasConductances<double> applied = model::GasConductances<double>::Zero();
  model::BenchPressures<double> absolute;
  std::array<double, layout::kPressureChannelCount> sigma_pa{};
  model::BenchState<double> estimate = model::BenchState<double>::Zero();
  static constexpr double kPeriodS = 1e-3;

  TankOneFeed() {
    absolute.setConstant(bench.atmospheric_pressure_pa + units::mmhg_to_pa(100.0));
    estimate[model::kLvLiquidVolume] = 120e-6;
    applied[model::kSupplyValve] = 2e-9;  // small: the pressure barely moves in a window
  }

  // Windows of samples; true when any window ended out of balance.
  bool run(double delivered, int windows, safety::GasBalance<double>& balance) {
    bool out = false;
    for (int k = 0; k < windows * safety::GasBalance<double>::kWindowPeriods + 1; ++k) {
      out = balance.add(bench, absolute, sigma_pa, estimate, applied, kPeriodS) || out;
      const double p1 = absolute[model::kBalancePressure];
      const double flow = applied[model::kSupplyValve] * (bench.compressor_pressure_pa - p1);
      absolute[model::kBalancePressure] = p1 + delivered * flow * kPeriodS * bench.rt() / bench.balance_tank_volume_m3;
    }
    return out;
  }
};

TEST(GasBalance, ATankThatFollowsItsValvesIsInBalance) {
  TankOneFeed feed;
  safety::GasBalance<double> balance;
  EXPECT_FALSE(feed.run(1.0, 10, balance));
  EXPECT_EQ(balance.out_mask, 0u);
}

TEST(GasBalance, OutOnlyBeyondHalfTheCommandedFlow) {
  // The residual is (1 − delivered) of the commanded flow; the allowance
  // half of it (no noise here): out beyond a shortfall or an excess of 0.5.
  for (const auto& [delivered, out] : {std::pair{0.51, false}, std::pair{0.49, true}, std::pair{1.49, false},
                                       std::pair{1.51, true}, std::pair{0.0, true}}) {
    SCOPED_TRACE(delivered);
    TankOneFeed feed;
    safety::GasBalance<double> balance;
    EXPECT_EQ(feed.run(delivered, 1, balance), out);
    EXPECT_EQ(balance.out_mask, out ? 0b01u : 0u) << "Tank 1 only";
  }
}

TEST(GasBalance, AllowsTheReadingsNoiseAndJudgesOnlyAtTheWindowsEnd) {
  // A shut, still tank whose last reading is off by 6√2σ (just in) or more
  // (just out): the noise term alone decides.
  for (const auto& [sigmas, out] : {std::pair{8.48, false}, std::pair{8.49, true}}) {
    TankOneFeed feed;
    feed.applied.setZero();
    feed.sigma_pa.fill(10.0);
    safety::GasBalance<double> balance;
    const int w = safety::GasBalance<double>::kWindowPeriods;
    for (int k = 0; k < w; ++k) {
      ASSERT_FALSE(balance.add(feed.bench, feed.absolute, feed.sigma_pa, feed.estimate, feed.applied, 1e-3)) << k;
    }
    feed.absolute[model::kBalancePressure] += sigmas * 10.0;
    EXPECT_EQ(balance.add(feed.bench, feed.absolute, feed.sigma_pa, feed.estimate, feed.applied, 1e-3), out)
        << sigmas << " σ at the window's end";
  }
}

TEST(GasBalance, AShutValveThatPassesGasPutsTheLvCushionOut) {
  // g3 commanded shut, the LV cushion venting anyway (a leak, a valve stuck
  // open): the LV space is out, Tank 1 is not.
  TankOneFeed feed;
  feed.applied.setZero();
  safety::GasBalance<double> balance;
  bool out = false;
  for (int k = 0; k <= safety::GasBalance<double>::kWindowPeriods; ++k) {
    out = balance.add(feed.bench, feed.absolute, feed.sigma_pa, feed.estimate, feed.applied, 1e-3) || out;
    feed.absolute[model::kLvGasPressure] -= 1.0;  // 1 Pa per period, no valve open
  }
  EXPECT_TRUE(out);
  EXPECT_EQ(balance.out_mask, 0b10u);
}

TEST(GasBalance, ItsVerdictLatchesAsGasImbalanceAndNamesTheSpace) {
  safety::SupervisorState s;
  auto in = still_bench();
  in.gas_imbalance_mask = 0b10;
  EXPECT_EQ(safety::evaluate(s, limits(20), in), safety::faults::kGasImbalance);
  EXPECT_EQ(s.gas_imbalance_mask, 0b10u);
  EXPECT_STREQ(safety::faults::name(8), "gas_imbalance");
}

}  // namespace
}  // namespace hmcl
