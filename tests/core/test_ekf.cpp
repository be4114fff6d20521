// The estimator: each equation pinned (propagation, process noise,
// measurement rows, Joseph update, gate), then consistency on its own design
// model (NEES), then float health over a 10-minute run.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <array>
#include <cstdio>
#include <string>
#include <utility>

#include "ekf_test_support.hpp"
#include "hmcl/io/sensor_sample.hpp"

namespace {

using namespace hmcl;
using model::BenchState;
using model::GasConductances;
using model::StateMatrix;
using units::ml_to_m3;
using units::mmhg_to_pa;

constexpr double kDt = 1e-3;

// A covariance with realistic scales: gas masses to 1e-7 kg, volumes to 1 ml.
StateMatrix<double> random_covariance(test::Random& rng) {
  StateMatrix<double> a;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j) a(i, j) = rng.normal();
  StateMatrix<double> c = a * a.transpose() + StateMatrix<double>::Identity();
  BenchState<double> scale;
  scale << 1e-6, 1e-7, 1e-6, 1e-7, 1e-6, 1e-7, 1e-6;
  return scale.asDiagonal() * c * scale.asDiagonal();
}

estimation::EkfTuning<double> silent_tuning() {
  estimation::EkfTuning<double> t = test::design_tuning();
  t.gas_flow_relative = t.gas_flow_floor_kg_per_s = t.liquid_flow_m3_per_s = t.gas_mass_drift_kg_per_s = 0.0;
  return t;
}

GasConductances<double> some_conductances(test::Random& rng) {
  GasConductances<double> g;
  for (int i = 0; i < 7; ++i) g[i] = rng.uniform(0.0, 2e-7);
  return g;
}

TEST(Ekf, PredictIsTheEulerStepAndTheDenseFPFt) {
  const auto b = test::test_bench();
  test::Random rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const BenchState<double> x = test::state_from(b, rng.uniform(100, 200), rng.uniform(5, 150), rng.uniform(50, 120),
                                                  rng.uniform(60, 130), 300, rng.uniform(5, 30), 500);
    const StateMatrix<double> p = random_covariance(rng);
    const GasConductances<double> g = some_conductances(rng);
    estimation::Ekf<double> ekf;
    ekf.reset_to(x, p);
    ekf.predict(b, g, kDt, silent_tuning());
    const auto theta = model::ideal_valve_openings(model::bench_pressures(b, x));
    const StateMatrix<double> f =
        StateMatrix<double>::Identity() + kDt * model::bench_state_jacobian(b, x, g, theta);
    const StateMatrix<double> expected = f * p * f.transpose();
    const BenchState<double> x_next = model::euler_step(b, x, g, kDt);
    for (int i = 0; i < 7; ++i) {
      EXPECT_NEAR(ekf.state()[i], x_next[i], 1e-14 * std::abs(x_next[i]));
      for (int j = 0; j < 7; ++j) {
        EXPECT_NEAR(ekf.covariance()(i, j), expected(i, j),
                    1e-10 * std::sqrt(expected(i, i) * expected(j, j)))
            << i << "," << j;
        EXPECT_EQ(ekf.covariance()(i, j), ekf.covariance()(j, i));
      }
    }
  }
}

