// Extended Kalman filter of the bench on its own discrete model.
//
// State: the model's well-posed state x = [m1, m_LV, V_LV, m_AO, V_AO, m_LA, V_LA]
// (model/bench_state.hpp), augmented with the three liquid paths' conductance
// scales c = [c_m, c_ao, c_sys] (configured resistance / actual resistance,
// random walks with bounds; docs/control.md §6): a clamp turned on a tube is
// learned from the pressures instead of read as a sensor fault. The seven
// pressures are the outputs h(x), which do not depend on c. This is
// what lets the filter see V_LV: a millilitre of liquid is only 0.037 mmHg of
// head, but with the gas mass tracked from the known valve flows the gas law
// P_g = m·R·T/(V_T − V) turns it into ≈ 4 mmHg of cushion pressure.
//
//   predict:  x⁻ = x + Δt·f(x, g),     P⁻ = F·P·Fᵀ + Q,   F = I + Δt·∂f/∂x
//   fuse i:   ν = z_i − h_i(x⁻),  S = H_i P⁻ H_iᵀ + r_i,  K = P⁻H_iᵀ/S,
//             x = x⁻ + K·ν,       P = (I − K·H_i)·P⁻·(I − K·H_i)ᵀ + r_i·K·Kᵀ   (Joseph)
// Measurements are fused one channel at a time (as PX4's EKF2 does), each
// H_i has at most two non-zeros (a tank's gas mass and liquid volume), and
// ∂f/∂x = ∂f/∂P·∂P/∂x is formed from its sparse factors, so no dense 7×7
// product is ever computed. Q maps independent flow errors through the same
// incidence as the model: a liquid flow error moves volume from one tank to
// another, so the filter keeps the total liquid exactly as the model does.
//
// The filter is this class; its tuning and state numbering are
// ekf_tuning.hpp's, its process model (F·P·Fᵀ on the Jacobian's pattern, Q)
// ekf_process_model.hpp's; the fusion of each channel is here.
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/estimation/ekf_process_model.hpp"
#include "hmcl/estimation/ekf_tuning.hpp"
#include "hmcl/model/bench_model.hpp"
#include "hmcl/model/tank.hpp"

namespace hmcl::estimation {

template <typename T>
class Ekf {
 public:
  using State = model::BenchState<T>;
  using Covariance = model::StateMatrix<T>;
  using FilterState = Eigen::Matrix<T, kFilterStateSize, 1>;
  using FilterCovariance = Eigen::Matrix<T, kFilterStateSize, kFilterStateSize>;

