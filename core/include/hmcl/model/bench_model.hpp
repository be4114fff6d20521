// The continuous model of the bench in its well-posed form (docs/model.md §2):
//   ṁ_1    = g1(P_c − P_1) − g2(P_1 − P_LV,g) − g4(P_1 − P_LA,g) − g5(P_1 − P_AO,g)
//   ṁ_LV,g = g2(P_1 − P_LV,g) − g3(P_LV,g − P_out)                       (eq. 13–14)
//   ṁ_AO,g = g5(P_1 − P_AO,g) − g7(P_AO,g − P_out)                       (eq. 30–31)
//   ṁ_LA,g = g4(P_1 − P_LA,g) − g6(P_LA,g − P_out)                       (eq. 38–39)
//   V̇_LV   = Q_m − Q_ao,  V̇_AO = Q_ao − Q_sys,  V̇_LA = Q_sys − Q_m       (eq. 23)
// with Q_m = θ_m(P_LA − P_LV)/R_m, Q_ao = θ_ao(P_LV − P_AO)/R_ao and
// Q_sys = (P_AO − P_LA)/R_sys. Pressures follow from the state (model/tank.hpp).
// The liquid right-hand sides sum to zero term by term, so V_LV + V_AO + V_LA
// is an invariant of the flow. The gas terms and the Jacobians' structure
// are generated from the tables of model/bench_topology.hpp.
#pragma once

#include "hmcl/model/bench_parameters.hpp"
#include "hmcl/model/bench_state.hpp"
#include "hmcl/model/heart_valve.hpp"
#include "hmcl/model/tank.hpp"

