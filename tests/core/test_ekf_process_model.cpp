// The estimator's arithmetic pinned entry by entry, in float (the target's
// core) and double, against values worked out here rather than by the
// filter's own functions: the process noise Q lands on exactly the entries
// each flow error moves (and nowhere else), P stays exactly symmetric, a
// fusion lowers no variance and moves the predicted reading toward the
// measurement by H·K·ν, the NIS is ν²/S, and the gate accepts ν² = gate²·S
// and rejects the next float. test_ekf.cpp pins the same equations in double
// on the bench block (dense F·P·Fᵀ, the LV cushion's Q, the Joseph form);
// here the whole filter state, both scalars, and the boundaries.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <utility>

#include "ekf_test_support.hpp"

namespace hmcl {
namespace {

using model::BenchState;
constexpr int kN = estimation::kFilterStateSize;
using Matrix = Eigen::Matrix<double, kN, kN>;
using Vector = Eigen::Matrix<double, kN, 1>;
constexpr double kDt = 1e-3;
constexpr double kSensorSigmaPa = 0.5 * units::kPaPerMmHg;

template <typename T>
class EkfProcessModel : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(EkfProcessModel, Scalars);

// Float is compared at its own precision.
template <typename T>
constexpr double kRelative = sizeof(T) == sizeof(float) ? 2e-4 : 1e-9;

template <typename T>
estimation::EkfTuning<T> tuning_with_walk() {
  auto t = test::design_tuning<T>();
  test::estimate_path_conductances_as_shipped(t);
  return t;
}

// The bench's seven states (a pumping pv bench: every gas valve passes
// flow) and the conductance scales at 1, as filter state.
template <typename T>
typename estimation::Ekf<T>::FilterState filter_state(const BenchState<double>& x) {
  typename estimation::Ekf<T>::FilterState f;
  f.template head<model::kStateSize>() = x.cast<T>();
  f.template tail<3>() << T(1), T(1), T(1);
  return f;
}

BenchState<double> pumping_state() { return test::state_from(test::test_bench(), 160, 60, 90, 90, 300, 20, 500); }

template <typename T>
model::GasConductances<T> every_valve_open() {
  model::GasConductances<T> g;
  g << T(2e-8), T(1.5e-7), T(4e-7), T(6e-8), T(8e-8), T(5e-8), T(7e-8);
  return g;
}

// A covariance of the whole filter state with realistic scales (gas masses
// to 1e-7 kg, volumes to 1 ml, scales to 0.1) and correlations everywhere.
Matrix random_covariance(test::Random& rng, double scale = 1.0) {
  Matrix a;
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j) a(i, j) = rng.normal();
  const Matrix c = a * a.transpose() + Matrix::Identity();
  Vector s;
  s << 1e-6, 1e-7, 1e-6, 1e-7, 1e-6, 1e-7, 1e-6, 0.1, 0.1, 0.1;
  return (scale * s).asDiagonal() * c * (scale * s).asDiagonal();
}

// Q written out from the bench's plumbing (docs/model.md): g1 compressor →
// Tank 1, g2/g4/g5 Tank 1 → LV/LA/AO, g3/g6/g7 LV/LA/AO → atmosphere; the
// mitral path LA → LV, aortic LV → AO, systemic AO → LA; a drift on each
// of the four gas masses; a random walk on each scale.
template <typename T>
Matrix expected_process_noise(const BenchState<double>& state, const model::GasConductances<T>& g,
                              const estimation::EkfTuning<T>& t) {
  using namespace model;
  // The filter's own bench and state, as its scalar holds them.
  const auto b = test::test_bench<T>().template cast<double>();
  const BenchState<double> x = state.cast<T>().template cast<double>();
  const auto p = bench_pressures(b, x);
  const auto flows = bench_flows(b, p, g.template cast<double>().eval(), ideal_valve_openings(p));
  double gas[kGasValveCount];
  for (int v = 0; v < kGasValveCount; ++v) {
    const double sigma = kDt * (double(t.gas_flow_relative) * std::abs(flows.gas_kg_per_s[v]) + double(t.gas_flow_floor_kg_per_s));
    gas[v] = sigma * sigma;
  }
  const double liquid = std::pow(kDt * double(t.liquid_flow_m3_per_s), 2);
  const double drift = std::pow(kDt * double(t.gas_mass_drift_kg_per_s), 2);
  const double walk = kDt * std::pow(double(t.path_conductance_walk_per_sqrt_s), 2);
  Matrix q = Matrix::Zero();
  q(kBalanceGasMass, kBalanceGasMass) = gas[kSupplyValve] + gas[kLvInletValve] + gas[kLaInletValve] + gas[kAoInletValve] + drift;
  q(kLvGasMass, kLvGasMass) = gas[kLvInletValve] + gas[kLvVentValve] + drift;
  q(kAoGasMass, kAoGasMass) = gas[kAoInletValve] + gas[kAoVentValve] + drift;
  q(kLaGasMass, kLaGasMass) = gas[kLaInletValve] + gas[kLaVentValve] + drift;
  q(kBalanceGasMass, kLvGasMass) = q(kLvGasMass, kBalanceGasMass) = -gas[kLvInletValve];
  q(kBalanceGasMass, kAoGasMass) = q(kAoGasMass, kBalanceGasMass) = -gas[kAoInletValve];
  q(kBalanceGasMass, kLaGasMass) = q(kLaGasMass, kBalanceGasMass) = -gas[kLaInletValve];
  for (int v : {kLvLiquidVolume, kAoLiquidVolume, kLaLiquidVolume}) q(v, v) = 2 * liquid;
  q(kLaLiquidVolume, kLvLiquidVolume) = q(kLvLiquidVolume, kLaLiquidVolume) = -liquid;  // mitral
  q(kLvLiquidVolume, kAoLiquidVolume) = q(kAoLiquidVolume, kLvLiquidVolume) = -liquid;  // aortic
  q(kAoLiquidVolume, kLaLiquidVolume) = q(kLaLiquidVolume, kAoLiquidVolume) = -liquid;  // systemic
  for (int i = estimation::kFirstParameter; i < kN; ++i) q(i, i) = walk;
  return q;
}

// From P = 0, one predict leaves F·0·Fᵀ + Q = Q: every entry as worked out,
// and an entry no flow error reaches exactly zero. Three benches: pumping;
// Tank 1 below the LV and AO cushions (g2 and g5 flow backwards: |flow|);
// every valve shut (the floor alone, against which the drift shows in float).
TYPED_TEST(EkfProcessModel, PredictFromZeroCovarianceLeavesExactlyTheProcessNoise) {
  using T = TypeParam;
  const auto tuning = tuning_with_walk<T>();
  const BenchState<double> backwards = test::state_from(test::test_bench(), 100, 150, 90, 120, 300, 20, 500);
  const std::pair<BenchState<double>, model::GasConductances<T>> cases[] = {
      {pumping_state(), every_valve_open<T>()},
      {backwards, every_valve_open<T>()},
      {pumping_state(), model::GasConductances<T>::Zero()}};
  for (const auto& [state, g] : cases) {
    SCOPED_TRACE(testing::Message() << "g1 " << g[0] << ", P1 state " << state[model::kBalanceGasMass]);
    estimation::Ekf<T> ekf;
    ekf.reset_to(filter_state<T>(state), estimation::Ekf<T>::FilterCovariance::Zero());
    ekf.predict(test::test_bench<T>(), g, T(kDt), tuning);
    const Matrix p = ekf.filter_covariance().template cast<double>();
    const Matrix q = expected_process_noise(state, g, tuning);
    for (int i = 0; i < kN; ++i) {
      for (int j = 0; j < kN; ++j) {
        if (q(i, j) == 0.0) {
          EXPECT_EQ(p(i, j), 0.0) << i << "," << j;
        } else {
          EXPECT_NEAR(p(i, j), q(i, j), kRelative<T> * std::sqrt(q(i, i) * q(j, j))) << i << "," << j;
        }
      }
    }
  }
}

// From a full covariance the diagonal grows by Q on top of the propagation:
// the same predict with every noise zero is the propagation alone. P stays
// symmetric bit for bit.
TYPED_TEST(EkfProcessModel, PredictGrowsEachVarianceByItsProcessNoiseAndStaysSymmetric) {
  using T = TypeParam;
  const auto tuning = tuning_with_walk<T>();
  estimation::EkfTuning<T> silent = tuning;
  silent.gas_flow_relative = silent.gas_flow_floor_kg_per_s = silent.liquid_flow_m3_per_s = T(0);
  silent.gas_mass_drift_kg_per_s = silent.path_conductance_walk_per_sqrt_s = T(0);
  const auto g = every_valve_open<T>();
  const Matrix q = expected_process_noise(pumping_state(), g, tuning);
  test::Random rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(trial);
    // P of the order of Q, so that float resolves Q on top of it.
    const auto p0 = (random_covariance(rng, 0.1)).cast<T>().eval();
    estimation::Ekf<T> noisy, propagated;
    noisy.reset_to(filter_state<T>(pumping_state()), p0);
    propagated.reset_to(filter_state<T>(pumping_state()), p0);
    noisy.predict(test::test_bench<T>(), g, T(kDt), tuning);
    propagated.predict(test::test_bench<T>(), g, T(kDt), silent);
    const Matrix p = noisy.filter_covariance().template cast<double>();
    const Matrix f = propagated.filter_covariance().template cast<double>();
    for (int i = 0; i < kN; ++i) {
      EXPECT_NEAR(p(i, i) - f(i, i), q(i, i), kRelative<T> * p(i, i)) << "variance " << i;
      for (int j = 0; j < kN; ++j) ASSERT_EQ(p(i, j), p(j, i)) << i << "," << j;
    }
  }
}

