// The EKF's process model (estimation/ekf.hpp, "predict"): the covariance
// carried through F = I + Δt·∂f/∂x on the Jacobian's structural pattern, and
// the process noise Q mapped through the flows' incidence on the state. The
// filter's covariance P is named P_ here, as in the class, so the equations
// read the same in both.
#pragma once

#include <array>

#include "hmcl/estimation/ekf_tuning.hpp"
#include "hmcl/model/bench_model.hpp"

namespace hmcl::estimation::process_model {

template <typename T>
constexpr T square(T v) {
  return v * v;
}

// +1: the path's flow enters row r's tank, −1: it leaves it. Plain arrays:
// the unrolled loops below read them as constants.
struct ScaleDirection {
  int rows[model::kStateSize][model::kLiquidPathCount];
};
inline constexpr ScaleDirection kScaleDirection = [] {
  using namespace model;
  ScaleDirection d{};
  for (int i = 0; i < kLiquidPathCount; ++i) {
    d.rows[kLiquidTanks[kLiquidPaths[i].to].liquid_volume][i] = 1;
    d.rows[kLiquidTanks[kLiquidPaths[i].from].liquid_volume][i] = -1;
  }
  return d;
}();

// ∂f/∂x of the filter: the bench's block, and the liquid rows'
// derivatives by the conductance scales: ± each path's flow at c = 1
// (it leaves the path's `from` tank and enters its `to`).
template <typename T>
struct Jacobian {
  model::StateMatrix<T> bench;
  std::array<T, model::kLiquidPathCount> flow_per_scale;
  T operator()(int r, int l) const {
    if (l < model::kStateSize) return bench(r, l);
    const int direction = kScaleDirection.rows[r][l - kFirstParameter];
    const T flow = flow_per_scale[l - kFirstParameter];
    return direction > 0 ? flow : (direction < 0 ? -flow : T(0));
  }
};

// Structural non-zeros of ∂f/∂x, row by row, in column order: the bench's
// (model::kStateJacobianPattern) and each liquid path's scale in the rows
// of the two tanks it joins. The parameter rows are zero (F's row there
// is the identity's).
// Plain arrays, sized to the longest row: the loops below, unrolled 8
// times, then read them as constants.
inline constexpr int kLongestRow = 8;
struct RowPattern {
  int count;
  int columns[kLongestRow];
};
struct Pattern {
  RowPattern rows[kFilterStateSize];
};
inline constexpr Pattern kPattern = [] {
  using namespace model;
  Pattern pattern{};
  RowPattern* rows = pattern.rows;
  for (int r = 0; r < kStateSize; ++r) {
    for (int c = 0; c < kStateSize; ++c) {
      if (kStateJacobianPattern[r].has[c]) rows[r].columns[rows[r].count++] = c;
    }
    for (int i = 0; i < kLiquidPathCount; ++i) {
      if (kScaleDirection.rows[r][i] != 0) rows[r].columns[rows[r].count++] = kFirstParameter + i;
    }
  }
  return pattern;
}();
static_assert([] {
  int longest = 0;
  for (const RowPattern& row : kPattern.rows) longest = row.count > longest ? row.count : longest;
  return longest == kLongestRow;
}(), "the unroll pragmas of propagate_covariance cover the longest row");

// P ← F·P·Fᵀ with F = I + Δt·J, exploiting J's pattern; upper triangle mirrored.
template <typename T, typename Covariance>
void propagate_covariance(Covariance& P_, const Jacobian<T>& jac, T dt_s) {
  constexpr int n = kFilterStateSize;
  // The pattern loops are unrolled so that the pattern becomes constants and
  // the structural zeros cost nothing (on the M7 this halves the step).
  Covariance m;  // F·P
#pragma GCC unroll 10
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      T acc = T(0);
#pragma GCC unroll 8
      for (int e = 0; e < kPattern.rows[r].count; ++e) {
        const int l = kPattern.rows[r].columns[e];
        acc += jac(r, l) * P_(l, c);
      }
      m(r, c) = P_(r, c) + dt_s * acc;
    }
  }
#pragma GCC unroll 10
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i <= j; ++i) {
      T acc = T(0);
#pragma GCC unroll 8
      for (int e = 0; e < kPattern.rows[j].count; ++e) {
        const int l = kPattern.rows[j].columns[e];
        acc += m(i, l) * jac(j, l);
      }
      const T v = m(i, j) + dt_s * acc;
      P_(i, j) = v;
      P_(j, i) = v;
    }
  }
}

// Q = Σ_flows σ²·b·bᵀ, b the flow's incidence on the state (+1 into, −1 out of).
template <typename T, typename Covariance>
void add_process_noise(Covariance& P_, const model::BenchFlows<T>& flows, T dt_s, const EkfTuning<T>& tuning) {
  using namespace model;
  auto transfer = [&](int from, int to, T variance) {  // kBoundary: outside the bench
    if (from >= 0) P_(from, from) += variance;
    if (to >= 0) P_(to, to) += variance;
    if (from >= 0 && to >= 0) {
      P_(from, to) -= variance;
      P_(to, from) -= variance;
    }
  };
  auto gas_variance = [&](int valve) {
    const T f = flows.gas_kg_per_s[valve];
    const T sigma = tuning.gas_flow_relative * (f < T(0) ? -f : f) + tuning.gas_flow_floor_kg_per_s;
    return square(dt_s * sigma);
  };
  for_each_index<kGasValveCount>([&](auto v) {
    constexpr int from = node(kGasValveLinks[v].from).mass, to = node(kGasValveLinks[v].to).mass;
    transfer(from, to, gas_variance(v));
  });
  const T liquid = square(dt_s * tuning.liquid_flow_m3_per_s);
  for_each_index<kLiquidPathCount>([&](auto i) {
    constexpr int from = kLiquidTanks[kLiquidPaths[i].from].liquid_volume;
    constexpr int to = kLiquidTanks[kLiquidPaths[i].to].liquid_volume;
    transfer(from, to, liquid);
  });
  const T drift = square(dt_s * tuning.gas_mass_drift_kg_per_s);
  for_each_index<kMassNodes.size()>([&](auto i) {
    constexpr int m = node(kMassNodes[i]).mass;
    P_(m, m) += drift;
  });
  const T walk = dt_s * square(tuning.path_conductance_walk_per_sqrt_s);
  for (int i = kFirstParameter; i < kFilterStateSize; ++i) P_(i, i) += walk;
}

}  // namespace hmcl::estimation::process_model
