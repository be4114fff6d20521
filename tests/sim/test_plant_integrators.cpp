// Every plant integrator (plant.integrator) against CVODE at rtol 1e-10 on
// the same inputs: the Table 2 scenarios, both ends of the heart-rate sweep,
// Mynard heart valves and gas-valve lag (issue 14). The bounds are the
// accuracy docs/performance.md states, with a margin; the cost is measured
// by tests/benchmarks/bench_plant_integrators.cpp, not here.
#include <gtest/gtest.h>

#include "plant_comparison_support.hpp"

namespace {

using namespace hmcl;
using sim::testing::compare_with_reference;
using sim::testing::comparison_cases;

constexpr double kDurationS = 10.0;

struct Integrator {
  const char* name;
  std::vector<std::string> overrides;
  double max_pressure_error_mmhg;
  double max_v_lv_error_ml;
};

void check(const Integrator& integrator) {
  for (const auto& c : comparison_cases()) {
    auto overrides = c.overrides;
    overrides.insert(overrides.end(), integrator.overrides.begin(), integrator.overrides.end());
    const auto s = sim::testing::scenario(c.scenario, overrides);
    const auto r = compare_with_reference(s, s.plant, kDurationS);
    SCOPED_TRACE(std::string(integrator.name) + " on " + c.label);
    EXPECT_LE(r.worst_pressure_error_mmhg, integrator.max_pressure_error_mmhg);
    EXPECT_LE(r.worst_v_lv_error_ml, integrator.max_v_lv_error_ml);
    EXPECT_LT(r.worst_liquid_drift_ml, 1e-6);
  }
}

TEST(PlantIntegrators, Rk4TracksTheTightCvodeReference) {
  // Measured: ≤ 0.0015 mmHg and 0.00025 ml with ideal valves, 0.018 mmHg and
  // 0.0092 ml with Mynard's (docs/performance.md).
  check({"rk4", {"plant.integrator=rk4"}, 0.05, 0.02});
}

TEST(PlantIntegrators, Rk4WithFourSubstepsTracksItCloser) {
  // Measured: ≤ 0.0003 mmHg and 0.00016 ml (fourth order: 1/4 the step, far less error).
  check({"rk4 x4", {"plant.integrator=rk4", "plant.substeps_per_period=4"}, 0.001, 0.0005});
}

TEST(PlantIntegrators, CvodeAtItsDefaultToleranceTracksTheTightReference) {
  // The reference's own default (rtol 1e-6, restart each period). Measured:
  // ≤ 0.12 mmHg and 0.078 ml (with gas-valve lag).
  check({"cvode", {"plant.integrator=cvode"}, 0.25, 0.15});
}

// ARKODE's explicit order-4 method at the plant's default rtol 1e-6.
// Measured: ≤ 0.0007 mmHg and 0.0002 ml with ideal valves, 0.0019 mmHg and
// 0.0004 ml with Mynard's.
TEST(PlantIntegrators, ArkodeErkTracksTheTightCvodeReference) {
  check({"arkode_erk", {"plant.integrator=arkode_erk"}, 0.01, 0.002});
}

TEST(PlantIntegrators, TheDefaultIsRk4AndCvodeIsOneSetAway) {
  EXPECT_EQ(sim::testing::scenario("pv").plant.integrator, sim::PlantIntegrator::rk4);
  EXPECT_EQ(sim::testing::scenario("pv", {"plant.integrator=cvode"}).plant.integrator, sim::PlantIntegrator::cvode);
}

}  // namespace
