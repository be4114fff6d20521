// Tank 1 pressure loop, eq. 63: choose g1 so that on the Euler model of
// eq. 60 the error contracts, e_P1[k+1] = A_e,P1 · e_P1[k]. Written on the
// gas mass (P1 = m1·R·T/V1, so α1 = RT/V1), and with the draw of every valve
// fed from Tank 1 (model::kBalanceTankDraw: g2, g4, g5, eq. 12 as corrected),
// which is known once the LV and cushion valves of this period are chosen.
#pragma once

#include "hmcl/model/bench_model.hpp"

namespace hmcl::control {

template <typename T>
T clamp_conductance(T g, T g_max) {
  if (!(g > T(0))) return T(0);  // also maps NaN to closed
  return g < g_max ? g : g_max;
}

template <typename T>
T supply_conductance(const model::BenchParameters<T>& bench, const model::BenchPressures<T>& p,
                     const model::GasConductances<T>& g, T p1_ref_pa, T a_p1, T dt_s, T g1_max) {
  const T p1 = p[model::kBalancePressure];
  const T draw = model::sum_over<model::kBalanceTankDraw, false, T>([&](auto v) {
    return g[v] * (p1 - p[model::node(model::kGasValveLinks[v].to).pressure]);
  });
  const T drive = bench.compressor_pressure_pa - p1;
  if (!(drive > T(0))) return T(0);
  const T wanted_p1 = p1_ref_pa - a_p1 * (p1_ref_pa - p1);
  const T mass_rate = (wanted_p1 - p1) * bench.balance_tank_volume_m3 / (bench.rt() * dt_s) + draw;
  return clamp_conductance(mass_rate / drive, g1_max);
}

}  // namespace hmcl::control