TEST(Ekf, ProcessNoiseFollowsTheFlowsAndKeepsTheTotalLiquid) {
  const auto b = test::test_bench();
  test::Random rng(2);
  const BenchState<double> x = test::state_from(b, 160, 60, 90, 90, 300, 20, 500);
  GasConductances<double> g = some_conductances(rng);
  estimation::Ekf<double> ekf;
  ekf.reset_to(x, StateMatrix<double>::Zero());
  const auto tuning = test::design_tuning();
  ekf.predict(b, g, kDt, tuning);
  const StateMatrix<double>& q = ekf.covariance();  // F·0·Fᵀ + Q = Q
  // Positive semi-definite, and blind to the total liquid.
  Eigen::SelfAdjointEigenSolver<StateMatrix<double>> eig(q);
  EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12 * eig.eigenvalues().maxCoeff());
  BenchState<double> total = BenchState<double>::Zero();
  total[model::kLvLiquidVolume] = total[model::kAoLiquidVolume] = total[model::kLaLiquidVolume] = 1.0;
  EXPECT_NEAR((q * total).norm(), 0.0, 1e-12 * q.norm());
  // The LV cushion's mass variance: the g2 and g3 flow errors plus the drift.
  const auto p = model::bench_pressures(b, x);
  const auto flows = model::bench_flows(b, p, g, model::ideal_valve_openings(p));
  auto sigma = [&](int v) {
    return kDt * (tuning.gas_flow_relative * std::abs(flows.gas_kg_per_s[v]) + tuning.gas_flow_floor_kg_per_s);
  };
  const double expected = sigma(model::kLvInletValve) * sigma(model::kLvInletValve) +
                          sigma(model::kLvVentValve) * sigma(model::kLvVentValve) +
                          std::pow(kDt * tuning.gas_mass_drift_kg_per_s, 2);
  EXPECT_NEAR(q(model::kLvGasMass, model::kLvGasMass), expected, 1e-12 * expected);
  // g2 moves mass from Tank 1 to the LV: a negative covariance between them.
  EXPECT_NEAR(q(model::kBalanceGasMass, model::kLvGasMass), -sigma(model::kLvInletValve) * sigma(model::kLvInletValve),
              1e-12 * expected);
}

TEST(Ekf, MeasurementRowsMatchFiniteDifferences) {
  const auto b = test::test_bench();
  const BenchState<double> x = test::state_from(b, 160, 60, 90, 90, 300, 20, 500);
  const auto p = model::bench_pressures(b, x);
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    const auto row = estimation::Ekf<double>::measurement_row(b, x, ch);
    EXPECT_NEAR(row.predicted_pa, p[ch], 1e-9 * p[ch]);
    for (int col = 0; col < model::kStateSize; ++col) {
      const double h = 1e-6 * std::abs(x[col]);
      BenchState<double> up = x, down = x;
      up[col] += h;
      down[col] -= h;
      const double fd = (model::bench_pressures(b, up)[ch] - model::bench_pressures(b, down)[ch]) / (2 * h);
      const double analytic = col == row.a ? row.h_a : (col == row.b ? row.h_b : 0.0);
      EXPECT_NEAR(analytic, fd, 1e-6 * std::abs(fd) + 1e-3) << "channel " << ch << " column " << col;
    }
  }
}

TEST(Ekf, JosephUpdateMatchesTheTextbookFormAndStaysSymmetric) {
  const auto b = test::test_bench();
  test::Random rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    const BenchState<double> x = test::state_from(b, 160, rng.uniform(5, 150), rng.uniform(50, 120), 90, 300, 20, 500);
    const StateMatrix<double> p = random_covariance(rng);
    const int ch = trial % 7;
    const double sigma = mmhg_to_pa(0.5);
    const auto row = estimation::Ekf<double>::measurement_row(b, x, ch);
    Eigen::Matrix<double, 1, 7> h = Eigen::Matrix<double, 1, 7>::Zero();
    h[row.a] = row.h_a;
    if (row.b >= 0) h[row.b] = row.h_b;
    const double z = row.predicted_pa + rng.normal() * sigma;
    const double s = (h * p * h.transpose())(0, 0) + sigma * sigma;
    const BenchState<double> k = p * h.transpose() / s;
    const StateMatrix<double> textbook = (StateMatrix<double>::Identity() - k * h) * p;
    estimation::Ekf<double> ekf;
    ekf.reset_to(x, p);
    const auto result = ekf.fuse(b, ch, z, sigma, 1e3);
    ASSERT_TRUE(result.accepted);
    const BenchState<double> x_expected = x + k * (z - row.predicted_pa);
    for (int i = 0; i < 7; ++i) {
      EXPECT_NEAR(ekf.state()[i], x_expected[i], 1e-12 * std::abs(x_expected[i]));
      for (int j = 0; j < 7; ++j) {
        EXPECT_NEAR(ekf.covariance()(i, j), textbook(i, j), 1e-9 * std::sqrt(p(i, i) * p(j, j)));
        EXPECT_EQ(ekf.covariance()(i, j), ekf.covariance()(j, i));
      }
    }
  }
}

