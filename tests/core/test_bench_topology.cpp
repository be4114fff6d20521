// The topology tables (model/bench_topology.hpp) against the bench of
// Figure 1, and the Jacobian pattern derived from them against the dense
// Jacobian, numerically.
#include <gtest/gtest.h>

#include "core_test_support.hpp"
#include "hmcl/model/bench_model.hpp"

namespace {

using namespace hmcl::model;

TEST(BenchTopology, ValveRolesAreFigure1s) {
  EXPECT_EQ(valve_role(kSupplyValve), ValveRole::supply);
  for (int v : {kLvInletValve, kLaInletValve, kAoInletValve}) EXPECT_EQ(valve_role(v), ValveRole::inlet) << v;
  for (int v : {kLvVentValve, kLaVentValve, kAoVentValve}) EXPECT_TRUE(is_vent(v)) << v;
  EXPECT_EQ(kGasValveLinks[kLaInletValve].to, GasNode::la_cushion);
  EXPECT_EQ(kGasValveLinks[kAoInletValve].to, GasNode::ao_cushion);
}

// What the safe state's ordered venting reads (safety::held_vents): the
// paths LA → LV (mitral) and LV → AO (aortic) one way, AO ↔ LA (R_sys) both.
TEST(BenchTopology, EachTankTakesLiquidFromTheTanksItsPathsJoinItTo) {
  EXPECT_EQ(kLiquidSources[kLvTank], 1u << kLaTank);
  EXPECT_EQ(kLiquidSources[kAoTank], (1u << kLvTank) | (1u << kLaTank));
  EXPECT_EQ(kLiquidSources[kLaTank], 1u << kAoTank);
  EXPECT_EQ(vented_tank(kLvVentValve), kLvTank);
  EXPECT_EQ(vented_tank(kAoVentValve), kAoTank);
  EXPECT_EQ(vented_tank(kLaVentValve), kLaTank);
}

TEST(BenchTopology, TankOneFeedsEveryInletAsCorrectedEq12Says) {
  ASSERT_EQ(kBalanceTankDraw.count, 3);
  EXPECT_EQ(kBalanceTankDraw.valves[0], kLvInletValve);
  EXPECT_EQ(kBalanceTankDraw.valves[1], kLaInletValve);
  EXPECT_EQ(kBalanceTankDraw.valves[2], kAoInletValve);
  EXPECT_EQ(kValvesAtNode[static_cast<int>(GasNode::balance_tank)].count, 4) << "g1 in; g2, g4, g5 out";
}

TEST(BenchTopology, EveryStateAndChannelBelongsToExactlyOneNodeOrTank) {
  std::array<int, kStateSize> states{};
  std::array<int, kPressureChannelCount> channels{};
  ++states[kBalanceGasMass];
  ++channels[kBalancePressure];
  for (const LiquidTank& tank : kLiquidTanks) {
    ++states[tank.gas_mass];
    ++states[tank.liquid_volume];
    ++channels[tank.gas_pressure];
    ++channels[tank.bottom_pressure];
  }
  for (int i = 0; i < kStateSize; ++i) EXPECT_EQ(states[i], 1) << "state " << i;
  for (int i = 0; i < kPressureChannelCount; ++i) EXPECT_EQ(channels[i], 1) << "channel " << i;
}

// Outside the pattern ∂f/∂x is exactly zero at every state; inside, each
// entry is non-zero somewhere (no entry of the pattern is dead weight).
TEST(BenchTopology, JacobianPatternIsTheDenseJacobiansSupport) {
  const auto bench = hmcl::test::test_bench();
  hmcl::test::Random rng(20261216);
  std::array<std::array<bool, kStateSize>, kStateSize> seen{};
  for (int trial = 0; trial < 400; ++trial) {
    const auto x = hmcl::test::state_from(bench, rng.uniform(0, 300), rng.uniform(-50, 250), rng.uniform(20, 250),
                                          rng.uniform(-50, 250), rng.uniform(50, 900), rng.uniform(-50, 250),
                                          rng.uniform(50, 2000));
    GasConductances<double> g;
    for (int v = 0; v < kGasValveCount; ++v) g[v] = rng.uniform(0.0, 3.0e-7);
    const HeartValveOpening<double> theta{double(trial % 2), double((trial / 2) % 2)};
    const auto dense = bench_state_jacobian(bench, x, g, theta);
    const auto sparse = sparse_state_jacobian(bench, x, g, theta);
    for (int r = 0; r < kStateSize; ++r) {
      for (int c = 0; c < kStateSize; ++c) {
        if (kStateJacobianPattern[r].has[c]) {
          seen[r][c] = seen[r][c] || dense(r, c) != 0.0;
        } else {
          EXPECT_EQ(dense(r, c), 0.0) << r << "," << c;
          EXPECT_EQ(sparse(r, c), 0.0) << r << "," << c;
        }
      }
    }
  }
  int non_zeros = 0;
  for (int r = 0; r < kStateSize; ++r) {
    for (int c = 0; c < kStateSize; ++c) {
      if (!kStateJacobianPattern[r].has[c]) continue;
      ++non_zeros;
      EXPECT_TRUE(seen[r][c]) << r << "," << c << " is in the pattern but never non-zero";
    }
  }
  EXPECT_EQ(non_zeros, 34);
}

}  // namespace
