// The default controller on the model it is derived for (the forward-Euler
// bench model): unsaturated, with the chosen heart valve open, the errors
// z = (e_V[k+1], e_P[k]) obey z[k+1] = A_e·z[k], and the common quadratic
// Lyapunov function of docs/control.md never increases.
#include <gtest/gtest.h>

#include "core_test_support.hpp"
#include "hmcl/control/fbl_controller.hpp"
#include "hmcl/model/discrete_model.hpp"

namespace {

using namespace hmcl;
using model::BenchState;
using model::GasConductances;
using units::ml_to_m3;
using units::mmhg_to_pa;

constexpr double kDt = 1e-3;

GasConductances<double> closed() { return GasConductances<double>::Zero(); }
const control::FblGains<double> kGains{0.9, 0.5, 0.9};
constexpr double kLyapunovRoundingFloor = 1e-36;

// Valve limits far above anything the law asks for: no saturation.
GasConductances<double> unlimited() { return GasConductances<double>::Constant(1.0); }

struct Step {
  bool valid = false;          // the chosen valve open at k+1, nothing saturated
  double z_now[2]{}, z_next[2]{}, expected[2]{};
  double lyapunov_now = 0, lyapunov_next = 0;
};

// One period of the cascade on the Euler model, then the errors one period on.
Step one_step(const model::BenchParameters<double>& b, const BenchState<double>& x, bool ejecting,
              double v_ref_next, double v_ref_after_next, double previous_target_pa) {
  Step out;
  control::FblMemory<double> memory{previous_target_pa, true};
  const double p1_ref = b.atmospheric_pressure_pa + mmhg_to_pa(160.0);
  const auto cmd = control::fbl_command(b, kGains, unlimited(), kDt, x, closed(), v_ref_next,
                                        v_ref_after_next, control::through_heart_valve<double>(ejecting), p1_ref, memory);
  if (cmd.lv_valve_saturated || cmd.heart_valve_clamped) return out;
  const BenchState<double> next = model::euler_step(b, x, cmd.conductances, kDt);
  const auto p_next = model::bench_pressures(b, next);
  const auto theta = model::ideal_valve_openings(p_next);
  const bool chosen_open = ejecting ? (theta.aortic == 1.0 && theta.mitral == 0.0)
                                    : (theta.mitral == 1.0 && theta.aortic == 0.0);
  if (!chosen_open) return out;
  // V[k+2] does not depend on g[k+1]: any conductances will do.
  const BenchState<double> after = model::euler_step(b, next, closed(), kDt);
  out.z_now[0] = cmd.volume_error_next_m3;
  out.z_now[1] = cmd.pressure_error_pa;
  out.z_next[0] = v_ref_after_next - after[model::kLvLiquidVolume];
  out.z_next[1] = cmd.target_lv_pressure_pa - p_next[model::kLvPressure];
  const double r = ejecting ? b.aortic_resistance_pa_s_per_m3 : b.mitral_resistance_pa_s_per_m3;
  const auto a = control::fbl_error_dynamics(kGains, kDt, r);
  out.expected[0] = a.a11 * out.z_now[0] + a.a12 * out.z_now[1];
  out.expected[1] = a.a22 * out.z_now[1];
  const double w = control::fbl_lyapunov_weight(
      kGains, kDt, std::min(b.aortic_resistance_pa_s_per_m3, b.mitral_resistance_pa_s_per_m3));
  out.lyapunov_now = control::fbl_lyapunov(w, out.z_now[0], out.z_now[1]);
  out.lyapunov_next = control::fbl_lyapunov(w, out.z_next[0], out.z_next[1]);
  out.valid = true;
  return out;
}

TEST(FblController, ErrorDynamicsAreExactlyAeOnTheDesignModel) {
  const auto b = test::test_bench();
  test::Random rng(42);
  int checked[2] = {0, 0};
  for (int trial = 0; trial < 20000; ++trial) {
    const bool ejecting = trial % 2 == 1;
    // Filling: LA above LV. Ejecting: LV above AO. Pressures in mmHg gauge.
    const double la = rng.uniform(8, 30), ao = rng.uniform(70, 130);
    const double lv_gas = ejecting ? ao + rng.uniform(1, 20) : la - rng.uniform(2, 15);
    const double lv_ml = rng.uniform(50, 120);
    const auto x = test::state_from(b, rng.uniform(150, 170), lv_gas, lv_ml, ao - 8, rng.uniform(250, 350), la - 3,
                                    rng.uniform(400, 600));
    const double v = x[model::kLvLiquidVolume];
    const double v_ref_next = v + ml_to_m3(rng.uniform(-1, 1));
    const double v_ref_after = v_ref_next + ml_to_m3(ejecting ? rng.uniform(-0.4, 0) : rng.uniform(0, 0.4));
    const double target_now = model::bench_pressures(b, x)[model::kLvPressure] + mmhg_to_pa(rng.uniform(-2, 2));
    const Step s = one_step(b, x, ejecting, v_ref_next, v_ref_after, target_now);
    if (!s.valid) continue;
    ++checked[ejecting];
    EXPECT_NEAR(s.z_next[0], s.expected[0], 1e-9 * (std::abs(s.expected[0]) + ml_to_m3(1.0)))
        << "e_V, trial " << trial;
    EXPECT_NEAR(s.z_next[1], s.expected[1], 1e-9 * (std::abs(s.expected[1]) + mmhg_to_pa(1.0)))
        << "e_P, trial " << trial;
    EXPECT_LE(s.lyapunov_next, s.lyapunov_now) << "trial " << trial;
  }
  // Most random draws must be usable, in both modes, or the test proves little.
  EXPECT_GT(checked[0], 5000);
  EXPECT_GT(checked[1], 5000);
}

// Many periods in a row on the design model: while the chosen valve stays
// open and nothing saturates, L decreases at every step.
TEST(FblController, LyapunovFunctionNeverIncreasesAlongAClosedLoopRun) {
  const auto b = test::test_bench();
  BenchState<double> x = test::state_from(b, 160, 12, 60, 80, 300, 22, 500);
  control::FblMemory<double> memory;
  const double p1_ref = b.atmospheric_pressure_pa + mmhg_to_pa(160.0);
  const double w = control::fbl_lyapunov_weight(kGains, kDt, b.aortic_resistance_pa_s_per_m3);
  double previous = -1.0;
  int steps = 0;
  // A filling reference: +40 ml/s ramp, starting 2 ml above the LV.
  auto v_ref = [&](int k) { return ml_to_m3(62.0) + ml_to_m3(0.04) * k; };
  for (int k = 0; k < 500; ++k) {
    const auto cmd = control::fbl_command(b, kGains, unlimited(), kDt, x, closed(),
                                          v_ref(k + 1), v_ref(k + 2), control::through_heart_valve<double>(false), p1_ref,
                                          memory);
    const double l = control::fbl_lyapunov(w, cmd.volume_error_next_m3, cmd.pressure_error_pa);
    const auto theta = model::ideal_valve_openings(model::bench_pressures(b, x));
    if (k > 1 && theta.mitral == 1.0 && !cmd.lv_valve_saturated && !cmd.heart_valve_clamped) {
      // Until the errors reach double's rounding of the state itself (1e-16
      // of 1e-4 m³ and of 1e5 Pa, so L ≈ 1e-38), L must decrease.
      EXPECT_LE(l, previous + kLyapunovRoundingFloor) << "step " << k;
      ++steps;
    }
    previous = l;
    x = model::euler_step(b, x, cmd.conductances, kDt);
  }
  EXPECT_GT(steps, 400);
  EXPECT_LT(previous, 1e-6 * control::fbl_lyapunov(w, ml_to_m3(2.0), 0.0)) << "the errors did not converge";
}

TEST(FblController, OnlyOneLvValveOpensAndNeitherAgainstItsPressureDrop) {
  const auto b = test::test_bench();
  test::Random rng(3);
  const GasConductances<double> g_max = GasConductances<double>::Constant(2e-7);
  for (int trial = 0; trial < 5000; ++trial) {
    const auto x = test::state_from(b, rng.uniform(-5, 200), rng.uniform(0, 200), rng.uniform(40, 130), 90, 300,
                                    20, 500);
    control::FblMemory<double> memory;
    const auto cmd = control::fbl_command(b, kGains, g_max, kDt, x, closed(),
                                          x[model::kLvLiquidVolume] + ml_to_m3(rng.uniform(-3, 3)),
                                          x[model::kLvLiquidVolume] + ml_to_m3(rng.uniform(-3, 3)),
                                          control::through_heart_valve<double>(trial % 2 == 0),
                                          b.atmospheric_pressure_pa + mmhg_to_pa(160.0), memory);
    const auto& g = cmd.conductances;
    const auto p = model::bench_pressures(b, x);
    EXPECT_FALSE(g[model::kLvInletValve] > 0 && g[model::kLvVentValve] > 0);
    if (p[model::kBalancePressure] <= p[model::kLvGasPressure]) {
      EXPECT_EQ(g[model::kLvInletValve], 0.0);
    }
    if (p[model::kLvGasPressure] <= b.atmospheric_pressure_pa) {
      EXPECT_EQ(g[model::kLvVentValve], 0.0);
    }
    for (int i = 0; i < layout::kGasValveCount; ++i) {
      EXPECT_GE(g[i], 0.0);
      EXPECT_LE(g[i], g_max[i]);
    }
  }
}

TEST(FblController, LyapunovWeightMakesBothValveMatricesContract) {
  const auto b = test::test_bench();
  const double w = control::fbl_lyapunov_weight(kGains, kDt, b.aortic_resistance_pa_s_per_m3);
  for (double r : {b.aortic_resistance_pa_s_per_m3, b.mitral_resistance_pa_s_per_m3}) {
    const auto a = control::fbl_error_dynamics(kGains, kDt, r);
    // M = A_eᵀ W A_e − W must be negative definite.
    const double m11 = a.a11 * a.a11 - 1.0;
    const double m12 = a.a11 * a.a12;
    const double m22 = a.a12 * a.a12 + w * (a.a22 * a.a22 - 1.0);
    EXPECT_LT(m11, 0.0);
    EXPECT_GT(m11 * m22 - m12 * m12, 0.0);
  }
}

}  // namespace