namespace hmcl::model {

template <typename T>
BenchPressures<T> bench_pressures(const BenchParameters<T>& bench, const BenchState<T>& x) {
  BenchPressures<T> p;
  p[kBalancePressure] = x[kBalanceGasMass] * bench.rt() / bench.balance_tank_volume_m3;
  // All read before any is stored: p might alias the inputs for the compiler.
  std::array<TankPressures<T>, kLiquidTankCount> tanks;
  for_each_index<kLiquidTankCount>([&](auto t) {
    tanks[t] = tank_pressures(bench, bench.tank(t), x[kLiquidTanks[t].gas_mass], x[kLiquidTanks[t].liquid_volume]);
  });
  for_each_index<kLiquidTankCount>([&](auto t) {
    p[kLiquidTanks[t].gas_pressure] = tanks[t].gas_pa;
    p[kLiquidTanks[t].bottom_pressure] = tanks[t].bottom_pa;
  });
  return p;
}

// Σ term(v) over `list`, added in its order, which fixes the rounding; with
// `by_direction` a valve whose flow leaves the node counts negative. `term`
// gets each valve as a std::integral_constant.
template <ValveList list, bool by_direction, typename T, typename Term>
[[gnu::always_inline]] inline T sum_over(Term term) {
  const T first = term(std::integral_constant<int, list.valves[0]>{});
  T sum = by_direction && !list.inflow[0] ? -first : first;
  for_each_index<list.count - 1>([&](auto i) {
    constexpr int k = i + 1;
    const T next = term(std::integral_constant<int, list.valves[k]>{});
    if constexpr (by_direction && !list.inflow[k]) {
      sum = sum - next;
    } else {
      sum = sum + next;
    }
  });
  return sum;
}

// P_c and P_out are parameters; every other node's pressure is measured.
template <typename T>
T gas_node_pressure(const BenchParameters<T>& bench, const BenchPressures<T>& p, GasNode n) {
  if (n == GasNode::compressor) return bench.compressor_pressure_pa;
  if (n == GasNode::atmosphere) return bench.atmospheric_pressure_pa;
  return p[node(n).pressure];
}

// Forward pressure differences across the heart valves, the quantities whose
// sign opens an ideal valve.
template <typename T>
T mitral_forward_pa(const BenchPressures<T>& p) { return p[kLaPressure] - p[kLvPressure]; }
template <typename T>
T aortic_forward_pa(const BenchPressures<T>& p) { return p[kLvPressure] - p[kAoPressure]; }

template <typename T>
HeartValveOpening<T> ideal_valve_openings(const BenchPressures<T>& p) {
  return {ideal_valve_opening(mitral_forward_pa(p)), ideal_valve_opening(aortic_forward_pa(p))};
}

template <typename T>
struct BenchFlows {
  GasConductances<T> gas_kg_per_s;  // valve i: flow from its upstream to its downstream side
  T mitral_m3_per_s;
  T aortic_m3_per_s;
  T systemic_m3_per_s;
};

// The pressure difference that drives each gas valve, upstream minus downstream.
template <typename T>
GasConductances<T> gas_valve_pressure_differences(const BenchParameters<T>& bench,
                                                  const BenchPressures<T>& p) {
  GasConductances<T> dp;
  for_each_index<kGasValveCount>([&](auto v) {
    dp[v] = gas_node_pressure(bench, p, kGasValveLinks[v].from) - gas_node_pressure(bench, p, kGasValveLinks[v].to);
  });
  return dp;
}

template <typename T>
BenchFlows<T> bench_flows(const BenchParameters<T>& bench, const BenchPressures<T>& p,
                          const GasConductances<T>& g, const HeartValveOpening<T>& theta) {
  BenchFlows<T> f;
  f.gas_kg_per_s = g.cwiseProduct(gas_valve_pressure_differences(bench, p));
  f.mitral_m3_per_s = theta.mitral * mitral_forward_pa(p) / bench.mitral_resistance_pa_s_per_m3;
  f.aortic_m3_per_s = theta.aortic * aortic_forward_pa(p) / bench.aortic_resistance_pa_s_per_m3;
  f.systemic_m3_per_s =
      (p[kAoPressure] - p[kLaPressure]) / bench.systemic_resistance_pa_s_per_m3;
  return f;
}

// Mass and volume balances: the right-hand side ẋ = f(x, g, θ).
template <typename T>
BenchState<T> bench_state_rate(const BenchFlows<T>& f) {
  const auto& m = f.gas_kg_per_s;
  BenchState<T> dx;
  // Each mass gains the flows into its node and loses those out (eqs. 12, 14, 31, 39).
  for_each_index<kMassNodes.size()>([&](auto i) {
    constexpr GasNode n = kMassNodes[i];
    dx[node(n).mass] = sum_over<kValvesAtNode[static_cast<int>(n)], true, T>([&](auto v) { return m[v]; });
  });
  dx[kLvLiquidVolume] = f.mitral_m3_per_s - f.aortic_m3_per_s;
  dx[kAoLiquidVolume] = f.aortic_m3_per_s - f.systemic_m3_per_s;
  dx[kLaLiquidVolume] = f.systemic_m3_per_s - f.mitral_m3_per_s;
  return dx;
}

template <typename T>
BenchState<T> bench_state_rate(const BenchParameters<T>& bench, const BenchState<T>& x,
                               const GasConductances<T>& g, const HeartValveOpening<T>& theta) {
  return bench_state_rate(bench_flows(bench, bench_pressures(bench, x), g, theta));
}

// ∂P/∂x: each pressure depends only on its own tank's state.
template <typename T>
StateMatrix<T> pressure_jacobian(const BenchParameters<T>& bench, const BenchState<T>& x) {
  StateMatrix<T> d = StateMatrix<T>::Zero();
  d(kBalancePressure, kBalanceGasMass) = bench.rt() / bench.balance_tank_volume_m3;
  for (int t = 0; t < kLiquidTankCount; ++t) {
    const LiquidTank& tank = kLiquidTanks[t];
    const int m = tank.gas_mass, v = tank.liquid_volume;
    const auto s = tank_sensitivity(bench, bench.tank(t), x[m], x[v]);
    d(tank.gas_pressure, m) = s.gas_per_mass;               // ∂P_g/∂m
    d(tank.gas_pressure, v) = s.gas_per_liquid_volume;      // ∂P_g/∂V
    d(tank.bottom_pressure, m) = s.gas_per_mass;            // ∂P/∂m
    d(tank.bottom_pressure, v) = s.bottom_per_liquid_volume;  // ∂P/∂V
  }
  return d;
}

// Each liquid path's conductance θ/R (the systemic path has no valve).
template <typename T>
std::array<T, kLiquidPathCount> liquid_path_conductances(const BenchParameters<T>& bench,
                                                         const HeartValveOpening<T>& theta) {
  std::array<T, kLiquidPathCount> c;
  c[kMitralPath] = theta.mitral / bench.mitral_resistance_pa_s_per_m3;
  c[kAorticPath] = theta.aortic / bench.aortic_resistance_pa_s_per_m3;
  c[kSystemicPath] = T(1) / bench.systemic_resistance_pa_s_per_m3;
  return c;
}

// Σ of the conductances of the liquid paths that join tank t, in path order.
template <typename T>
[[gnu::always_inline]] inline T liquid_conductance_at(int t, const std::array<T, kLiquidPathCount>& c) {
  T sum{};
  bool first = true;
  for_each_index<kLiquidPathCount>([&](auto i) {
    if (kLiquidPaths[i].from != t && kLiquidPaths[i].to != t) return;
    sum = first ? c[i] : sum + c[i];
    first = false;
  });
  return sum;
}

// ∂f/∂P at fixed conductances and valve openings: f is linear in the pressures.
template <typename T>
StateMatrix<T> rate_pressure_jacobian(const BenchParameters<T>& bench, const GasConductances<T>& g,
                                      const HeartValveOpening<T>& theta) {
  StateMatrix<T> d = StateMatrix<T>::Zero();
  for_each_index<kMassNodes.size()>([&](auto k) {
    constexpr GasNode n = kMassNodes[k];
    constexpr ValveList valves = kValvesAtNode[static_cast<int>(n)];
    const int row = node(n).mass;
    d(row, node(n).pressure) = -sum_over<valves, false, T>([&](auto v) { return g[v]; });
    for (int i = 0; i < valves.count; ++i) {
      const int other = node(far_end(valves, i)).pressure;
      if (other != kBoundary) d(row, other) = g[valves.valves[i]];
    }
  });
  const auto c = liquid_path_conductances(bench, theta);
  for (int t = 0; t < kLiquidTankCount; ++t) {
    const int row = kLiquidTanks[t].liquid_volume;
    d(row, kLiquidTanks[t].bottom_pressure) = -liquid_conductance_at(t, c);
    for (int i = 0; i < kLiquidPathCount; ++i) {
      const LiquidPath& path = kLiquidPaths[i];
      if (path.from == t) d(row, kLiquidTanks[path.to].bottom_pressure) = c[i];
      if (path.to == t) d(row, kLiquidTanks[path.from].bottom_pressure) = c[i];
    }
  }
  return d;
}

// ∂f/∂x = ∂f/∂P · ∂P/∂x, valid within one valve mode (θ fixed).
template <typename T>
StateMatrix<T> bench_state_jacobian(const BenchParameters<T>& bench, const BenchState<T>& x,
                                    const GasConductances<T>& g,
                                    const HeartValveOpening<T>& theta) {
  return rate_pressure_jacobian(bench, g, theta) * pressure_jacobian(bench, x);
}

// The same ∂f/∂x entry by entry: the 34 structural non-zeros
// (kStateJacobianPattern) without the 7×7×7 product (the estimator forms it
// every period; a test pins it to bench_state_jacobian). Entry (row, col) is
// ∂f_row/∂P_k · ∂P_k/∂x_col for the one pressure k of col's tank that the
// row sees: gas rows see gas pressures, liquid rows bottom pressures.
// Always inlined: called out of line, the EKF's step pays ≈ 200 instructions
// more on the target for the returned matrix.
template <typename T>
[[gnu::always_inline]] inline StateMatrix<T> sparse_state_jacobian(const BenchParameters<T>& bench, const BenchState<T>& x,
                                     const GasConductances<T>& g, const HeartValveOpening<T>& theta) {
  // Every input is read before j is written: j might alias them for the compiler.
  std::array<TankSensitivity<T>, kLiquidTankCount> s;
  for_each_index<kLiquidTankCount>([&](auto t) {
    s[t] = tank_sensitivity(bench, bench.tank(t), x[kLiquidTanks[t].gas_mass], x[kLiquidTanks[t].liquid_volume]);
  });
  const T p1 = bench.rt() / bench.balance_tank_volume_m3;  // ∂P1/∂m1
  const GasConductances<T> gv = g;
  const auto c = liquid_path_conductances(bench, theta);
  StateMatrix<T> j = StateMatrix<T>::Zero();
  // ∂f_row/∂P_g(n) = df_dp, through n's gas pressure.
  auto through_gas_pressure = [&](int row, auto n, T df_dp) {
    constexpr int t = tank_with_gas_mass(node(n).mass);
    if constexpr (t == kBoundary) {
      j(row, node(n).mass) = df_dp * p1;  // Tank 1
    } else {
      j(row, kLiquidTanks[t].gas_mass) = df_dp * s[t].gas_per_mass;
      j(row, kLiquidTanks[t].liquid_volume) = df_dp * s[t].gas_per_liquid_volume;
    }
  };
  // A mass: its node's valves from its own gas pressure, each valve's far
  // end from that node's (P_c and P_out are constant).
  for_each_index<kMassNodes.size()>([&](auto k) {
    constexpr GasNode n = kMassNodes[k];
    constexpr ValveList valves = kValvesAtNode[static_cast<int>(n)];
    const int row = node(n).mass;
    through_gas_pressure(row, std::integral_constant<GasNode, n>{},
                         -sum_over<valves, false, T>([&](auto v) { return gv[v]; }));
    for_each_index<valves.count>([&](auto i) {
      constexpr GasNode other = far_end(valves, i);
      if constexpr (node(other).mass != kBoundary) {
        through_gas_pressure(row, std::integral_constant<GasNode, other>{}, gv[valves.valves[i]]);
      }
    });
  });
  // A liquid volume: its bottom pressure against its two neighbours' (eq. 23).
  auto through_bottom_pressure = [&](int row, int t, T df_dp) {
    j(row, kLiquidTanks[t].gas_mass) = df_dp * s[t].gas_per_mass;
    j(row, kLiquidTanks[t].liquid_volume) = df_dp * s[t].bottom_per_liquid_volume;
  };
  for_each_index<kLiquidTankCount>([&](auto t) {
    const int row = kLiquidTanks[t].liquid_volume;
    through_bottom_pressure(row, t, -liquid_conductance_at(t, c));
    for_each_index<kLiquidPathCount>([&](auto i) {
      constexpr LiquidPath path = kLiquidPaths[i];
      if constexpr (path.from == t) through_bottom_pressure(row, path.to, c[i]);
      if constexpr (path.to == t) through_bottom_pressure(row, path.from, c[i]);
    });
  });
  return j;
}

template <typename T>
T total_liquid_volume(const BenchState<T>& x) {
  return x[kLvLiquidVolume] + x[kAoLiquidVolume] + x[kLaLiquidVolume];
}

}  // namespace hmcl::model