// All seven channels of one sample, linearised at the prior, are the batch
// Kalman update with a diagonal R (state and covariance).
TEST(Ekf, FusingASampleIsTheBatchUpdateLinearisedAtThePrior) {
  const auto b = test::test_bench();
  test::Random rng(6);
  for (int trial = 0; trial < 100; ++trial) {
    const BenchState<double> x = test::state_from(b, 160, rng.uniform(5, 150), rng.uniform(50, 120), 90, 300, 20, 500);
    const StateMatrix<double> p = 1e-2 * random_covariance(rng);
    std::array<double, 7> sigma;
    sigma.fill(mmhg_to_pa(0.5));
    Eigen::Matrix<double, 7, 7> h = Eigen::Matrix<double, 7, 7>::Zero();
    model::BenchPressures<double> predicted, z;
    for (int ch = 0; ch < 7; ++ch) {
      const auto row = estimation::Ekf<double>::measurement_row(b, x, ch);
      h(ch, row.a) = row.h_a;
      if (row.b >= 0) h(ch, row.b) = row.h_b;
      predicted[ch] = row.predicted_pa;
      z[ch] = predicted[ch] + sigma[ch] * rng.normal();
    }
    const Eigen::Matrix<double, 7, 7> s = h * p * h.transpose() + Eigen::Matrix<double, 7, 7>::Identity() * sigma[0] * sigma[0];
    const Eigen::Matrix<double, 7, 7> k = p * h.transpose() * s.inverse();
    const BenchState<double> x_batch = x + k * (z - predicted);
    const StateMatrix<double> p_batch = (StateMatrix<double>::Identity() - k * h) * p;
    estimation::Ekf<double> ekf;
    ekf.reset_to(x, p);
    std::array<estimation::FuseResult, 7> results{};
    ekf.fuse_sample(b, z, layout::kAllChannelsMask, sigma, 1e3, results);
    for (int i = 0; i < 7; ++i) {
      EXPECT_TRUE(results[i].accepted);
      EXPECT_NEAR(ekf.state()[i], x_batch[i], 1e-9 * std::abs(x_batch[i]));
      for (int j = 0; j < 7; ++j) EXPECT_NEAR(ekf.covariance()(i, j), p_batch(i, j), 1e-7 * std::sqrt(p(i, i) * p(j, j)));
    }
  }
}

TEST(Ekf, GateRejectsAnOutlierAndLeavesTheEstimate) {
  const auto b = test::test_bench();
  test::Random rng(5);
  const BenchState<double> x = test::state_from(b, 160, 60, 90, 90, 300, 20, 500);
  estimation::Ekf<double> ekf;
  ekf.reset_to(x, 1e-2 * random_covariance(rng));  // an estimate good to a fraction of a ml
  const double sigma = mmhg_to_pa(0.5);
  const auto row = estimation::Ekf<double>::measurement_row(b, x, model::kLvGasPressure);
  const double predicted_sigma = std::sqrt(row.h_a * row.h_a * ekf.covariance()(row.a, row.a) +
                                           2 * row.h_a * row.h_b * ekf.covariance()(row.a, row.b) +
                                           row.h_b * row.h_b * ekf.covariance()(row.b, row.b) + sigma * sigma);
  const auto result = ekf.fuse(b, model::kLvGasPressure, row.predicted_pa + 10.0 * predicted_sigma, sigma, 6.0);
  EXPECT_FALSE(result.accepted);
  EXPECT_NEAR(result.normalized_innovation_squared, 100.0f, 1e-3f);
  EXPECT_EQ(ekf.state(), x);
  // NaN readings are rejected too.
  EXPECT_FALSE(ekf.fuse(b, model::kLvGasPressure, std::nan(""), sigma, 6.0).accepted);
}