// Each channel fused alone from a correlated P, with ν up to ±3σ of S:
//  - P symmetric bit for bit, and no variance above what it was;
//  - the predicted reading moves toward the measurement by H·K·ν =
//    ν·(S − r)/S: the sign, and not past it;
//  - the reported NIS is ν²/S, S = H·P·Hᵀ + r worked out here in double.
TYPED_TEST(EkfProcessModel, ScalarFusionMovesTowardTheMeasurementLowersNoVarianceAndReportsTheNis) {
  using T = TypeParam;
  const auto bench = test::test_bench<T>();
  const auto bench_d = bench.template cast<double>();
  test::Random rng(12);
  for (int trial = 0; trial < 40; ++trial) {
    const int ch = trial % layout::kPressureChannelCount;
    SCOPED_TRACE(testing::Message() << "trial " << trial << " channel " << ch);
    const auto x0 = filter_state<T>(pumping_state());
    const auto p0 = random_covariance(rng, 0.05).cast<T>().eval();
    const Vector x = x0.template cast<double>();
    const Matrix p = p0.template cast<double>();
    const auto row = estimation::Ekf<double>::measurement_row(bench_d, x.head<model::kStateSize>(), ch);
    Vector h = Vector::Zero();
    h[row.a] = row.h_a;
    if (row.b >= 0) h[row.b] = row.h_b;
    const double r = kSensorSigmaPa * kSensorSigmaPa;
    const double s = h.dot(p * h) + r;
    const T measured = T(row.predicted_pa + rng.uniform(-3.0, 3.0) * std::sqrt(s));
    estimation::Ekf<T> ekf;
    ekf.reset_to(x0, p0);
    const double predicted = double(estimation::Ekf<T>::measurement_row(bench, ekf.state(), ch).predicted_pa);
    const double innovation = double(measured) - predicted;
    const auto result = ekf.fuse(bench, ch, measured, T(kSensorSigmaPa), T(6));
    ASSERT_TRUE(result.accepted);
    EXPECT_NEAR(result.normalized_innovation_squared, innovation * innovation / s,
                kRelative<T> * (innovation * innovation / s) + 1e-6);
    const Vector moved = ekf.filter_state().template cast<double>() - x;
    EXPECT_NEAR(h.dot(moved), innovation * (s - r) / s, 10 * kRelative<T> * std::sqrt(s));
    const Matrix after = ekf.filter_covariance().template cast<double>();
    for (int i = 0; i < kN; ++i) {
      EXPECT_LE(after(i, i), p(i, i)) << "variance " << i;
      for (int j = 0; j < kN; ++j) ASSERT_EQ(after(i, j), after(j, i)) << i << "," << j;
    }
    EXPECT_LT(after(row.a, row.a), p(row.a, row.a)) << "the fused channel's own state is learned";
  }
}

