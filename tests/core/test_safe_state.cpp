// The safe state's ordered venting (safety::held_vents, docs/control.md §7):
// a vent is held shut while a tank that can push liquid into its tank reads
// a bottom pressure above its tank's less the margin, through a heart valve
// (it vents only once the margin above its source), or above its tank's
// plus the margin, across R_sys (both ways).
#include <gtest/gtest.h>

#include <cstdint>

#include "core_test_support.hpp"

namespace {

using namespace hmcl;
using model::kAoPressure;
using model::kLaPressure;
using model::kLvPressure;

constexpr std::uint8_t bit(int valve) { return static_cast<std::uint8_t>(1u << valve); }
constexpr std::uint8_t kAllVents = bit(model::kLvVentValve) | bit(model::kLaVentValve) | bit(model::kAoVentValve);
constexpr double kMargin = safety::kVentHoldMarginPa;
constexpr float kLimit = 37330.0f;  // where a hold is released: Tank 1's limit, 280 mmHg (safety.max_balance_gauge_pa)
constexpr double kBase = 2666.4;  // 20 mmHg on every channel
// Far above the float rounding at these pressures (≈ 0.0005 Pa), far below the margin.
constexpr double kStep = 1.0;

// Every liquid path into a tank: the vent of the tank it fills, the bottom
// channel of the tank it comes from, the bottom and gas channels of the one it fills.
struct LiquidPathIntoAVentedTank {
  int vent, source, tank, gas;
  bool one_way;  // through a heart valve
};
constexpr LiquidPathIntoAVentedTank kPaths[] = {
    {model::kLvVentValve, kLaPressure, kLvPressure, model::kLvGasPressure, true},   // LA → LV (mitral)
    {model::kAoVentValve, kLvPressure, kAoPressure, model::kAoGasPressure, true},   // LV → AO (aortic)
    {model::kAoVentValve, kLaPressure, kAoPressure, model::kAoGasPressure, false},  // LA → AO (R_sys)
    {model::kLaVentValve, kAoPressure, kLaPressure, model::kLaGasPressure, false},  // AO → LA (R_sys)
};

model::BenchPressures<float> level_bench() {
  model::BenchPressures<float> p;
  p.fill(float(kBase));
  return p;
}

// A bench where nothing can push liquid into the path's tank but the path's
// own source: every other bottom far below the tank's.
model::BenchPressures<float> only_this_source(const LiquidPathIntoAVentedTank& c) {
  auto p = level_bench();
  for (int bottom : {int(kLvPressure), int(kAoPressure), int(kLaPressure)}) {
    if (bottom != c.tank && bottom != c.source) p[bottom] = float(kBase - 100 * kMargin);
  }
  return p;
}

// Each liquid path into a vented tank: the vent is held with the source
// just above the margin and open just below it.
TEST(SafeState, EachVentIsHeldJustAboveItsThresholdAndOpenJustBelowIt) {
  EXPECT_EQ(safety::held_vents(level_bench(), layout::kAllChannelsMask, kLimit),
            bit(model::kLvVentValve) | bit(model::kAoVentValve))
      << "level bottoms: the tanks behind a heart valve wait to be the margin above their source";
  for (const LiquidPathIntoAVentedTank& c : kPaths) {
    SCOPED_TRACE(testing::Message() << "vent " << c.vent << ", source channel " << c.source);
    // Held while the source is above the tank's bottom + this.
    const double threshold = c.one_way ? -kMargin : kMargin;
    auto p = only_this_source(c);
    p[c.source] = float(kBase + threshold + kStep);
    EXPECT_TRUE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
    p[c.source] = float(kBase + threshold - kStep);
    EXPECT_FALSE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
    // The same with the vented tank moved instead of the source.
    p = only_this_source(c);
    p[c.tank] = float(kBase - threshold - kStep);
    EXPECT_TRUE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
    p[c.tank] = float(kBase - threshold + kStep);
    EXPECT_FALSE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
  }
}

// The heart valves pass liquid one way only: a tank above another across
// one of them, backwards, is no reason to hold.
TEST(SafeState, NoVentIsHeldAgainstAHeartValvesDirection) {
  auto p = level_bench();
  p[kLvPressure] = float(kBase + 100 * kMargin);  // LV far above LA: the mitral valve is shut
  EXPECT_FALSE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(model::kLaVentValve));
  p = level_bench();
  p[kLaPressure] = float(kBase - 100 * kMargin);  // (the LA far below the LV: it holds nothing)
  p[kAoPressure] = float(kBase + 100 * kMargin);  // AO far above LV: the aortic valve is shut
  EXPECT_FALSE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(model::kLvVentValve));
}