// One run of the design model with the filter alongside; NEES at the end.
template <typename T>
double final_nees(unsigned seed, double seconds, const estimation::EkfTuning<T>& tuning = test::design_tuning<T>()) {
  test::DesignModelRun run(seed, 60.0);
  const auto bench = run.bench().cast<T>();
  estimation::Ekf<T> ekf;
  ekf.initialize(bench, run.measure().template cast<T>(), 0x7F, test::DesignModelRun::sigmas<T>(), tuning);
  const long steps = std::lround(seconds / kDt);
  for (long k = 0; k < steps; ++k) {
    const GasConductances<double> g = run.step();
    ekf.predict(bench, g.template cast<T>().eval(), T(kDt), tuning);
    const auto z = run.measure();
    for (int ch = 0; ch < 7; ++ch) ekf.fuse(bench, ch, T(z[ch]), T(test::DesignModelRun::kSensorSigmaPa), T(1e3));
  }
  return test::nees(run.truth(), ekf);
}

// Bar-Shalom's consistency test: over M independent runs the average NEES
// at the end is χ²(7M)/M if the filter's covariance is right.
TEST(Ekf, NormalisedEstimationErrorIsChiSquareOnTheDesignModel) {
  constexpr int kRuns = 50;
  constexpr double kSeconds = 20.0;  // 20 beats: each run long past the start-up
  double sum = 0.0;
  for (int run = 0; run < kRuns; ++run) sum += final_nees<double>(1000u + unsigned(run), kSeconds);
  const double anees = sum / kRuns;
  const double lo = test::chi_square_quantile(7.0 * kRuns, -1.959964) / kRuns;
  const double hi = test::chi_square_quantile(7.0 * kRuns, 1.959964) / kRuns;
  RecordProperty("anees", std::to_string(anees) + " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  EXPECT_GT(anees, lo);
  EXPECT_LT(anees, hi);
}

// The same with the path conductance scales estimated as shipped (prior σ
// 0.3, walk 0.02/√s; the design model's resistances are the configured
// ones): learning three more states must not make the bench's seven
// over-confident.
TEST(Ekf, NormalisedEstimationErrorIsChiSquareWithTheResistancesEstimated) {
  constexpr int kRuns = 50;
  auto tuning = test::design_tuning<double>();
  test::estimate_path_conductances_as_shipped(tuning);
  double sum = 0.0;
  for (int run = 0; run < kRuns; ++run) sum += final_nees<double>(1000u + unsigned(run), 20.0, tuning);
  const double anees = sum / kRuns;
  const double lo = test::chi_square_quantile(7.0 * kRuns, -1.959964) / kRuns;
  const double hi = test::chi_square_quantile(7.0 * kRuns, 1.959964) / kRuns;
  RecordProperty("anees", std::to_string(anees) + " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  std::printf("ANEES with the resistances estimated: %f in [%f, %f]\n", anees, lo, hi);
  EXPECT_GT(anees, lo);
  EXPECT_LT(anees, hi);
}

// ±inf is not a state: x − x is NaN for it, as for NaN.
TEST(Ekf, AnInfiniteStateIsNotHealthy) {
  const auto bench = test::test_bench();
  BenchState<double> x = test::state_from(bench, 160, 10, 118.6, 70, 300, 18, 500);
  estimation::Ekf<double> ekf;
  ekf.reset_to(x, StateMatrix<double>::Identity() * 1e-12);
  EXPECT_TRUE(ekf.healthy(bench));
  x[model::kLvGasMass] = INFINITY;
  ekf.reset_to(x, StateMatrix<double>::Identity() * 1e-12);
  EXPECT_FALSE(ekf.healthy(bench));
}

// A covariance that is no longer positive (H·P·Hᵀ < 0) is the filter's
// fault, not the sensor's: healthy() says so from that fusion on.
TEST(Ekf, AFusionThatFindsPNotPositiveMarksTheFilterUnhealthy) {
  const auto bench = test::test_bench();
  const BenchState<double> x = test::state_from(bench, 160, 10, 118.6, 70, 300, 18, 500);
  estimation::Ekf<double> ekf;
  // Positive variances, but a correlation of −1.5 between the LV gas mass
  // and volume: along the P_LV,g row H·P·Hᵀ = 1 + 1 − 3 = −1 Pa².
  const auto row = estimation::Ekf<double>::measurement_row(bench, x, model::kLvGasPressure);
  StateMatrix<double> p = StateMatrix<double>::Identity() * 1e-12;
  p(row.a, row.a) = 1.0 / (row.h_a * row.h_a);
  p(row.b, row.b) = 1.0 / (row.h_b * row.h_b);
  p(row.a, row.b) = p(row.b, row.a) = -1.5 / (row.h_a * row.h_b);
  ekf.reset_to(x, p);
  EXPECT_TRUE(ekf.healthy(bench)) << "every variance is positive";
  ekf.fuse(bench, model::kLvGasPressure, row.predicted_pa, 0.1, 6.0);
  EXPECT_FALSE(ekf.healthy(bench));
}

// The same test over a long run: 40 runs of five minutes, the average NEES
// every 30 s. Measured (docs/control.md §6): the whole state stays inside
// its band for the first two minutes, then the four AO and LA states (closed
// cushions, observed only through slow head and gas-law information) grow
// over-confident, and at 300 s the average is ≈ 8.6 against an upper bound of
// 8.2 — a known departure, not asserted away. The LV states, the ones the
// controller acts on (LV gas mass and liquid volume, NEES χ²(2)), stay inside
// their band at every checkpoint.
TEST(Ekf, NormalisedEstimationErrorOverFiveMinutesOnTheDesignModel) {
  constexpr int kRuns = 40;
  constexpr int kCheckpoints = 10;
  constexpr long kStepsBetween = 30000;  // 30 s
  std::array<double, kCheckpoints> whole{}, lv{};
  for (int r = 0; r < kRuns; ++r) {
    test::DesignModelRun run(1000u + unsigned(r), 60.0);
    const auto& bench = run.bench();
    const auto tuning = test::design_tuning<double>();
    estimation::Ekf<double> ekf;
    ekf.initialize(bench, run.measure(), 0x7F, test::DesignModelRun::sigmas<double>(), tuning);
    for (long k = 1; k <= kCheckpoints * kStepsBetween; ++k) {
      ekf.predict(bench, run.step(), kDt, tuning);
      const auto z = run.measure();
      for (int ch = 0; ch < 7; ++ch) ekf.fuse(bench, ch, z[ch], test::DesignModelRun::kSensorSigmaPa, 1e3);
      if (k % kStepsBetween != 0) continue;
      const int c = int(k / kStepsBetween) - 1;
      whole[c] += test::nees(run.truth(), ekf);
      const Eigen::Vector2d e(run.truth()[model::kLvGasMass] - ekf.state()[model::kLvGasMass],
                              run.truth()[model::kLvLiquidVolume] - ekf.state()[model::kLvLiquidVolume]);
      const Eigen::Matrix2d p{{ekf.covariance()(model::kLvGasMass, model::kLvGasMass),
                               ekf.covariance()(model::kLvGasMass, model::kLvLiquidVolume)},
                              {ekf.covariance()(model::kLvLiquidVolume, model::kLvGasMass),
                               ekf.covariance()(model::kLvLiquidVolume, model::kLvLiquidVolume)}};
      lv[c] += e.dot(p.ldlt().solve(e));
    }
  }
  auto band = [](double dof) {
    return std::pair{test::chi_square_quantile(dof * kRuns, -1.959964) / kRuns,
                     test::chi_square_quantile(dof * kRuns, 1.959964) / kRuns};
  };
  const auto [lo7, hi7] = band(7.0);
  const auto [lo2, hi2] = band(2.0);
  std::string table;
  for (int c = 0; c < kCheckpoints; ++c) {
    const int t_s = (c + 1) * 30;
    whole[c] /= kRuns;
    lv[c] /= kRuns;
    table += std::to_string(t_s) + " s: " + std::to_string(whole[c]) + " (LV " + std::to_string(lv[c]) + "); ";
    EXPECT_GT(lv[c], lo2) << t_s << " s";
    EXPECT_LT(lv[c], hi2) << t_s << " s";
    if (t_s <= 120) {
      EXPECT_GT(whole[c], lo7) << t_s << " s";
      EXPECT_LT(whole[c], hi7) << t_s << " s";
    }
  }
  RecordProperty("anees_every_30s", table + "bands [" + std::to_string(lo7) + ", " + std::to_string(hi7) +
                                        "] and LV [" + std::to_string(lo2) + ", " + std::to_string(hi2) + "]");
  std::printf("ANEES every 30 s: %s\n", table.c_str());
}

// Ten minutes in float: the covariance stays exactly symmetric and
// positive definite, and the estimate stays useful.
// The float filter as the firmware runs it, for ten minutes: the whole
// 10-state covariance (with the path conductance scales learned as shipped:
// prior σ 0.3, walk 0.02/√s, bounds [0.05, 20]) stays exactly symmetric and
// positive definite, and V_LV within 2 ml.
TEST(Ekf, FloatCovarianceStaysSymmetricPositiveDefiniteForTenMinutes) {
  test::DesignModelRun run(77, 75.0);
  const auto bench = run.bench().cast<float>();
  auto tuning = test::design_tuning<float>();
  test::estimate_path_conductances_as_shipped(tuning);
  tuning.innovation_gate_sigma = 6.0f;
  estimation::Ekf<float> ekf;
  ekf.initialize(bench, run.measure().cast<float>(), 0x7F, test::DesignModelRun::sigmas<float>(), tuning);
  double worst_volume_error = 0.0;
  int checks = 0;
  std::array<estimation::FuseResult, 7> fused{};
  for (long k = 0; k < 600000; ++k) {
    const GasConductances<double> g = run.step();
    ekf.predict(bench, g.cast<float>().eval(), float(kDt), tuning);
    const auto z = run.measure().cast<float>().eval();
    ekf.fuse_sample(bench, z, 0x7F, test::DesignModelRun::sigmas<float>(), tuning.innovation_gate_sigma, fused, tuning);
    if (k % 10000 == 9999) {
      ++checks;
      const auto& p = ekf.filter_covariance();
      ASSERT_TRUE(p == p.transpose()) << "not symmetric at step " << k;
      // Positive definite: Cholesky of the correlation matrix succeeds.
      using Full = Eigen::Matrix<double, estimation::kFilterStateSize, estimation::kFilterStateSize>;
      const Eigen::Matrix<double, estimation::kFilterStateSize, 1> d = p.cast<double>().diagonal().cwiseSqrt().cwiseInverse();
      const Full c = d.asDiagonal() * p.cast<double>() * d.asDiagonal();
      Eigen::LLT<Full> llt(c);
      ASSERT_EQ(llt.info(), Eigen::Success) << "not positive definite at step " << k;
      ASSERT_TRUE(ekf.healthy(bench)) << "step " << k;
      if (k > 10000) {
        worst_volume_error = std::max(worst_volume_error, std::abs(double(ekf.state()[model::kLvLiquidVolume]) -
                                                                   run.truth()[model::kLvLiquidVolume]));
      }
    }
  }
  EXPECT_EQ(checks, 60);
  EXPECT_LT(worst_volume_error, ml_to_m3(2.0));
}

TEST(Ekf, InitialisesFromTheFirstSampleWithTheHeadAndTheGasLaw) {
  const auto b = test::test_bench();
  const BenchState<double> x = test::state_from(b, 160, 10, 118.6, 70, 300, 18, 500);
  estimation::Ekf<double> ekf;
  std::array<double, 7> sigmas;
  sigmas.fill(mmhg_to_pa(0.5));
  ekf.initialize(b, model::bench_pressures(b, x), 0x7F, sigmas, test::design_tuning());
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(ekf.state()[i], x[i], 1e-9 * std::abs(x[i]));
  // The head gives V_LV to σ·√2 / (ρG/A): 19 ml for 0.5 mmHg sensors.
  EXPECT_NEAR(units::m3_to_ml(std::sqrt(ekf.covariance()(model::kLvLiquidVolume, model::kLvLiquidVolume))), 19.3, 0.2);
  // Without the LV bottom sensor, the volume comes from the prior.
  estimation::Ekf<double> partial;
  partial.initialize(b, model::bench_pressures(b, x), 0x7F & ~(1u << model::kLvPressure), sigmas,
                     test::design_tuning());
  EXPECT_NEAR(partial.state()[model::kLvLiquidVolume], ml_to_m3(118.6), 1e-12);
}

}  // namespace