// P1's row is RT/V₁ on m₁ alone. With RT = 256 J/kg, V₁ = 2⁻⁸ m³, P(m₁, m₁) =
// 3·2⁻³² kg² and σ = 1 Pa every quantity is a power of two times a small
// integer: H = 2¹⁶, H·P·Hᵀ = 3, S = 4, so a gate of 6 accepts |ν| ≤ 12 Pa
// exactly, and then K·ν, the NIS and P⁺ = P·r/S are exact too.
template <typename T>
struct DyadicBalanceTank {
  model::BenchParameters<T> bench = [] {
    auto b = test::test_bench<T>();
    b.gas_constant_j_per_kg_k = T(256);
    b.temperature_k = T(1);
    b.balance_tank_volume_m3 = T(0x1p-8);
    return b;
  }();
  static constexpr double kMass = 1.5, kVariance = 0x3p-32, kGate = 6, kEdge = 12;
  const T predicted = T(kMass * 0x1p16);  // 98 304 Pa absolute

  estimation::Ekf<T> filter() const {
    auto x = filter_state<T>(pumping_state());
    x[model::kBalanceGasMass] = T(kMass);
    auto p = estimation::Ekf<T>::FilterCovariance::Zero().eval();
    p(model::kBalanceGasMass, model::kBalanceGasMass) = T(kVariance);
    estimation::Ekf<T> ekf;
    ekf.reset_to(x, p);
    return ekf;
  }
};