  // x from the first frame: each tank's liquid from its head, its gas mass
  // from the gas law; P from the measurement noise through that map.
  void initialize(const model::BenchParameters<T>& bench, const model::BenchPressures<T>& absolute_pa,
                  std::uint8_t usable_mask, const std::array<T, layout::kPressureChannelCount>& sigma_pa,
                  const EkfTuning<T>& tuning) {
    using namespace model;
    x_.setZero();
    P_.setZero();
    for (int i = kFirstParameter; i < kFilterStateSize; ++i) {
      x_[i] = T(1);
      P_(i, i) = path_conductance_prior_variance(tuning);
    }
    const T rt = bench.rt();
    auto usable = [&](int ch) { return ((usable_mask >> ch) & 1u) != 0; };
    const T p1 = usable(kBalancePressure) ? absolute_pa[kBalancePressure] : bench.atmospheric_pressure_pa;
    // A channel not read: σ 10⁵ Pa (750 mmHg), "anything the bench can hold".
    const T unknown_sigma_pa = T(1e5);
    const T p1_sigma = usable(kBalancePressure) ? sigma_pa[kBalancePressure] : unknown_sigma_pa;
    x_[kBalanceGasMass] = p1 * bench.balance_tank_volume_m3 / rt;
    P_(kBalanceGasMass, kBalanceGasMass) = square(p1_sigma * bench.balance_tank_volume_m3 / rt);

    const LiquidTankGeometry<T>* tanks[kLiquidTankCount] = {&bench.tank(0), &bench.tank(1), &bench.tank(2)};
    for (int t = 0; t < kLiquidTankCount; ++t) {
      // The gas (bottom) channel and the mass (liquid) state share a number.
      const int gas = tank_gas_index(t), bottom = tank_liquid_index(t);
      const LiquidTankGeometry<T>& tank = *tanks[t];
      const T k = bench.head_per_volume(tank);
      T volume = tuning.prior_liquid_m3[t];
      T var_volume = square(tuning.prior_liquid_sigma_m3);
      T dv_dgas = T(0);  // ∂V/∂P_g of the estimate (when V comes from the head)
      if (usable(gas) && usable(bottom)) {
        volume = (absolute_pa[bottom] - absolute_pa[gas]) / k;
        dv_dgas = -T(1) / k;
        var_volume = (square(sigma_pa[gas]) + square(sigma_pa[bottom])) / (k * k);
      }
      const T lo = T(0.02) * tank.total_volume_m3, hi = T(0.98) * tank.total_volume_m3;
      volume = volume < lo ? lo : (volume > hi ? hi : volume);
      T gas_pa = bench.atmospheric_pressure_pa;
      T var_gas = square(unknown_sigma_pa);
      // Without a gas reading, P_g = P_b − k·V: it then moves with V too.
      const bool gas_from_bottom = !usable(gas) && usable(bottom);
      if (usable(gas)) {
        gas_pa = absolute_pa[gas];
        var_gas = square(sigma_pa[gas]);
      } else if (gas_from_bottom) {
        gas_pa = absolute_pa[bottom] - k * volume;
        var_gas = square(sigma_pa[bottom]);
      }
      const T gas_volume = tank.total_volume_m3 - volume;
      x_[bottom] = volume;
      x_[gas] = gas_pa * gas_volume / rt;
      // m = P_g·(V_T − V)/RT: δm = (V_g/RT)·δP_g − (P_g/RT)·δV.
      const T dm_dp = gas_volume / rt, dm_dv = -gas_pa / rt;
      if (dv_dgas != T(0)) {
        // V and m both move with the gas reading; the bottom reading only moves V.
        const T var_bottom = square(sigma_pa[bottom]);
        const T dv_dbottom = T(1) / k;
        const T dm_dgas = dm_dp + dm_dv * dv_dgas, dm_dbottom = dm_dv * dv_dbottom;
        P_(bottom, bottom) = dv_dgas * dv_dgas * var_gas + dv_dbottom * dv_dbottom * var_bottom;
        P_(gas, gas) = dm_dgas * dm_dgas * var_gas + dm_dbottom * dm_dbottom * var_bottom;
        P_(gas, bottom) = P_(bottom, gas) = dm_dgas * dv_dgas * var_gas + dm_dbottom * dv_dbottom * var_bottom;
      } else {
        const T dm_dv_total = gas_from_bottom ? dm_dv - k * dm_dp : dm_dv;
        P_(bottom, bottom) = var_volume;
        P_(gas, gas) = dm_dp * dm_dp * var_gas + dm_dv_total * dm_dv_total * var_volume;
        P_(gas, bottom) = P_(bottom, gas) = dm_dv_total * var_volume;
      }
    }
    initialized_ = true;
    covariance_lost_ = false;
  }

  //   c⁻ = c (random walks); the liquid rows of F gain ∂V̇/∂c = ± the path's
  //   flow at c = 1, since Q = c·θ·ΔP/R_configured is linear in c.
  void predict(const model::BenchParameters<T>& bench, const model::GasConductances<T>& g, T dt_s,
               const EkfTuning<T>& tuning) {
    using namespace model;
    const BenchParameters<T> b = estimated_bench(bench);
    const State x = state();
    const BenchPressures<T> p = bench_pressures(b, x);
    const HeartValveOpening<T> theta = ideal_valve_openings(p);
    const BenchFlows<T> flows = bench_flows(b, p, g, theta);
    process_model::Jacobian<T> jac;
    jac.bench = sparse_state_jacobian(b, x, g, theta);
    jac.flow_per_scale[kMitralPath] = theta.mitral * mitral_forward_pa(p) / bench.mitral_resistance_pa_s_per_m3;
    jac.flow_per_scale[kAorticPath] = theta.aortic * aortic_forward_pa(p) / bench.aortic_resistance_pa_s_per_m3;
    jac.flow_per_scale[kSystemicPath] = (p[kAoPressure] - p[kLaPressure]) / bench.systemic_resistance_pa_s_per_m3;
    x_.template head<kStateSize>() += dt_s * bench_state_rate(flows);
    process_model::propagate_covariance(P_, jac, dt_s);
    process_model::add_process_noise(P_, flows, dt_s, tuning);
  }

  // The bench with the estimated path resistances R_configured / c.
  model::BenchParameters<T> estimated_bench(const model::BenchParameters<T>& configured) const {
    model::BenchParameters<T> b = configured;
    b.mitral_resistance_pa_s_per_m3 = configured.mitral_resistance_pa_s_per_m3 / x_[kMitralConductanceScale];
    b.aortic_resistance_pa_s_per_m3 = configured.aortic_resistance_pa_s_per_m3 / x_[kAorticConductanceScale];
    b.systemic_resistance_pa_s_per_m3 = configured.systemic_resistance_pa_s_per_m3 / x_[kSystemicConductanceScale];
    return b;
  }

