// The default LV controller: a cascade of exact discrete linearisations on
// the Euler model of the full bench (model/discrete_model.hpp), written out
// with its Lyapunov argument in docs/control.md.
//
// From the gas valves to V_LV the relative degree is two: g[k] sets the LV
// gas mass at k+1, hence P_LV[k+1], hence the valve flow over [k+1, k+2]
// and V_LV[k+2]. So at step k, with x[k] estimated:
//  1. volume loop: V[k+1] and the tank pressures at k+1 follow from x[k];
//     the net LV inflow Q* over [k+1, k+2] that gives
//       e_V[k+2] = a_V · e_V[k+1],   e_V = V_ref − V_LV,
//     is Q* = (V_ref[k+2] − a_V·e_V[k+1] − V[k+1]) / Δt.
//  2. valve inversion: the LV pressure that makes the open heart valve pass
//     Q*: filling, P*[k+1] = P_LA[k+1] − R_m·Q*; ejection,
//     P*[k+1] = P_AO[k+1] + R_ao·(−Q*). Which valve is the reference
//     generator's segment, so the choice flips exactly twice per beat. In an
//     isovolumic phase (both valves shut, V_ref flat) the target is the
//     reference's share of the way from P_LA to P_AO instead.
//  3. pressure loop: P_LV[k+1] = P*[k+1] − a_P·e_P[k], e_P = P* − P_LV,
//     fixes the LV gas mass m*[k+1] through the gas law and the head.
//  4. gas valves: ṁ* = (m*[k+1] − m[k])/Δt is delivered by g2 (ṁ* > 0) or
//     g3 (ṁ* < 0) alone, saturated to [0, g_max]; then g1 by eq. 63.
// Unsaturated, with the chosen valve open, the errors z = (e_V[k+1], e_P[k])
// obey z[k+1] = A_e·z[k], A_e = [[a_V, −a_P·Δt/R], [0, a_P]] (R the open
// valve's resistance), eigenvalues a_V and a_P inside the unit circle.
// There is no integrator in the cascade, so saturation cannot wind anything
// up; the path resistances it inverts with are the estimator's (the slow
// memory of the loop, docs/control.md §3).
#pragma once

#include "hmcl/control/balance_tank_regulator.hpp"
#include "hmcl/control/reference_generator.hpp"
#include "hmcl/model/bench_model.hpp"
#include "hmcl/model/tank.hpp"

