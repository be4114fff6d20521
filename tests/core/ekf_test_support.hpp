// The EKF's design model as a truth simulator: the forward-Euler bench with
// exactly the process noise the filter assumes (each gas valve's and liquid
// path's flow error, independent per period) and Gaussian sensor noise.
// On it, a consistent filter has normalised estimation errors χ²(7).
#pragma once

#include <Eigen/Cholesky>

#include "core_test_support.hpp"
#include "hmcl/control/fbl_controller.hpp"
#include "hmcl/control/reference_generator.hpp"
#include "hmcl/estimation/ekf.hpp"
#include "hmcl/model/discrete_model.hpp"

namespace hmcl::test {

template <typename T = double>
estimation::EkfTuning<T> design_tuning() {
  estimation::EkfTuning<T> t;
  t.gas_flow_relative = T(0.1);
  t.gas_flow_floor_kg_per_s = T(1e-7);
  t.liquid_flow_m3_per_s = T(units::ml_to_m3(1.0));
  t.gas_mass_drift_kg_per_s = T(1e-8);
  t.prior_liquid_m3 = {T(units::ml_to_m3(118.6)), T(units::ml_to_m3(300.0)), T(units::ml_to_m3(500.0))};
  t.prior_liquid_sigma_m3 = T(units::ml_to_m3(20.0));
  t.innovation_gate_sigma = T(1e3);  // no gating: the noise here is exactly Gaussian
  return t;
}

// One period of the truth: Euler step plus a draw of every flow error.
inline model::BenchState<double> truth_step(const model::BenchParameters<double>& b,
                                            const model::BenchState<double>& x,
                                            const model::GasConductances<double>& g,
                                            const estimation::EkfTuning<double>& t, double dt, Random& rng) {
  using namespace model;
  const auto p = bench_pressures(b, x);
  const auto flows = bench_flows(b, p, g, ideal_valve_openings(p));
  BenchState<double> next = x + dt * bench_state_rate(flows);
  auto move = [&](int from, int to, double amount) {
    if (from != kBoundary) next[from] -= amount;
    if (to != kBoundary) next[to] += amount;
  };
  auto gas = [&](int valve) {
    const double f = flows.gas_kg_per_s[valve];
    return dt * (t.gas_flow_relative * std::abs(f) + t.gas_flow_floor_kg_per_s) * rng.normal();
  };
  for (int v = 0; v < kGasValveCount; ++v) move(node(kGasValveLinks[v].from).mass, node(kGasValveLinks[v].to).mass, gas(v));
  const double liquid = dt * t.liquid_flow_m3_per_s;
  for (const LiquidPath& path : kLiquidPaths) {
    move(kLiquidTanks[path.from].liquid_volume, kLiquidTanks[path.to].liquid_volume, liquid * rng.normal());
  }
  for (GasNode n : kMassNodes) next[node(n).mass] += dt * t.gas_mass_drift_kg_per_s * rng.normal();
  return next;
}

// The design model beating under the default cascade, driven by its true
// state so that the filter's errors cannot change the trajectory, with the
// filter's own process noise and σ = 0.5 mmHg sensors.
class DesignModelRun {
 public:
  static constexpr double kDt = 1e-3;
  static constexpr double kSensorSigmaPa = 0.5 * units::kPaPerMmHg;

  // `truth_bench` is the bench that moves (and that the cascade, acting on
  // the truth, is designed on); by default the filter's own.
  DesignModelRun(unsigned seed, double heart_rate_bpm, const model::BenchParameters<double>& truth_bench = test_bench())
      : bench_(truth_bench), rng_(seed), x_(state_from(bench_, 160, 10, 118.6, 70, 300, 18, 500)) {
    reference_.reset({heart_rate_bpm, units::ml_to_m3(118.56), units::ml_to_m3(50.04), 0.3, 0.7}, kDt);
    g_max_ << 3e-8, 2e-7, 6e-7, 0, 0, 0, 0;
  }

  // One period: the controller acts on the truth, the truth moves; returns what the valves did.
  model::GasConductances<double> step() {
    const auto cmd = control::fbl_command(bench_, control::FblGains<double>{0.9, 0.5, 0.9}, g_max_, kDt, x_,
                                          closed_, reference_.volume(1), reference_.volume(2),
                                          reference_.pressure_guide(1),
                                          bench_.atmospheric_pressure_pa + units::mmhg_to_pa(160.0), memory_);
    reference_.advance();
    x_ = truth_step(bench_, x_, cmd.conductances, tuning_, kDt, rng_);
    return cmd.conductances;
  }

  // The seven sensors now, absolute pascals.
  model::BenchPressures<double> measure() {
    model::BenchPressures<double> z = model::bench_pressures(bench_, x_);
    for (int i = 0; i < 7; ++i) z[i] += kSensorSigmaPa * rng_.normal();
    return z;
  }

  template <typename T>
  static std::array<T, 7> sigmas() {
    std::array<T, 7> s;
    s.fill(T(kSensorSigmaPa));
    return s;
  }

  const model::BenchParameters<double>& bench() const { return bench_; }
  const model::BenchState<double>& truth() const { return x_; }

 private:
  model::BenchParameters<double> bench_;
  estimation::EkfTuning<double> tuning_ = design_tuning();
  Random rng_;
  model::BenchState<double> x_;
  control::ReferenceGenerator<double> reference_;
  control::FblMemory<double> memory_;
  model::GasConductances<double> g_max_;
  const model::GasConductances<double> closed_ = model::GasConductances<double>::Zero();
};

template <typename T>
double nees(const model::BenchState<double>& truth, const estimation::Ekf<T>& ekf) {
  const model::BenchState<double> e = truth - ekf.state().template cast<double>();
  const model::StateMatrix<double> p = ekf.covariance().template cast<double>();
  return e.dot(p.ldlt().solve(e));
}

// Wilson–Hilferty: the p-quantile of χ²(ν), accurate for ν in the hundreds.
inline double chi_square_quantile(double nu, double z_p) {
  const double c = 2.0 / (9.0 * nu);
  const double r = 1.0 - c + z_p * std::sqrt(c);
  return nu * r * r * r;
}

}  // namespace hmcl::test