  // h_i(x) and its Jacobian row, which has at most two non-zeros: columns
  // a and b (b < 0 for P1, which depends on m1 alone).
  struct MeasurementRow {
    int a = 0, b = -1;
    T h_a{}, h_b{};
    T predicted_pa{};
  };

  static MeasurementRow measurement_row(const model::BenchParameters<T>& bench, const State& x, int channel) {
    using namespace model;
    MeasurementRow row;
    if (channel == kBalancePressure) {
      row.h_a = bench.rt() / bench.balance_tank_volume_m3;
      row.predicted_pa = x[kBalanceGasMass] * row.h_a;
      return row;
    }
    int tank = 0;
    while (kLiquidTanks[tank].gas_pressure != channel && kLiquidTanks[tank].bottom_pressure != channel) ++tank;
    row.a = kLiquidTanks[tank].gas_mass;
    row.b = kLiquidTanks[tank].liquid_volume;
    const LiquidTankGeometry<T>& geometry = bench.tank(tank);
    const auto s = tank_sensitivity(bench, geometry, x[row.a], x[row.b]);
    const auto pressures = tank_pressures(bench, geometry, x[row.a], x[row.b]);
    const bool bottom = channel == kLiquidTanks[tank].bottom_pressure;
    row.h_a = s.gas_per_mass;
    row.h_b = bottom ? s.bottom_per_liquid_volume : s.gas_per_liquid_volume;
    row.predicted_pa = bottom ? pressures.bottom_pa : pressures.gas_pa;
    return row;
  }

  // Fuses one pressure channel (absolute Pa), linearised at the present
  // state. Rejects innovations beyond the gate.
  FuseResult fuse(const model::BenchParameters<T>& bench, int channel, T measured_abs_pa, T sigma_pa,
                  T gate_sigma) {
    if (channel < 0 || channel >= layout::kPressureChannelCount) return {};
    return fuse_row(measurement_row(bench, state(), channel), measured_abs_pa, sigma_pa, gate_sigma);
  }

  // Fuses every usable channel of one sample in turn, all linearised at the
  // predicted state, as a batch update with diagonal R would be: h and H are
  // formed once, and each later channel's prediction follows the state by
  // H·Δx. `results[ch]` is left untouched for a channel not in `usable_mask`.
  //
  // Before fusing, every channel's innovation is judged at the prior. One
  // channel beyond the gate while the others agree with the model is a
  // sensor to distrust: it is rejected (and the supervisor counts it). Two
  // or more at once is the model disagreeing with the bench — a clamp turned
  // on a tube, a valve that lags its command: the path conductance scales
  // get back their prior variance so that they can move, and the sample is
  // fused with the gate widened tuning.disagreement_gate_factor times. Only finite
  // innovations of the tanks' six channels count (P1 lies on no liquid
  // path). A bench change is learned within a few samples; the supervisor
  // latches a disagreement that persists (docs/control.md §6).
  SampleVerdict fuse_sample(const model::BenchParameters<T>& bench, const model::BenchPressures<T>& measured_abs_pa,
                            std::uint8_t usable_mask, const std::array<T, layout::kPressureChannelCount>& sigma_pa,
                            T gate_sigma, std::array<FuseResult, layout::kPressureChannelCount>& results,
                            const EkfTuning<T>& tuning) {
    using namespace model;
    const FilterState prior = x_;
    std::array<MeasurementRow, kPressureChannelCount> rows;
    rows[kBalancePressure] = measurement_row(bench, state(), kBalancePressure);
    for (int t = 0; t < kLiquidTankCount; ++t) {
      const LiquidTank& tank = kLiquidTanks[t];
      const int m = tank.gas_mass, v = tank.liquid_volume;
      const auto sens = tank_sensitivity(bench, bench.tank(t), x_[m], x_[v]);
      const auto p = tank_pressures(bench, bench.tank(t), x_[m], x_[v]);
      rows[tank.gas_pressure] = {m, v, sens.gas_per_mass, sens.gas_per_liquid_volume, p.gas_pa};
      rows[tank.bottom_pressure] = {m, v, sens.gas_per_mass, sens.bottom_per_liquid_volume, p.bottom_pa};
    }
    SampleVerdict verdict;
    int outside = 0;  // finite tank-channel innovations beyond the gate
    for (int ch = 0; ch < kPressureChannelCount; ++ch) {
      if (!((usable_mask >> ch) & 1u)) continue;
      const MeasurementRow& row = rows[ch];
      const int b = row.b >= 0 ? row.b : row.a;
      const T h_b = row.b >= 0 ? row.h_b : T(0);
      const T s = row.h_a * row.h_a * P_(row.a, row.a) + T(2) * row.h_a * h_b * P_(row.a, b) +
                  h_b * h_b * P_(b, b) + sigma_pa[ch] * sigma_pa[ch];
      const T innovation = measured_abs_pa[ch] - row.predicted_pa;
      if (!(innovation * innovation <= gate_sigma * gate_sigma * s)) {
        verdict.outside_gate_mask = static_cast<std::uint8_t>(verdict.outside_gate_mask | (1u << ch));
        const bool finite = innovation - innovation == T(0);
        if (ch != kBalancePressure && finite) ++outside;
      }
    }
    verdict.model_disagreement = outside >= 2;
    if (verdict.model_disagreement) release_parameters(tuning);
    const T gate = verdict.model_disagreement ? tuning.disagreement_gate_factor * gate_sigma : gate_sigma;
    for (int ch = 0; ch < kPressureChannelCount; ++ch) {
      if (!((usable_mask >> ch) & 1u)) continue;
      MeasurementRow row = rows[ch];
      row.predicted_pa += row.h_a * (x_[row.a] - prior[row.a]);
      if (row.b >= 0) row.predicted_pa += row.h_b * (x_[row.b] - prior[row.b]);
      results[ch] = fuse_row(row, measured_abs_pa[ch], sigma_pa[ch], gate);
    }
    hold_parameters_in_bounds(tuning);
    return verdict;
  }