namespace hmcl::control {

template <typename T>
struct FblGains {
  T a_volume{};    // a_V, |a_V| < 1
  T a_pressure{};  // a_P, |a_P| < 1
  T a_p1{};        // A_e,P1 of eq. 63
};

// What the cascade wants this period, before and after saturation.
template <typename T>
struct FblCommand {
  model::GasConductances<T> conductances = model::GasConductances<T>::Zero();
  T volume_error_next_m3{};    // e_V[k+1]
  T pressure_error_pa{};       // e_P[k]
  T target_lv_pressure_pa{};   // P*[k+1]
  T wanted_lv_gas_rate_kg_per_s{};  // ṁ*
  bool ejecting = false;
  bool lv_valve_saturated = false;
  // Q* asked the open heart valve for flow the wrong way; the target holds
  // the valve at its threshold instead (a saturation of the inversion).
  bool heart_valve_clamped = false;
};

// Memory of the cascade between periods: the LV pressure target it set for now.
template <typename T>
struct FblMemory {
  T target_lv_pressure_pa{};
  bool have_target = false;
};

// What the cascade needs at k+1 that this period's LV valves do not touch:
// V_LV (set by the heart-valve flows over [k, k+1]) and the AO and LA bottom
// pressures (their cushions move only with the held valves g4..g7).
template <typename T>
struct UncontrolledNext {
  T lv_volume_m3;
  T ao_pressure_pa;
  T la_pressure_pa;
};

template <typename T>
UncontrolledNext<T> predict_uncontrolled(const model::BenchParameters<T>& bench, const model::BenchState<T>& x,
                                         const model::BenchPressures<T>& p, const model::GasConductances<T>& cushions,
                                         T dt_s) {
  using namespace model;
  const BenchState<T> rate = bench_state_rate(bench_flows(bench, p, cushions, ideal_valve_openings(p)));
  auto next = [&](int i) { return x[i] + dt_s * rate[i]; };
  return {next(kLvLiquidVolume),
          tank_pressures(bench, bench.ao, next(kAoGasMass), next(kAoLiquidVolume)).bottom_pa,
          tank_pressures(bench, bench.la, next(kLaGasMass), next(kLaLiquidVolume)).bottom_pa};
}

// `p` are the pressures of `x` (the caller has them already).
template <typename T>
FblCommand<T> fbl_command(const model::BenchParameters<T>& bench, const FblGains<T>& gains,
                          const model::GasConductances<T>& g_max, T dt_s, const model::BenchState<T>& x,
                          const model::BenchPressures<T>& p, const model::GasConductances<T>& held,
                          T v_ref_next_m3, T v_ref_after_next_m3, const LvPressureGuide<T>& guide, T p1_ref_pa,
                          FblMemory<T>& memory) {
  using namespace model;
  FblCommand<T> cmd;
  cmd.ejecting = guide.path == LvPath::aortic;

  // 1. Volume loop, on the states at k+1. Only the cushion valves (g4..g7,
  // held by the caller) act on them; g1..g3 of this period do not.
  GasConductances<T> cushions = held;
  cushions[kSupplyValve] = cushions[kLvInletValve] = cushions[kLvVentValve] = T(0);
  const UncontrolledNext<T> next = predict_uncontrolled(bench, x, p, cushions, dt_s);
  const T v_next = next.lv_volume_m3;
  cmd.volume_error_next_m3 = v_ref_next_m3 - v_next;
  const T q_wanted = (v_ref_after_next_m3 - gains.a_volume * cmd.volume_error_next_m3 - v_next) / dt_s;

  // 2. Invert the open heart valve's flow law; a valve passes flow one way only.
  T target;
  if (guide.path == LvPath::aortic) {
    const T out = q_wanted < T(0) ? -q_wanted : T(0);
    target = next.ao_pressure_pa + bench.aortic_resistance_pa_s_per_m3 * out;
    cmd.heart_valve_clamped = !(q_wanted < T(0));
  } else if (guide.path == LvPath::mitral) {
    const T in = q_wanted > T(0) ? q_wanted : T(0);
    target = next.la_pressure_pa - bench.mitral_resistance_pa_s_per_m3 * in;
    cmd.heart_valve_clamped = !(q_wanted > T(0));
  } else {
    // Both valves shut: no flow to ask for, V_LV holds while P_LV moves between them.
    target = next.la_pressure_pa + guide.aortic_share * (next.ao_pressure_pa - next.la_pressure_pa);
  }
  cmd.target_lv_pressure_pa = target;

  // 3. Pressure loop: e_P[k] against the target set for now one period ago.
  const T now_target = memory.have_target ? memory.target_lv_pressure_pa : p[kLvPressure];
  cmd.pressure_error_pa = now_target - p[kLvPressure];
  const T wanted_lv_pa = target - gains.a_pressure * cmd.pressure_error_pa;
  memory.target_lv_pressure_pa = target;
  memory.have_target = true;
  const T wanted_gas_pa = wanted_lv_pa - bench.head_per_volume(bench.lv) * v_next;
  const T wanted_mass = cushion_gas_mass(bench, bench.lv, wanted_gas_pa, v_next);
  const T mass_rate = (wanted_mass - x[kLvGasMass]) / dt_s;
  cmd.wanted_lv_gas_rate_kg_per_s = mass_rate;

  // 4. One valve at a time: pressurise from Tank 1 or vent to atmosphere.
  auto& g = cmd.conductances;
  g = cushions;
  const T inlet_drop = p[kBalancePressure] - p[kLvGasPressure];
  const T vent_drop = p[kLvGasPressure] - bench.atmospheric_pressure_pa;
  // A valve with no pressure drop the right way cannot help: it stays shut.
  if (mass_rate > T(0)) {
    const T wanted = inlet_drop > T(0) ? mass_rate / inlet_drop : T(0);
    g[kLvInletValve] = clamp_conductance(wanted, g_max[kLvInletValve]);
    cmd.lv_valve_saturated = !(inlet_drop > T(0)) || !(wanted < g_max[kLvInletValve]);
  } else if (mass_rate < T(0)) {
    const T wanted = vent_drop > T(0) ? -mass_rate / vent_drop : T(0);
    g[kLvVentValve] = clamp_conductance(wanted, g_max[kLvVentValve]);
    cmd.lv_valve_saturated = !(vent_drop > T(0)) || !(wanted < g_max[kLvVentValve]);
  }
  g[kSupplyValve] = supply_conductance(bench, p, g, p1_ref_pa, gains.a_p1, dt_s, g_max[kSupplyValve]);
  return cmd;
}

template <typename T>
FblCommand<T> fbl_command(const model::BenchParameters<T>& bench, const FblGains<T>& gains,
                          const model::GasConductances<T>& g_max, T dt_s, const model::BenchState<T>& x,
                          const model::GasConductances<T>& held, T v_ref_next_m3, T v_ref_after_next_m3,
                          const LvPressureGuide<T>& guide, T p1_ref_pa, FblMemory<T>& memory) {
  return fbl_command(bench, gains, g_max, dt_s, x, model::bench_pressures(bench, x), held, v_ref_next_m3,
                     v_ref_after_next_m3, guide, p1_ref_pa, memory);
}

// The closed-loop error matrix A_e of the cascade for the open valve of
// resistance R, and a quadratic Lyapunov function common to both valves.
template <typename T>
struct FblErrorDynamics {
  T a11, a12, a22;  // A_e = [[a11, a12], [0, a22]]
};

template <typename T>
FblErrorDynamics<T> fbl_error_dynamics(const FblGains<T>& gains, T dt_s, T open_valve_resistance) {
  return {gains.a_volume, -gains.a_pressure * dt_s / open_valve_resistance, gains.a_pressure};
}

// L(z) = e_V² + w·e_P² with w = 2·b²/((1 − a_V²)(1 − a_P²)), b = a_P·Δt/R_min:
// for any |b'| ≤ b, A_eᵀ·W·A_e − W is negative definite, so L decreases in
// every unsaturated step whichever heart valve is open (docs/control.md).
template <typename T>
T fbl_lyapunov_weight(const FblGains<T>& gains, T dt_s, T smallest_valve_resistance) {
  const T b = gains.a_pressure * dt_s / smallest_valve_resistance;
  return T(2) * b * b / ((T(1) - gains.a_volume * gains.a_volume) * (T(1) - gains.a_pressure * gains.a_pressure));
}

template <typename T>
T fbl_lyapunov(T weight, T volume_error_m3, T pressure_error_pa) {
  return volume_error_m3 * volume_error_m3 + weight * pressure_error_pa * pressure_error_pa;
}

}  // namespace hmcl::control