TYPED_TEST(EkfProcessModel, GateAcceptsAnInnovationExactlyAtGateTimesSigmaAndRejectsTheNextFloat) {
  using T = TypeParam;
  const DyadicBalanceTank<T> tank;
  for (const double sign : {1.0, -1.0}) {
    SCOPED_TRACE(sign);
    const T at_edge = tank.predicted + T(sign * tank.kEdge);
    auto ekf = tank.filter();
    const auto accepted = ekf.fuse(tank.bench, model::kBalancePressure, at_edge, T(1), T(tank.kGate));
    EXPECT_TRUE(accepted.accepted);
    EXPECT_EQ(accepted.normalized_innovation_squared, 36.0f);
    EXPECT_EQ(ekf.filter_state()[model::kBalanceGasMass], T(tank.kMass + sign * 9 * 0x1p-16)) << "K·ν = 3/4·2⁻¹⁶·12";
    EXPECT_EQ(ekf.filter_covariance()(model::kBalanceGasMass, model::kBalanceGasMass), T(tank.kVariance / 4));

    const T beyond = std::nextafter(at_edge, T(sign * std::numeric_limits<double>::infinity()));
    auto untouched = tank.filter();
    const auto rejected = untouched.fuse(tank.bench, model::kBalancePressure, beyond, T(1), T(tank.kGate));
    EXPECT_FALSE(rejected.accepted);
    // Reported as float: in double, one float beyond 36 can round back to it.
    EXPECT_GE(rejected.normalized_innovation_squared, 36.0f);
    EXPECT_EQ(untouched.filter_state(), tank.filter().filter_state());
    EXPECT_EQ(untouched.filter_covariance(), tank.filter().filter_covariance());
  }
}

