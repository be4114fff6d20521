// The estimator's path conductance scales c = R_configured / R_actual
// (estimation/ekf.hpp, docs/control.md §6): their rows of F against finite
// differences of the model, that they learn a bench whose resistances differ
// from the configuration, their bounds, and the gate's verdict that tells one
// disagreeing sensor from a model that all channels disagree with.
#include <gtest/gtest.h>

#include <cmath>

#include "ekf_test_support.hpp"
#include "hmcl/estimation/ekf.hpp"

namespace hmcl {
namespace {

using estimation::Ekf;
using estimation::EkfTuning;
using estimation::kAorticConductanceScale;
using estimation::kFilterStateSize;
using estimation::kMitralConductanceScale;
using estimation::kSystemicConductanceScale;
using Filter = Ekf<double>;

EkfTuning<double> parameter_tuning() {
  EkfTuning<double> t = test::design_tuning();
  t.innovation_gate_sigma = 6.0;
  test::estimate_path_conductances_as_shipped(t);
  return t;
}

// A state with both heart valves' pressure differences far from zero, so
// that a small change of R does not switch a valve: filling (mitral open).
model::BenchState<double> filling_state(const model::BenchParameters<double>& b) {
  return test::state_from(b, 160, 2, 80, 80, 300, 12, 500);
}
model::BenchState<double> ejecting_state(const model::BenchParameters<double>& b) {
  return test::state_from(b, 160, 120, 100, 80, 300, 12, 500);
}

// With P zero except a unit variance on scale i and no process noise,
// F·P·Fᵀ puts Δt·∂f/∂c_i in column i of the bench rows: compare it with a
// central difference of the Euler step in the resistance R_configured/c_i.
TEST(EkfParameters, ScaleColumnsOfTheJacobianMatchFiniteDifferences) {
  const auto b = test::test_bench();
  const double dt = 1e-3;
  EkfTuning<double> silent{};
  for (const auto& x : {filling_state(b), ejecting_state(b)}) {
    for (int i = kMitralConductanceScale; i < kFilterStateSize; ++i) {
      Filter::FilterState z = Filter::FilterState::Zero();
      z.head<7>() = x;
      z.tail<3>() << 1.3, 0.7, 1.1;  // away from 1: a column that divides or multiplies by c is caught
      Filter::FilterCovariance p = Filter::FilterCovariance::Zero();
      p(i, i) = 1.0;
      Filter ekf;
      ekf.reset_to(z, p);
      ekf.predict(b, model::GasConductances<double>::Zero(), dt, silent);

      auto euler = [&](double scale) {
        Filter::FilterState zs = z;
        zs[i] = z[i] * scale;
        Filter e;
        e.reset_to(zs, Filter::FilterCovariance::Zero());
        e.predict(b, model::GasConductances<double>::Zero(), dt, silent);
        return e.state();
      };
      const double h = 1e-6;
      const model::BenchState<double> derivative = (euler(1 + h) - euler(1 - h)) / (2 * h * z[i]);
      for (int r = 0; r < 7; ++r) {
        EXPECT_NEAR(ekf.filter_covariance()(r, i), derivative[r], 1e-6 * derivative.cwiseAbs().maxCoeff() + 1e-18)
            << "row " << r << " scale " << i;
      }
      EXPECT_EQ(ekf.filter_covariance()(i, i), 1.0);  // a random walk: F's row is the identity's
    }
  }
}

// The whole 10-state propagation against the dense textbook formula: P⁻ =
// F·P·Fᵀ with F the finite-difference Jacobian of the filter's own Euler
// step in all ten states, for a random positive-definite P (so every
// parameter cross-covariance is exercised) and open gas valves.
TEST(EkfParameters, PropagationIsTheDenseFPFtOfTheWholeFilterState) {
  const auto b = test::test_bench();
  const double dt = 1e-3;
  test::Random rng(11);
  model::GasConductances<double> g = model::GasConductances<double>::Zero();
  g[model::kSupplyValve] = 1e-8;
  g[model::kLvInletValve] = 1e-7;
  for (const auto& x : {filling_state(b), ejecting_state(b)}) {
    Filter::FilterState z;
    z.head<7>() = x;
    z.tail<3>() << 1.3, 0.7, 1.1;
    // A random covariance, scaled to the states' sizes.
    Eigen::Matrix<double, kFilterStateSize, kFilterStateSize> a;
    for (int i = 0; i < kFilterStateSize; ++i) {
      for (int j = 0; j < kFilterStateSize; ++j) a(i, j) = rng.normal();
    }
    const Filter::FilterState scale = 1e-3 * z.cwiseAbs();
    const Filter::FilterCovariance p =
        scale.asDiagonal() * (a * a.transpose() + Filter::FilterCovariance::Identity()) * scale.asDiagonal();
    Filter ekf;
    ekf.reset_to(z, p);
    ekf.predict(b, g, dt, EkfTuning<double>{});
    Filter::FilterCovariance f;
    for (int j = 0; j < kFilterStateSize; ++j) {
      auto step = [&](double sign) {
        Filter::FilterState zs = z;
        zs[j] += sign * 1e-6 * std::abs(z[j]);
        Filter e;
        e.reset_to(zs, Filter::FilterCovariance::Zero());
        e.predict(b, g, dt, EkfTuning<double>{});
        return e.filter_state();
      };
      f.col(j) = (step(+1) - step(-1)) / (2e-6 * std::abs(z[j]));
    }
    const Filter::FilterCovariance expected = f * p * f.transpose();
    for (int i = 0; i < kFilterStateSize; ++i) {
      for (int j = 0; j < kFilterStateSize; ++j) {
        EXPECT_NEAR(ekf.filter_covariance()(i, j), expected(i, j), 1e-6 * std::sqrt(expected(i, i) * expected(j, j)))
            << "P(" << i << ", " << j << ")";
      }
    }
  }
}

// The liquid paths exchange volume only: whatever c does, the total liquid of
// the prediction and its covariance row sum stay as they were.
TEST(EkfParameters, ScalesMoveLiquidBetweenTanksOnly) {
  const auto b = test::test_bench();
  Filter::FilterState z = Filter::FilterState::Zero();
  z.head<7>() = filling_state(b);
  z.tail<3>() << 1.3, 0.7, 1.1;
  Filter::FilterCovariance p = Filter::FilterCovariance::Zero();
  p.bottomRightCorner<3, 3>().setIdentity();
  Filter ekf;
  ekf.reset_to(z, p);
  ekf.predict(b, model::GasConductances<double>::Zero(), 1e-3, EkfTuning<double>{});
  for (int i = kMitralConductanceScale; i < kFilterStateSize; ++i) {
    const auto& q = ekf.filter_covariance();
    const double total = q(model::kLvLiquidVolume, i) + q(model::kAoLiquidVolume, i) + q(model::kLaLiquidVolume, i);
    EXPECT_NEAR(total, 0.0, 1e-12 * std::abs(q(model::kLvLiquidVolume, i)) + 1e-24) << "scale " << i;
  }
  EXPECT_NEAR(model::total_liquid_volume(ekf.state()), model::total_liquid_volume(filling_state(b)), 1e-15);
}

// On the design model whose resistances differ from the filter's
// configuration by −30 % … +50 %, the scales find R_configured/R_true.
TEST(EkfParameters, LearnTheBenchsResistancesOnTheDesignModel) {
  const double factor[3] = {1.3, 0.7, 1.5};  // mitral, aortic, systemic: R_true / R_configured
  const auto configured = test::test_bench();
  auto truth_bench = configured;
  truth_bench.mitral_resistance_pa_s_per_m3 *= factor[0];
  truth_bench.aortic_resistance_pa_s_per_m3 *= factor[1];
  truth_bench.systemic_resistance_pa_s_per_m3 *= factor[2];
  test::DesignModelRun run(7, 60.0, truth_bench);
  const EkfTuning<double> tuning = parameter_tuning();
  Filter ekf;
  ekf.initialize(configured, run.measure(), 0x7F, test::DesignModelRun::sigmas<double>(), tuning);
  std::array<estimation::FuseResult, 7> fused{};
  for (int k = 0; k < 10000; ++k) {
    const auto g = run.step();
    ekf.predict(configured, g, test::DesignModelRun::kDt, tuning);
    ekf.fuse_sample(configured, run.measure(), 0x7F, test::DesignModelRun::sigmas<double>(),
                    tuning.innovation_gate_sigma, fused, tuning);
  }
  const auto estimated = ekf.estimated_bench(configured);
  EXPECT_NEAR(estimated.mitral_resistance_pa_s_per_m3 / truth_bench.mitral_resistance_pa_s_per_m3, 1.0, 0.03);
  EXPECT_NEAR(estimated.aortic_resistance_pa_s_per_m3 / truth_bench.aortic_resistance_pa_s_per_m3, 1.0, 0.03);
  EXPECT_NEAR(estimated.systemic_resistance_pa_s_per_m3 / truth_bench.systemic_resistance_pa_s_per_m3, 1.0, 0.03);
  EXPECT_NEAR(ekf.state()[model::kLvLiquidVolume], run.truth()[model::kLvLiquidVolume], units::ml_to_m3(0.5));
}

struct GateCase {
  Filter ekf;
  model::BenchPressures<double> z;
  std::array<double, 7> sigma;
};

GateCase settled_filter() {
  const auto b = test::test_bench();
  GateCase c;
  Filter::FilterState x = Filter::FilterState::Zero();
  x.head<7>() = filling_state(b);
  x.tail<3>().setOnes();
  Filter::FilterCovariance p = Filter::FilterCovariance::Zero();
  for (int i = 0; i < 7; ++i) p(i, i) = 1e-14;  // an estimate good to a fraction of a ml / mg
  for (int i = 7; i < kFilterStateSize; ++i) p(i, i) = 1e-4;
  c.ekf.reset_to(x, p);
  c.z = model::bench_pressures(b, model::BenchState<double>(x.head<7>()));
  c.sigma.fill(0.5 * units::kPaPerMmHg);
  return c;
}

TEST(EkfParameters, OneChannelBeyondTheGateIsASensorToReject) {
  const auto b = test::test_bench();
  const auto tuning = parameter_tuning();
  GateCase c = settled_filter();
  c.z[model::kAoGasPressure] += 10 * units::kPaPerMmHg;  // 20σ on one channel
  const double c_sys_variance = c.ekf.filter_covariance()(kSystemicConductanceScale, kSystemicConductanceScale);
  std::array<estimation::FuseResult, 7> fused{};
  const auto verdict = c.ekf.fuse_sample(b, c.z, 0x7F, c.sigma, tuning.innovation_gate_sigma, fused, tuning);
  EXPECT_FALSE(verdict.model_disagreement);
  EXPECT_EQ(verdict.outside_gate_mask, 1u << model::kAoGasPressure);
  EXPECT_FALSE(fused[model::kAoGasPressure].accepted);
  for (int ch = 0; ch < 7; ++ch) {
    if (ch != model::kAoGasPressure) {
      EXPECT_TRUE(fused[ch].accepted) << ch;
    }
  }
  EXPECT_LE(c.ekf.filter_covariance()(kSystemicConductanceScale, kSystemicConductanceScale), c_sys_variance);
}

TEST(EkfParameters, TwoChannelsBeyondTheGateAreTheModelAndReleaseTheScales) {
  const auto b = test::test_bench();
  const auto tuning = parameter_tuning();
  GateCase c = settled_filter();
  // The systemic scale correlated with V_AO, as the filter makes it.
  Filter::FilterCovariance p = c.ekf.filter_covariance();
  p(model::kAoLiquidVolume, kSystemicConductanceScale) = p(kSystemicConductanceScale, model::kAoLiquidVolume) =
      0.5 * std::sqrt(p(model::kAoLiquidVolume, model::kAoLiquidVolume) * 1e-4);
  c.ekf.reset_to(c.ekf.filter_state(), p);
  // What a clamp on the systemic tube does within a few periods: the AO
  // tank's pressures both read high (14σ: beyond the gate, inside 3× it).
  c.z[model::kAoGasPressure] += 7 * units::kPaPerMmHg;
  c.z[model::kAoPressure] += 7 * units::kPaPerMmHg;
  std::array<estimation::FuseResult, 7> fused{};
  const auto verdict = c.ekf.fuse_sample(b, c.z, 0x7F, c.sigma, tuning.innovation_gate_sigma, fused, tuning);
  EXPECT_TRUE(verdict.model_disagreement);
  EXPECT_EQ(verdict.outside_gate_mask, (1u << model::kAoGasPressure) | (1u << model::kAoPressure));
  for (int ch = 0; ch < 7; ++ch) EXPECT_TRUE(fused[ch].accepted) << ch;
  // Released to the prior (0.09): the uncorrelated scales keep it, the
  // systemic one moved in this very sample and its variance fell from 0.09.
  const double prior = tuning.path_conductance_prior_sigma * tuning.path_conductance_prior_sigma;
  const auto& q = c.ekf.filter_covariance();
  EXPECT_DOUBLE_EQ(q(kMitralConductanceScale, kMitralConductanceScale), prior);
  EXPECT_DOUBLE_EQ(q(kAorticConductanceScale, kAorticConductanceScale), prior);
  EXPECT_LT(q(kSystemicConductanceScale, kSystemicConductanceScale), prior);
  EXPECT_GT(q(kSystemicConductanceScale, kSystemicConductanceScale), 1e-2);
  EXPECT_GT(std::abs(c.ekf.filter_state()[kSystemicConductanceScale] - 1.0), 1e-3) << "the scale moved";
  EXPECT_EQ(q, q.transpose());
  const Eigen::VectorXd sd = q.diagonal().cwiseSqrt();
  const Eigen::MatrixXd correlation = sd.cwiseInverse().asDiagonal() * q * sd.cwiseInverse().asDiagonal();
  EXPECT_EQ(correlation.llt().info(), Eigen::Success) << "P is still positive definite";
  EXPECT_TRUE(c.ekf.healthy(b));
}

// In a disagreement the gate widens three times, and no further: a channel
// 60σ off is still rejected while its neighbours are fused.
TEST(EkfParameters, AReadingFarBeyondTheWidenedGateIsRejectedInADisagreement) {
  const auto b = test::test_bench();
  const auto tuning = parameter_tuning();
  GateCase c = settled_filter();
  c.z[model::kAoGasPressure] += 7 * units::kPaPerMmHg;
  c.z[model::kAoPressure] += 7 * units::kPaPerMmHg;
  c.z[model::kLaPressure] += 30 * units::kPaPerMmHg;
  std::array<estimation::FuseResult, 7> fused{};
  const auto verdict = c.ekf.fuse_sample(b, c.z, 0x7F, c.sigma, tuning.innovation_gate_sigma, fused, tuning);
  EXPECT_TRUE(verdict.model_disagreement);
  EXPECT_TRUE(fused[model::kAoPressure].accepted);
  EXPECT_FALSE(fused[model::kLaPressure].accepted);
}

// P1 lies on no liquid path, and a NaN says nothing about the model: with one
// real outlier they make no disagreement, and every one of them is rejected.
TEST(EkfParameters, P1AndNonFiniteReadingsDoNotMakeADisagreement) {
  const auto b = test::test_bench();
  const auto tuning = parameter_tuning();
  GateCase c = settled_filter();
  c.z[model::kLaPressure] = std::numeric_limits<double>::quiet_NaN();
  c.z[model::kBalancePressure] += 10 * units::kPaPerMmHg;
  c.z[model::kAoPressure] += 7 * units::kPaPerMmHg;
  std::array<estimation::FuseResult, 7> fused{};
  const auto verdict = c.ekf.fuse_sample(b, c.z, 0x7F, c.sigma, tuning.innovation_gate_sigma, fused, tuning);
  EXPECT_FALSE(verdict.model_disagreement);
  EXPECT_EQ(verdict.outside_gate_mask,
            (1u << model::kLaPressure) | (1u << model::kBalancePressure) | (1u << model::kAoPressure));
  for (int ch : {model::kLaPressure, model::kBalancePressure, model::kAoPressure}) EXPECT_FALSE(fused[ch].accepted) << ch;
  EXPECT_TRUE(c.ekf.healthy(b));
}

// The scales stay inside [min, max] whatever the samples say: a scale next
// to each bound, correlated with V_AO, and a 2σ P_AO reading that asks it
// to step past the bound.
TEST(EkfParameters, ScalesAreHeldInsideTheirBounds) {
  const auto b = test::test_bench();
  auto tuning = parameter_tuning();
  tuning.path_conductance_min = 0.8;
  tuning.path_conductance_max = 1.25;
  struct Case {
    double start, reading_sigmas, bound;
  };
  for (const Case k : {Case{1.249, +2.0, 1.25}, Case{0.801, -2.0, 0.8}, Case{1.0, +2.0, 0.0}}) {
    GateCase c = settled_filter();
    Filter::FilterState x = c.ekf.filter_state();
    x[kSystemicConductanceScale] = k.start;
    Filter::FilterCovariance p = c.ekf.filter_covariance();
    p(kSystemicConductanceScale, kSystemicConductanceScale) = 1e-2;
    p(model::kAoLiquidVolume, kSystemicConductanceScale) = p(kSystemicConductanceScale, model::kAoLiquidVolume) =
        0.9 * std::sqrt(p(model::kAoLiquidVolume, model::kAoLiquidVolume) * 1e-2);
    c.ekf.reset_to(x, p);
    c.z[model::kAoPressure] += k.reading_sigmas * c.sigma[model::kAoPressure];
    std::array<estimation::FuseResult, 7> fused{};
    c.ekf.fuse_sample(b, c.z, 1u << model::kAoPressure, c.sigma, tuning.innovation_gate_sigma, fused, tuning);
    ASSERT_TRUE(fused[model::kAoPressure].accepted);
    const double scale = c.ekf.filter_state()[kSystemicConductanceScale];
    if (k.bound > 0.0) {
      EXPECT_EQ(scale, k.bound) << "from " << k.start;
    } else {
      // Inside the bounds the update is left as it is: it moved by > 0.02.
      EXPECT_GT(std::abs(scale - k.start), 0.02);
    }
  }
}

TEST(EkfParameters, StartAtOneWithThePriorVarianceAndReportResistances) {
  const auto b = test::test_bench();
  const auto tuning = parameter_tuning();
  Filter ekf;
  ekf.initialize(b, model::bench_pressures(b, filling_state(b)), 0x7F, test::DesignModelRun::sigmas<double>(), tuning);
  for (int i = kMitralConductanceScale; i < kFilterStateSize; ++i) {
    EXPECT_EQ(ekf.filter_state()[i], 1.0);
    EXPECT_DOUBLE_EQ(ekf.filter_covariance()(i, i), 0.09);
  }
  EXPECT_EQ(ekf.estimated_bench(b).systemic_resistance_pa_s_per_m3, b.systemic_resistance_pa_s_per_m3);
  EXPECT_EQ(ekf.estimated_bench(b).aortic_resistance_pa_s_per_m3, b.aortic_resistance_pa_s_per_m3);
}

}  // namespace
}  // namespace hmcl
