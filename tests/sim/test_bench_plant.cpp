// The SUNDIALS plant: equilibria, conservation of liquid, gas mass balance,
// convergence of the discrete Euler model to it, and its tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "hmcl/model/discrete_model.hpp"
#include "hmcl/sim/plant/bench_plant.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/units.hpp"

namespace {

using namespace hmcl;
using model::BenchPressures;
using model::BenchState;
using model::GasConductances;
using units::mmhg_to_pa;

sim::Scenario pv(std::vector<std::string> overrides = {}) {
  sim::ScenarioRequest request;
  request.name = "pv";
  request.overrides = std::move(overrides);
  return sim::load_scenario(request);
}

// A state whose three bottom pressures are all `bottom_gauge_mmhg`.
BenchState<double> equilibrium_state(const model::BenchParameters<double>& b, double bottom_gauge_mmhg) {
  const double bottom = b.atmospheric_pressure_pa + mmhg_to_pa(bottom_gauge_mmhg);
  BenchState<double> x;
  x[model::kBalanceGasMass] = (b.atmospheric_pressure_pa + mmhg_to_pa(160.0)) * b.balance_tank_volume_m3 / b.rt();
  auto tank = [&](const model::LiquidTankGeometry<double>& t, int m, int v, double liquid_ml) {
    x[v] = units::ml_to_m3(liquid_ml);
    x[m] = model::cushion_gas_mass(b, t, bottom - b.head_per_volume(t) * x[v], x[v]);
  };
  tank(b.lv, model::kLvGasMass, model::kLvLiquidVolume, 100.0);
  tank(b.ao, model::kAoGasMass, model::kAoLiquidVolume, 300.0);
  tank(b.la, model::kLaGasMass, model::kLaLiquidVolume, 500.0);
  return x;
}

// A periodic open-loop valve schedule that makes the bench beat (60 bpm):
// pressurise the LV for 0.35 s, vent it for the rest; g1 holds P1 near
// 160 mmHg by a proportional law on the true P1, so the bench stays in its
// physical range (no cushion collapses) for as long as it runs.
GasConductances<double> beating_schedule(double t, const BenchPressures<double>& p) {
  GasConductances<double> g = GasConductances<double>::Zero();
  const double phase = std::fmod(t, 1.0);
  const double p1_error = 101325.0 + mmhg_to_pa(160.0) - p[model::kBalancePressure];
  g[model::kSupplyValve] = std::clamp(3e-8 * p1_error / mmhg_to_pa(20.0), 0.0, 3e-8);
  if (phase < 0.35) {
    g[model::kLvInletValve] = 1.0e-7;
  } else {
    g[model::kLvVentValve] = 3.0e-7;
  }
  return g;
}

TEST(BenchPlant, AtEquilibriumWithValvesClosedEveryPressureStaysConstant) {
  const auto s = pv();
  const auto x0 = equilibrium_state(s.bench, 30.0);
  sim::BenchPlant plant(s.bench, s.plant, x0);
  const BenchPressures<double> p0 = plant.pressures();
  const GasConductances<double> closed = GasConductances<double>::Zero();
  for (int k = 0; k < 60000; ++k) plant.advance(closed, 1e-3);
  const BenchPressures<double> p = plant.pressures();
  for (int i = 0; i < layout::kPressureChannelCount; ++i) {
    EXPECT_NEAR(p[i], p0[i], 1e-6) << "channel " << i;  // Pa, after 60 s
  }
}

TEST(BenchPlant, FromNonEquilibriumTheTanksSettleToEqualBottomPressures) {
  const auto s = pv();
  // LV low, AO high, LA in between: liquid must go round AO → LA → LV → AO.
  BenchState<double> x = equilibrium_state(s.bench, 30.0);
  x[model::kAoGasMass] *= 1.15;
  x[model::kLvGasMass] *= 0.97;
  sim::BenchPlant plant(s.bench, s.plant, x);
  const GasConductances<double> closed = GasConductances<double>::Zero();
  for (int k = 0; k < 60000; ++k) plant.advance(closed, 1e-3);
  const auto p = plant.pressures();
  const auto y = plant.state();
  EXPECT_NEAR(p[model::kLvPressure], p[model::kAoPressure], mmhg_to_pa(0.01));
  EXPECT_NEAR(p[model::kLaPressure], p[model::kAoPressure], mmhg_to_pa(0.01));
  for (int m : {model::kBalanceGasMass, model::kLvGasMass, model::kAoGasMass, model::kLaGasMass}) {
    EXPECT_EQ(y[m], x[m]) << "gas mass " << m << " changed with every valve closed";
  }
  EXPECT_NEAR(model::total_liquid_volume(y), model::total_liquid_volume(x), 1e-12 * model::total_liquid_volume(x));
  // Liquid did move.
  EXPECT_GT(std::abs(y[model::kAoLiquidVolume] - x[model::kAoLiquidVolume]), units::ml_to_m3(1.0));
}

TEST(BenchPlant, TotalLiquidIsConservedOverSixtySecondsOfBeating) {
  const auto s = pv();
  sim::BenchPlant plant(s.bench, s.plant, s.initial_state());
  const double total0 = model::total_liquid_volume(s.initial_state());
  double worst = 0.0, swing = 0.0;
  const double v0 = s.initial_state()[model::kLvLiquidVolume];
  for (int k = 0; k < 60000; ++k) {
    plant.advance(beating_schedule(k * 1e-3, plant.pressures()), 1e-3);
    const auto x = plant.state();
    worst = std::max(worst, std::abs(model::total_liquid_volume(x) - total0));
    swing = std::max(swing, std::abs(x[model::kLvLiquidVolume] - v0));
  }
  EXPECT_GT(swing, units::ml_to_m3(20.0)) << "the bench did not beat";
  EXPECT_LE(worst / total0, 1e-9);
}

void each_gas_mass_changes_by_its_integrated_inflow_minus_outflow(sim::PlantIntegrator integrator) {
  auto s = pv();
  s.plant.integrator = integrator;
  s.plant.track_flow_integrals = true;
  // Tight enough that the integrator's error sits below the quadrature's.
  s.plant.relative_tolerance = 1e-9;
  sim::BenchPlant plant(s.bench, s.plant, s.initial_state());
  const BenchState<double> x0 = s.initial_state();
  // An independent account of each valve's gas: mass flow g·(upstream −
  // downstream pressure) (paper eq. 2, 8, 14, 31) from the plant's pressures, summed by
  // the trapezoid rule on a 0.1 ms grid, written here and not taken from the
  // model's flow code. Upstream and downstream of each valve, in the paper's
  // Figure 1: compressor → Tank 1 → the LV/LA/AO cushions → atmosphere.
  const double compressor_pa = s.bench.compressor_pressure_pa;
  const double atmosphere_pa = s.bench.atmospheric_pressure_pa;
  auto valve_drops = [&](const model::BenchPressures<double>& p) {
    GasConductances<double> drop;
    drop << compressor_pa - p[model::kBalancePressure],                         // g1
        p[model::kBalancePressure] - p[model::kLvGasPressure],                  // g2
        p[model::kLvGasPressure] - atmosphere_pa,                               // g3
        p[model::kBalancePressure] - p[model::kLaGasPressure],                  // g4
        p[model::kBalancePressure] - p[model::kAoGasPressure],                  // g5
        p[model::kLaGasPressure] - atmosphere_pa,                               // g6
        p[model::kAoGasPressure] - atmosphere_pa;                               // g7
    return drop;
  };
  GasConductances<double> quadrature_kg = GasConductances<double>::Zero();
  constexpr double kSubstep = 1e-4;
  for (int k = 0; k < 6000; ++k) {
    GasConductances<double> g = beating_schedule(k * 1e-3, plant.pressures());
    // Let every valve move gas, the cushions' ones too.
    g[model::kLaInletValve] = 2e-9 * (1 + std::sin(k * 1e-3));
    g[model::kAoInletValve] = 3e-9 * (1 + std::cos(k * 2e-3));
    g[model::kLaVentValve] = 2e-9;
    g[model::kAoVentValve] = 4e-9;
    for (int j = 0; j < 10; ++j) {
      const GasConductances<double> drop_before = valve_drops(plant.pressures());
      plant.advance(g, kSubstep);
      const GasConductances<double> drop_after = valve_drops(plant.pressures());
      quadrature_kg += 0.5 * kSubstep * g.cwiseProduct(drop_before + drop_after);
    }
  }
  const auto x = plant.state();
  const auto in = plant.flow_integrals();
  const auto& q = in.gas_kg;
  // The plant's integrals are the ones the balances below use; they must be
  // the flows of eq. 2, to the quadrature's O(h²) error (≈ 3e-5 here) …
  for (int v = 0; v < layout::kGasValveCount; ++v) {
    ASSERT_GT(std::abs(quadrature_kg[v]), 0.0) << "valve g" << v + 1 << " moved no gas";
    EXPECT_NEAR(q[v], quadrature_kg[v], 1e-4 * std::abs(quadrature_kg[v])) << "valve g" << v + 1;
  }
  // … and each tank's mass must have changed by exactly what they moved.
  struct Balance {
    int state;
    double change;
    double scale;
  };
  using std::abs;
  const Balance balances[] = {
      {model::kBalanceGasMass,
       q[model::kSupplyValve] - q[model::kLvInletValve] - q[model::kLaInletValve] - q[model::kAoInletValve],
       abs(q[model::kSupplyValve]) + abs(q[model::kLvInletValve]) + abs(q[model::kLaInletValve]) +
           abs(q[model::kAoInletValve])},
      {model::kLvGasMass, q[model::kLvInletValve] - q[model::kLvVentValve],
       abs(q[model::kLvInletValve]) + abs(q[model::kLvVentValve])},
      {model::kAoGasMass, q[model::kAoInletValve] - q[model::kAoVentValve],
       abs(q[model::kAoInletValve]) + abs(q[model::kAoVentValve])},
      {model::kLaGasMass, q[model::kLaInletValve] - q[model::kLaVentValve],
       abs(q[model::kLaInletValve]) + abs(q[model::kLaVentValve])},
      {model::kLvLiquidVolume, in.mitral_m3 - in.aortic_m3, abs(in.mitral_m3) + abs(in.aortic_m3)},
      {model::kAoLiquidVolume, in.aortic_m3 - in.systemic_m3, abs(in.aortic_m3) + abs(in.systemic_m3)},
      {model::kLaLiquidVolume, in.systemic_m3 - in.mitral_m3, abs(in.systemic_m3) + abs(in.mitral_m3)},
  };
  for (const auto& b : balances) {
    ASSERT_GT(b.scale, 0.0) << "nothing flowed into state " << b.state;
    EXPECT_NEAR(x[b.state] - x0[b.state], b.change, 1e-10 * b.scale) << "state " << b.state;
  }
}

TEST(BenchPlant, EachGasMassChangesByItsIntegratedInflowMinusOutflow) {
  each_gas_mass_changes_by_its_integrated_inflow_minus_outflow(sim::PlantIntegrator::rk4);
}

TEST(BenchPlant, EachGasMassChangesByItsIntegratedInflowMinusOutflowUnderCvode) {
  each_gas_mass_changes_by_its_integrated_inflow_minus_outflow(sim::PlantIntegrator::cvode);
}

// Error of the forward-Euler model against CVODE at 1e-11, fed the same
// per-period conductances (recorded from the reference run).
double euler_error(const sim::Scenario& s, const std::vector<GasConductances<double>>& inputs,
                   const BenchState<double>& reference_end, double dt) {
  BenchState<double> x = s.initial_state();
  const int substeps = static_cast<int>(std::lround(1e-3 / dt));
  for (const auto& g : inputs) {
    for (int j = 0; j < substeps; ++j) x = model::euler_step(s.bench, x, g, dt);
  }
  return std::abs(x[model::kLvLiquidVolume] - reference_end[model::kLvLiquidVolume]);
}

TEST(DiscreteModel, ForwardEulerConvergesToCvodeAtFirstOrder) {
  auto s = pv();
  s.plant.integrator = sim::PlantIntegrator::cvode;
  s.plant.relative_tolerance = 1e-11;
  s.plant.restart_each_period = true;
  sim::BenchPlant reference(s.bench, s.plant, s.initial_state());
  std::vector<GasConductances<double>> inputs;
  for (int k = 0; k < 600; ++k) {  // 0.6 s: ejection and the start of filling
    inputs.push_back(beating_schedule(k * 1e-3, reference.pressures()));
    reference.advance(inputs.back(), 1e-3);
  }
  const BenchState<double> end = reference.state();
  const double e1 = euler_error(s, inputs, end, 1e-4);
  const double e2 = euler_error(s, inputs, end, 5e-5);
  const double e3 = euler_error(s, inputs, end, 2.5e-5);
  const double order12 = std::log2(e1 / e2);
  const double order23 = std::log2(e2 / e3);
  RecordProperty("euler_error_ml", std::to_string(units::m3_to_ml(e1)) + " " + std::to_string(units::m3_to_ml(e2)) +
                                       " " + std::to_string(units::m3_to_ml(e3)));
  EXPECT_GT(order12, 0.8);
  EXPECT_LT(order12, 1.2);
  EXPECT_GT(order23, 0.8);
  EXPECT_LT(order23, 1.2);
}

// A plant setting against a 1e-10 CVODE reference that restarts at every
// input change, on the beating schedule with hard jumps to the safe state and back.
void tracks_a_tight_reference(const std::vector<std::string>& overrides, double max_mmhg, double max_ml) {
  const auto s = pv(overrides);
  std::mt19937 rng(7);
  auto tight = s.plant;
  tight.integrator = sim::PlantIntegrator::cvode;
  tight.relative_tolerance = 1e-10;
  tight.restart_each_period = true;
  sim::BenchPlant plant(s.bench, s.plant, s.initial_state());
  sim::BenchPlant reference(s.bench, tight, s.initial_state());
  double worst_p = 0.0, worst_v = 0.0;
  for (int k = 0; k < 5000; ++k) {
    auto g = beating_schedule(k * 1e-3, reference.pressures());
    if (rng() % 97 == 0) {  // safe state for one period: inlets shut, vents wide open
      g = GasConductances<double>::Zero();
      g[model::kLvVentValve] = s.g_max[model::kLvVentValve];
      g[model::kAoVentValve] = 1e-8;
      g[model::kLaVentValve] = 1e-8;
    }
    plant.advance(g, 1e-3);
    reference.advance(g, 1e-3);
    worst_p = std::max(worst_p, (plant.pressures() - reference.pressures()).cwiseAbs().maxCoeff());
    worst_v = std::max(worst_v, std::abs(plant.state()[model::kLvLiquidVolume] -
                                         reference.state()[model::kLvLiquidVolume]));
  }
  EXPECT_LT(worst_p, mmhg_to_pa(max_mmhg));
  EXPECT_LT(worst_v, units::ml_to_m3(max_ml));
}

// The default (defaults.json: rk4, one step per period, split at valve switches).
TEST(BenchPlant, DefaultIntegratorTracksATightReference) { tracks_a_tight_reference({}, 0.01, 0.005); }

// CVODE at its own defaults (restart at each period, rtol 1e-6).
TEST(BenchPlant, CvodeAtItsDefaultToleranceTracksATightReference) {
  tracks_a_tight_reference({"plant.integrator=cvode"}, 0.1, 0.05);
}

TEST(BenchPlant, MynardValvesOpenAndCloseAndKeepLiquid) {
  const auto s = pv({"plant.heart_valves=mynard"});
  sim::BenchPlant plant(s.bench, s.plant, s.initial_state());
  const double total0 = model::total_liquid_volume(s.initial_state());
  double max_aortic_theta = 0.0;
  for (int k = 0; k < 3000; ++k) {
    plant.advance(beating_schedule(k * 1e-3, plant.pressures()), 1e-3);
    max_aortic_theta = std::max(max_aortic_theta, plant.valve_opening().aortic);
  }
  EXPECT_GT(max_aortic_theta, 0.9);
  EXPECT_GT(plant.statistics().root_events, 4);
  EXPECT_LE(std::abs(model::total_liquid_volume(plant.state()) - total0) / total0, 1e-9);
}

TEST(BenchPlant, GasValveLagDelaysTheConductance) {
  const auto s = pv({"plant.gas_valve_lag_s=0.01"});
  sim::BenchPlant plant(s.bench, s.plant, s.initial_state());
  GasConductances<double> g = GasConductances<double>::Zero();
  g[model::kLvInletValve] = 1e-7;
  plant.advance(g, 0.01);  // one time constant
  EXPECT_NEAR(plant.conductances()[model::kLvInletValve], 1e-7 * (1.0 - std::exp(-1.0)), 1e-12);
}

// Tank 1's relief valve: g1 held open on the 750 mmHg compressor, Tank 1
// settles where g1's inflow meets the relief's outflow,
// P1 = (g1·P_c + g_r·P_set) / (g1 + g_r) (gauge), on each integrator; with
// the valve's conductance 0 it goes to the compressor's pressure. Below its
// set pressure it passes nothing (the tank at rest stays where it is).
TEST(BenchPlant, TheReliefValveHoldsTankOneWhereItsFlowMeetsTheSupplys) {
  for (const char* integrator : {"rk4", "cvode"}) {
    SCOPED_TRACE(integrator);
    const auto s = pv({std::string("plant.integrator=") + integrator});
    sim::BenchPlant plant(s.bench, s.plant, s.initial_state());
    GasConductances<double> g = GasConductances<double>::Zero();
    g[model::kSupplyValve] = s.g_max[model::kSupplyValve];
    for (int k = 0; k < 60000; ++k) plant.advance(g, 1e-3);
    const double atm = s.bench.atmospheric_pressure_pa;
    const double supply = s.bench.compressor_pressure_pa - atm, set = s.plant.relief_valve_gauge_pa;
    const double g1 = g[model::kSupplyValve], gr = s.plant.relief_valve_kg_per_pa_s;
    const double expected = (g1 * supply + gr * set) / (g1 + gr);
    EXPECT_NEAR(plant.pressures()[model::kBalancePressure] - atm, expected, 1e-3 * (expected - set));
    EXPECT_LT(units::pa_to_mmhg(expected), 288.0) << "what the fault matrix's P1 bound relies on";
  }
  const auto none = pv({"plant.relief_valve_kg_per_pa_s=0"});
  sim::BenchPlant plant(none.bench, none.plant, none.initial_state());
  GasConductances<double> g = GasConductances<double>::Zero();
  g[model::kSupplyValve] = none.g_max[model::kSupplyValve];
  for (int k = 0; k < 60000; ++k) plant.advance(g, 1e-3);
  EXPECT_GT(units::pa_to_mmhg(plant.pressures()[model::kBalancePressure] - none.bench.atmospheric_pressure_pa), 700.0)
      << "without a relief valve Tank 1 goes towards the compressor";
  sim::BenchPlant shut(none.bench, pv().plant, none.initial_state());
  const double p1 = shut.pressures()[model::kBalancePressure];
  for (int k = 0; k < 1000; ++k) shut.advance(GasConductances<double>::Zero(), 1e-3);
  EXPECT_EQ(shut.pressures()[model::kBalancePressure], p1) << "below its set pressure the relief passes nothing";
}

}  // namespace
