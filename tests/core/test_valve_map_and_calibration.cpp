// Counts ↔ pressure and conductance ↔ current ↔ code, the two maps at the
// edges of the control step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/io/valve_map.hpp"
#include "hmcl/units.hpp"

namespace {

using namespace hmcl;

// The shipped valve characteristic (sim_host/scenarios/defaults.json).
template <typename T>
io::ValveCharacteristic<T> shipped_characteristic() {
  io::ValveCharacteristic<T> m;
  m.current_points = 10;
  m.pressure_points = 4;
  const double currents[10] = {0.0, 45.0, 54.0, 66.0, 82.0, 99.0, 115.0, 132.0, 148.0, 165.0};
  const double drops[4] = {0.0, 200.0, 400.0, 800.0};
  const double fraction[4][10] = {{0.0, 0.0, 0.05, 0.17, 0.34, 0.51, 0.67, 0.81, 0.92, 1.0},
                                  {0.0, 0.0, 0.048, 0.165, 0.33, 0.495, 0.65, 0.785, 0.89, 0.97},
                                  {0.0, 0.0, 0.046, 0.158, 0.316, 0.474, 0.623, 0.753, 0.856, 0.93},
                                  {0.0, 0.0, 0.042, 0.145, 0.289, 0.434, 0.57, 0.689, 0.782, 0.85}};
  for (int i = 0; i < 10; ++i) m.current_ma[i] = T(currents[i]);
  for (int p = 0; p < 4; ++p) {
    m.pressure_diff_pa[p] = T(units::mmhg_to_pa(drops[p]));
    for (int i = 0; i < 10; ++i) m.fraction[p][i] = T(fraction[p][i]);
  }
  return m;
}

TEST(SensorCalibration, CountsToPascalsAndBackIsExactForEveryCode) {
  const auto cal = io::SensorCalibration<float>::uniform(0.0f, float(units::mmhg_to_pa(300.0)), 4095);
  for (int ch = 0; ch < 7; ++ch) {
    for (int code = 0; code <= 4095; ++code) {
      const float pa = cal.gauge_pa(ch, std::uint16_t(code));
      EXPECT_EQ(cal.counts(ch, pa), code) << "channel " << ch;
    }
  }
  EXPECT_NEAR(cal.gauge_pa(0, 4095), units::mmhg_to_pa(300.0), 1e-2);
  EXPECT_EQ(cal.counts(0, -1000.0f), 0);
  EXPECT_EQ(cal.counts(0, 1e9f), 4095);
}

TEST(SensorCalibration, ARailedOrMissingChannelIsNotUsable) {
  // Code 0 is 20 mmHg below atmospheric: no tank of the bench reads that.
  const auto cal = io::SensorCalibration<float>::uniform(float(units::mmhg_to_pa(-20.0)), 40000.0f, 4095);
  io::SensorSample s;
  s.valid_mask = layout::kAllChannelsMask & ~(1u << 3);
  s.counts = {1000, 0, 4095, 1000, 1000, 1, 4094};
  EXPECT_TRUE(cal.usable(0, s));
  EXPECT_FALSE(cal.usable(1, s)) << "bottom rail, below atmospheric";
  EXPECT_FALSE(cal.usable(2, s)) << "top rail";
  EXPECT_FALSE(cal.usable(3, s)) << "not converted";
  EXPECT_TRUE(cal.usable(5, s));
  EXPECT_TRUE(cal.usable(6, s));
  auto no_lv_gas = cal;
  no_lv_gas.enabled_mask = layout::kAllChannelsMask & ~(1u << 0);
  EXPECT_FALSE(no_lv_gas.usable(0, s)) << "not fitted on this bench";
}

// A gauge sensor whose code 0 is atmospheric reads 0 from a vented tank: a
// measurement, not a missing sensor. Code 0 of a range that starts above
// atmospheric only says "at most this": not a measurement.
TEST(SensorCalibration, TheBottomRailIsAMeasurementWhereItIsAtmospheric) {
  io::SensorSample s;
  s.valid_mask = layout::kAllChannelsMask;
  s.counts = {0, 0, 0, 0, 0, 0, 0};
  const auto gauge = io::SensorCalibration<float>::uniform(0.0f, float(units::mmhg_to_pa(300.0)), 4095);
  const auto above = io::SensorCalibration<float>::uniform(float(units::mmhg_to_pa(10.0)),
                                                           float(units::mmhg_to_pa(300.0)), 4095);
  for (int ch = 0; ch < 7; ++ch) {
    EXPECT_TRUE(gauge.usable(ch, s)) << ch;
    EXPECT_EQ(gauge.gauge_pa(ch, 0), 0.0f);
    EXPECT_FALSE(above.usable(ch, s)) << ch;
  }
}

// Requested conductance → current → 12-bit code → conductance, within 1 %,
// from 5 % to 100 % of what the valve passes at that pressure drop.
TEST(ValveMap, ConductanceThroughCurrentAndCodeRoundTripsWithinOnePercent) {
  const auto map = shipped_characteristic<float>();
  // The seven valves' full conductances of the shipped scenarios (g1…g7).
  const float g_max[7] = {3e-8f, 2e-7f, 6e-7f, 1e-7f, 1e-7f, 1e-7f, 1e-7f};
  for (float full : g_max) {
    const io::ValveDrive<float> drive{full, 165.0f, 4095};
    auto conductance_of_code = [&](int code, float drop) {
      return io::conductance_for_current(map, drive, io::current_for_code(drive, std::uint16_t(code)), drop);
    };
    for (double drop_mmhg : {0.0, 5.0, 50.0, 150.0, 300.0, 600.0, 900.0}) {
      const float drop = float(units::mmhg_to_pa(drop_mmhg));
      const float most = io::conductance_for_current(map, drive, 165.0f, drop);
      for (int permille = 1; permille <= 1000; ++permille) {
        const float wanted = most * float(permille) / 1000.0f;
        const float current = io::current_for_conductance(map, drive, wanted, drop);
        const int code = io::code_for_current(drive, current);
        const float got = conductance_of_code(code, drop);
        // Just above the cracking current one 12-bit code (0.04 mA) moves the
        // conductance by ≈ 0.02 % of full: below ≈ 1.2 % of full that is more
        // than 1 % of the request, and the code nearest the request is the best
        // there is — there the error is checked against half a code's step.
        const float code_step = std::max(std::abs(conductance_of_code(std::min(code + 1, 4095), drop) - got),
                                         std::abs(got - conductance_of_code(std::max(code - 1, 0), drop)));
        if (permille >= 12) {
          EXPECT_NEAR(got, wanted, 0.01f * wanted) << full << " full, " << drop_mmhg << " mmHg, " << permille << " ‰";
        } else {
          EXPECT_LE(std::abs(got - wanted), 0.5f * code_step * 1.0001f)
              << full << " full, " << drop_mmhg << " mmHg, " << permille << " ‰";
        }
      }
    }
  }
}

TEST(ValveMap, ClosedBelowCrackingSaturatesAboveAndIsMonotone) {
  const auto map = shipped_characteristic<double>();
  const io::ValveDrive<double> drive{2e-7, 165.0, 4095};
  EXPECT_EQ(io::current_for_conductance(map, drive, 0.0, 1e4), 0.0);
  EXPECT_EQ(io::current_for_conductance(map, drive, -1e-9, 1e4), 0.0);
  EXPECT_EQ(io::conductance_for_current(map, drive, 40.0, 1e4), 0.0) << "below the cracking current";
  EXPECT_EQ(io::current_for_conductance(map, drive, 1.0, 1e4), 165.0) << "more than the valve passes";
  double previous = -1;
  for (int code = 0; code <= 4095; ++code) {
    const double g = io::conductance_for_current(map, drive, io::current_for_code(drive, std::uint16_t(code)), 1e4);
    EXPECT_GE(g, previous);
    previous = g;
  }
  // The pressure drop only lowers the conductance (choking onset), never raises it.
  EXPECT_LT(io::conductance_for_current(map, drive, 165.0, units::mmhg_to_pa(800.0)),
            io::conductance_for_current(map, drive, 165.0, 0.0));
  EXPECT_EQ(io::code_for_current(drive, 165.0), 4095);
  EXPECT_EQ(io::code_for_current(drive, -3.0), 0);
}

}  // namespace
