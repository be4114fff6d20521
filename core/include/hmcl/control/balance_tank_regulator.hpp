// Tank 1 pressure loop, eq. 63: choose g1 so that on the Euler model of
// eq. 60 the error contracts, e_P1[k+1] = A_e,P1 · e_P1[k]. Written on the
// gas mass (P1 = m1·R·T/V1, so α1 = RT/V1), and with the draw of every valve
// fed from Tank 1 (model::kBalanceTankDraw: g2, g4, g5, eq. 12 as corrected),
// which is known once the LV and cushion valves of this period are chosen.
#pragma once

#include "hmcl/model/bench_model.hpp"

namespace hmcl::control {

static_assert(model::kBalanceTankDraw.count == 3 && model::kBalanceTankDraw.valves[0] == model::kLvInletValve &&
                  model::kBalanceTankDraw.valves[1] == model::kLaInletValve &&
                  model::kBalanceTankDraw.valves[2] == model::kAoInletValve,
              "supply_conductance's draw is Tank 1's valves of the topology, in valve order");

template <typename T>
T clamp_conductance(T g, T g_max) {
  if (!(g > T(0))) return T(0);  // also maps NaN to closed
  return g < g_max ? g : g_max;
}

template <typename T>
T supply_conductance(const model::BenchParameters<T>& bench, const model::BenchPressures<T>& p,
                     const model::GasConductances<T>& g, T p1_ref_pa, T a_p1, T dt_s, T g1_max) {
  const T p1 = p[model::kBalancePressure];
  // Written out for the compiler (the table walk cost the M7 step a few
  // instructions); pinned to the topology by the static_assert below.
  const T draw = g[model::kLvInletValve] * (p1 - p[model::kLvGasPressure]) +
                 g[model::kLaInletValve] * (p1 - p[model::kLaGasPressure]) +
                 g[model::kAoInletValve] * (p1 - p[model::kAoGasPressure]);
  const T drive = bench.compressor_pressure_pa - p1;
  if (!(drive > T(0))) return T(0);
  const T wanted_p1 = p1_ref_pa - a_p1 * (p1_ref_pa - p1);
  const T mass_rate = (wanted_p1 - p1) * bench.balance_tank_volume_m3 / (bench.rt() * dt_s) + draw;
  return clamp_conductance(mass_rate / drive, g1_max);
}

}  // namespace hmcl::control