  // The 7-channel form without a tuning: no parameter release, no bounds
  // (tests of the bench block alone).
  void fuse_sample(const model::BenchParameters<T>& bench, const model::BenchPressures<T>& measured_abs_pa,
                   std::uint8_t usable_mask, const std::array<T, layout::kPressureChannelCount>& sigma_pa,
                   T gate_sigma, std::array<FuseResult, layout::kPressureChannelCount>& results) {
    (void)fuse_sample(bench, measured_abs_pa, usable_mask, sigma_pa, gate_sigma, results, EkfTuning<T>{});
  }

  // P1's row has one non-zero; as (a, h_a) plus (a, 0) it takes the same
  // branch-free path and the same values.
  [[gnu::always_inline]] inline FuseResult fuse_row(const MeasurementRow& row, T measured_abs_pa, T sigma_pa,
                                                   T gate_sigma) {
    constexpr int kStateSize = kFilterStateSize;
    const int a = row.a, b = row.b >= 0 ? row.b : row.a;
    const T h_a = row.h_a, h_b = row.b >= 0 ? row.h_b : T(0), predicted = row.predicted_pa;
    const T r = sigma_pa * sigma_pa;
    FilterState u;  // P·Hᵀ
#pragma GCC unroll 10
    for (int i = 0; i < kStateSize; ++i) u[i] = P_(i, a) * h_a + P_(i, b) * h_b;
    const T s = h_a * u[a] + h_b * u[b] + r;
    const T innovation = measured_abs_pa - predicted;
    FuseResult result;
    const T nis = innovation * innovation / s;
    if constexpr (sizeof(T) > sizeof(float)) {
      result.normalized_innovation_squared = static_cast<float>(nis < T(3.0e38f) ? nis : T(3.0e38f));
    } else {
      result.normalized_innovation_squared = nis;
    }
    // H·P·Hᵀ < 0: P is no longer a covariance, every innovation fails the
    // gate, and it would read as an implausible sensor; it is the filter.
    if (!(s >= r)) {
      covariance_lost_ = true;
      return result;
    }
    if (!(innovation * innovation <= gate_sigma * gate_sigma * s)) return result;  // also rejects NaN and ±inf
    const FilterState k = u / s;
    x_ += k * innovation;
    // Joseph form: A = (I − K·H)·P, then P = A·(I − K·H)ᵀ + r·K·Kᵀ, i.e.
    //   P_ij = A_ij + c_i·K_j   with A_ij = P_ij − K_i·u_j,  c = r·K − A·Hᵀ.
    // For the exact optimal gain c is zero (A·Hᵀ = u − K(s − r) = r·K); in
    // floating point it carries the gain's rounding, which is what the Joseph
    // form is there to absorb. Only A's columns a and b (for A·Hᵀ) and its
    // upper triangle are formed.
    FilterState c;
#pragma GCC unroll 10
    for (int i = 0; i < kStateSize; ++i) {
      c[i] = r * k[i] - ((P_(i, a) - k[i] * u[a]) * h_a + (P_(i, b) - k[i] * u[b]) * h_b);
    }
    // Row by row, each upper entry is read before it is written; the mirrored
    // lower entries written along the way are never read again.
#pragma GCC unroll 10
    for (int i = 0; i < kStateSize; ++i) {
#pragma GCC unroll 10
      for (int j = i; j < kStateSize; ++j) {
        const T v = (P_(i, j) - k[i] * u[j]) + c[i] * k[j];
        P_(i, j) = v;
        P_(j, i) = v;
      }
    }
    result.accepted = true;
    return result;
  }