// fuse_sample judges each channel at the prior with its own S (the same
// rule): ν at the edge is not outside the gate, the next float is.
TYPED_TEST(EkfProcessModel, SampleVerdictMarksAChannelOutsideTheGateOnlyBeyondItsEdge) {
  using T = TypeParam;
  const DyadicBalanceTank<T> tank;
  for (const double sign : {1.0, -1.0}) {
    SCOPED_TRACE(sign);
    model::BenchPressures<T> z = model::BenchPressures<T>::Zero();
    std::array<T, layout::kPressureChannelCount> sigma;
    sigma.fill(T(1));
    std::array<estimation::FuseResult, layout::kPressureChannelCount> results{};
    const std::uint8_t p1_only = 1u << model::kBalancePressure;
    z[model::kBalancePressure] = tank.predicted + T(sign * tank.kEdge);
    auto ekf = tank.filter();
    auto verdict = ekf.fuse_sample(tank.bench, z, p1_only, sigma, T(tank.kGate), results, estimation::EkfTuning<T>{});
    EXPECT_EQ(verdict.outside_gate_mask, 0u);
    EXPECT_TRUE(results[model::kBalancePressure].accepted);
    z[model::kBalancePressure] = std::nextafter(z[model::kBalancePressure], T(sign * std::numeric_limits<double>::infinity()));
    auto second = tank.filter();
    verdict = second.fuse_sample(tank.bench, z, p1_only, sigma, T(tank.kGate), results, estimation::EkfTuning<T>{});
    EXPECT_EQ(verdict.outside_gate_mask, p1_only);
    EXPECT_FALSE(results[model::kBalancePressure].accepted);
  }
}

// The tanks' channels have two-entry rows: H·P·Hᵀ has the cross term. A
// reading a little inside gate·√S (S worked out here; 10⁻³ in float,
// whose absolute pressures resolve no finer, 10⁻⁶ in double) is fused and
// not marked, as far outside it is neither: judged at the prior and by the fusion.
TYPED_TEST(EkfProcessModel, GateOfEachTankChannelUsesItsWholeInnovationVariance) {
  using T = TypeParam;
  const auto bench = test::test_bench<T>();
  const auto bench_d = bench.template cast<double>();
  const double gate = 6.0;
  test::Random rng(13);
  for (int trial = 0; trial < 24; ++trial) {
    const int ch = 1 + trial % 6;
    SCOPED_TRACE(testing::Message() << "trial " << trial << " channel " << ch);
    const auto x0 = filter_state<T>(pumping_state());
    const auto p0 = random_covariance(rng, 0.05).cast<T>().eval();
    const Matrix p = p0.template cast<double>();
    const auto row = estimation::Ekf<double>::measurement_row(bench_d, x0.template cast<double>().template head<7>().eval(), ch);
    const double s = row.h_a * row.h_a * p(row.a, row.a) + 2 * row.h_a * row.h_b * p(row.a, row.b) +
                     row.h_b * row.h_b * p(row.b, row.b) + kSensorSigmaPa * kSensorSigmaPa;
    std::array<T, layout::kPressureChannelCount> sigma;
    sigma.fill(T(kSensorSigmaPa));
    const double margin = sizeof(T) == sizeof(float) ? 1e-3 : 1e-6;
    for (const double factor : {1.0 - margin, 1.0 + margin}) {
      for (const double sign : {1.0, -1.0}) {
        const bool inside = factor < 1.0;
        model::BenchPressures<T> z = model::BenchPressures<T>::Zero();
        z[ch] = T(row.predicted_pa + sign * factor * gate * std::sqrt(s));
        estimation::Ekf<T> single, sampled;
        single.reset_to(x0, p0);
        sampled.reset_to(x0, p0);
        EXPECT_EQ(single.fuse(bench, ch, z[ch], T(kSensorSigmaPa), T(gate)).accepted, inside) << factor << " " << sign;
        std::array<estimation::FuseResult, layout::kPressureChannelCount> results{};
        const auto verdict = sampled.fuse_sample(bench, z, std::uint8_t(1u << ch), sigma, T(gate), results,
                                                 estimation::EkfTuning<T>{});
        EXPECT_EQ(verdict.outside_gate_mask, inside ? 0u : 1u << ch) << factor << " " << sign;
      }
    }
  }
}

}  // namespace
}  // namespace hmcl