// The bottom channels judge; a gas channel only says whether its cushion is
// above atmospheric, and P1 is none of the rule's business. Only vents are held.
TEST(SafeState, OnlyTheBottomPressuresJudgeAndOnlyVentsAreHeld) {
  auto p = level_bench();
  for (int ch : {int(model::kBalancePressure), int(model::kLvGasPressure), int(model::kAoGasPressure),
                 int(model::kLaGasPressure)}) {
    p[ch] = float(kBase + 100 * kMargin);
  }
  EXPECT_EQ(safety::held_vents(p, layout::kAllChannelsMask, kLimit),
            safety::held_vents(level_bench(), layout::kAllChannelsMask, kLimit));
  test::Random rng(7);
  for (int trial = 0; trial < 1000; ++trial) {
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) p[ch] = float(rng.uniform(-2000.0, 35000.0));
    EXPECT_EQ(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & ~kAllVents, 0);
  }
}

// A cushion at or below atmospheric is vented whatever is above its tank:
// its vent then lets air in, which raises the tank's pressure.
TEST(SafeState, AVentIsHeldOnlyWhileItsCushionIsAboveAtmospheric) {
  for (const LiquidPathIntoAVentedTank& c : kPaths) {
    SCOPED_TRACE(testing::Message() << "vent " << c.vent << ", source channel " << c.source);
    auto p = only_this_source(c);
    p[c.source] = float(kBase + 100 * kMargin);
    p[c.gas] = float(kStep);
    EXPECT_TRUE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
    p[c.gas] = 0.0f;
    EXPECT_FALSE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
    p[c.gas] = float(-kStep);
    EXPECT_FALSE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
  }
}

// A tank at Tank 1's limit, on its gas or its bottom, is vented whatever is
// above it: past it only a stuck inlet can be feeding its cushion.
TEST(SafeState, AVentIsHeldOnlyWhileItsTankIsBelowTheReleasePressure) {
  for (const LiquidPathIntoAVentedTank& c : kPaths) {
    SCOPED_TRACE(testing::Message() << "vent " << c.vent << ", source channel " << c.source);
    auto p = only_this_source(c);
    p[c.source] = 2.0f * kLimit;
    p[c.gas] = kLimit - float(kStep);
    EXPECT_TRUE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
    p[c.gas] = kLimit;
    EXPECT_FALSE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
    p[c.gas] = kLimit - float(kStep);
    p[c.tank] = kLimit;
    EXPECT_FALSE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent)) << "the bottom at the limit";
  }
}

// A channel this step cannot use gives no reason to hold: the vent opens
// as in the fixed safe state.
TEST(SafeState, AnUnusableChannelOfEitherTankFallsBackToVenting) {
  for (const LiquidPathIntoAVentedTank& c : kPaths) {
    SCOPED_TRACE(testing::Message() << "vent " << c.vent << ", source channel " << c.source);
    auto p = only_this_source(c);
    p[c.source] = float(kBase + 100 * kMargin);
    // The other paths into the same tank are far below, so only this one can hold.
    ASSERT_TRUE(safety::held_vents(p, layout::kAllChannelsMask, kLimit) & bit(c.vent));
    for (int unusable : {c.source, c.tank, c.gas}) {
      const auto mask = static_cast<std::uint8_t>(layout::kAllChannelsMask & ~(1u << unusable));
      EXPECT_FALSE(safety::held_vents(p, mask, kLimit) & bit(c.vent)) << "channel " << unusable << " unusable";
    }
    EXPECT_EQ(safety::held_vents(p, 0, kLimit), 0u) << "no channel usable";
  }
}

// All three vents held needs the AO above the LA by more than the margin
// (the LA's vent held by it, the AO's by the LV, the LV's by the LA): then
// liquid runs from the AO into the LA through R_sys until they are within the
// margin and the LA vents, so the bench is never sealed for good. On every
// grid point of the three bottom pressures (steps of half the margin, so
// differences fall on the margin and half a margin either side of it) and
// with any channels unusable.
TEST(SafeState, AllThreeVentsAreHeldOnlyWhileTheAoDrainsIntoTheLa) {
  constexpr int kPoints = 25;
  int some_held = 0, all_held = 0;
  auto p = level_bench();
  for (int lv = 0; lv < kPoints; ++lv) {
    for (int ao = 0; ao < kPoints; ++ao) {
      for (int la = 0; la < kPoints; ++la) {
        p[kLvPressure] = float(lv * kMargin / 2);
        p[kAoPressure] = float(ao * kMargin / 2);
        p[kLaPressure] = float(la * kMargin / 2);
        for (std::uint8_t mask = 0; mask <= layout::kAllChannelsMask; ++mask) {
          const std::uint8_t held = safety::held_vents(p, mask, kLimit);
          some_held += held != 0;
          if (held != kAllVents) continue;
          ++all_held;
          ASSERT_GT(p[kAoPressure], p[kLaPressure] + float(kMargin)) << lv << " " << ao << " " << la;
        }
      }
    }
  }
  EXPECT_GT(some_held, 0);
  EXPECT_GT(all_held, 0) << "the grid reaches the case";
}

}  // namespace