  // Starts the filter from a given estimate (tests, replay from a snapshot):
  // the bench block as given, the path conductance scales at 1 and known.
  void reset_to(const State& x, const Covariance& covariance) {
    x_.setZero();
    P_.setZero();
    x_.template head<model::kStateSize>() = x;
    P_.template topLeftCorner<model::kStateSize, model::kStateSize>() = covariance;
    for (int i = kFirstParameter; i < kFilterStateSize; ++i) x_[i] = T(1);
    initialized_ = true;
    covariance_lost_ = false;
  }
  void reset_to(const FilterState& x, const FilterCovariance& covariance) {
    x_ = x;
    P_ = covariance;
    initialized_ = true;
    covariance_lost_ = false;
  }

  bool initialized() const { return initialized_; }
  // A conductance scale sat on one of its bounds after the last fusion: the
  // bench asks for more than the model can explain, or its sensors lie.
  bool parameters_at_bound() const { return at_bound_; }
  // The bench's seven states, and their covariance.
  State state() const { return x_.template head<model::kStateSize>(); }
  Covariance covariance() const { return P_.template topLeftCorner<model::kStateSize, model::kStateSize>(); }
  const FilterState& filter_state() const { return x_; }
  const FilterCovariance& filter_covariance() const { return P_; }

  // Finite state, positive and finite variances (P still a covariance), and
  // volumes inside their tanks.
  bool healthy(const model::BenchParameters<T>& bench) const {
    if (covariance_lost_) return false;
    for (int i = 0; i < kFilterStateSize; ++i) {
      // x − x is 0 for a finite x, NaN for ±inf and NaN. A parameter known
      // exactly (σ 0, tests) is a variance of zero, not a lost covariance.
      const bool may_be_exact = i >= model::kStateSize;
      if (!(P_(i, i) > T(0) || (may_be_exact && P_(i, i) == T(0))) || !(P_(i, i) < T(1e30)) ||
          !(x_[i] - x_[i] == T(0))) {
        return false;
      }
    }
    const model::LiquidTankGeometry<T>* tanks[model::kLiquidTankCount] = {&bench.tank(0), &bench.tank(1),
                                                                          &bench.tank(2)};
    for (int t = 0; t < model::kLiquidTankCount; ++t) {
      const T v = x_[model::tank_liquid_index(t)];
      if (!(v > T(0) && v < tanks[t]->total_volume_m3) || !(x_[model::tank_gas_index(t)] > T(0))) return false;
    }
    return x_[model::kBalanceGasMass] > T(0);
  }

 private:
  static T square(T v) { return v * v; }

  // A model disagreement: the scales may have moved; their variances are
  // raised back to the prior. Only the diagonal grows (P + D with D ⪰ 0), so
  // P stays positive definite and keeps the correlations through which this
  // very sample moves the scales.
  void release_parameters(const EkfTuning<T>& tuning) {
    for (int i = kFirstParameter; i < kFilterStateSize; ++i) {
      const T prior = path_conductance_prior_variance(tuning);
      if (P_(i, i) < prior) P_(i, i) = prior;
    }
  }

  void hold_parameters_in_bounds(const EkfTuning<T>& tuning) {
    at_bound_ = false;
    if (!(tuning.path_conductance_max > tuning.path_conductance_min)) return;  // unbounded
    for (int i = kFirstParameter; i < kFilterStateSize; ++i) {
      if (!(x_[i] > tuning.path_conductance_min)) x_[i] = tuning.path_conductance_min;
      if (!(x_[i] < tuning.path_conductance_max)) x_[i] = tuning.path_conductance_max;
      at_bound_ = at_bound_ || x_[i] == tuning.path_conductance_min || x_[i] == tuning.path_conductance_max;
    }
  }

  FilterState x_ = FilterState::Zero();
  FilterCovariance P_ = FilterCovariance::Zero();
  bool initialized_ = false;
  bool covariance_lost_ = false;
  bool at_bound_ = false;
};

}  // namespace hmcl::estimation
