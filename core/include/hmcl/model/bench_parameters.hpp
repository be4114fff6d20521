// Physical parameters of the bench (SI). The values themselves live in the
// scenario files and the board configuration, not here: see docs/model.md §4.
#pragma once

#include "hmcl/model/bench_topology.hpp"

namespace hmcl::model {

// A rigid tank holding liquid under a gas cushion (LV, AO, LA).
template <typename T>
struct LiquidTankGeometry {
  T total_volume_m3{};   // V_T, gas + liquid
  T cross_section_m2{};  // A, turns liquid volume into head (eq. 20)
};

template <typename T>
struct BenchParameters {
  T gas_constant_j_per_kg_k{};   // R, specific gas constant of the cushion gas (air)
  T temperature_k{};             // T, isothermal (Table 1: 273 + 23 K)
  T liquid_density_kg_per_m3{};  // ρ_l
  T gravity_m_per_s2{};          // G
  T atmospheric_pressure_pa{};   // P_out of eqs. 14, 31, 39
  T compressor_pressure_pa{};    // P_c, absolute
  T balance_tank_volume_m3{};    // V_1 (Tank 1, gas only)
  LiquidTankGeometry<T> lv{}, ao{}, la{};
  // Lumped resistances of each liquid path, valve + pipeline in series
  // (eq. 24 as corrected: resistances in series add).
  T mitral_resistance_pa_s_per_m3{};
  T aortic_resistance_pa_s_per_m3{};
  T systemic_resistance_pa_s_per_m3{};

  // The geometry of tank `id` of kLiquidTanks.
  const LiquidTankGeometry<T>& tank(int id) const { return id == kLvTank ? lv : (id == kAoTank ? ao : la); }

  T rt() const { return gas_constant_j_per_kg_k * temperature_k; }
  // Liquid head per unit volume, ρG/A (Pa/m³).
  T head_per_volume(const LiquidTankGeometry<T>& tank) const {
    return liquid_density_kg_per_m3 * gravity_m_per_s2 / tank.cross_section_m2;
  }
  // The one head the three tanks settle at holding `total_liquid_m3` with
  // every gas space vented (their bottoms are joined): H·Σ_t(1/k_t) = V.
  T common_head_pa(T total_liquid_m3) const {
    T inverse_head_sum = T(0);
    for (int t = 0; t < kLiquidTankCount; ++t) inverse_head_sum += T(1) / head_per_volume(tank(t));
    return total_liquid_m3 / inverse_head_sum;
  }

  template <typename U>
  BenchParameters<U> cast() const {
    auto tank = [](const LiquidTankGeometry<T>& t) {
      return LiquidTankGeometry<U>{U(t.total_volume_m3), U(t.cross_section_m2)};
    };
    return BenchParameters<U>{U(gas_constant_j_per_kg_k), U(temperature_k),
                              U(liquid_density_kg_per_m3), U(gravity_m_per_s2),
                              U(atmospheric_pressure_pa), U(compressor_pressure_pa),
                              U(balance_tank_volume_m3), tank(lv), tank(ao), tank(la),
                              U(mitral_resistance_pa_s_per_m3), U(aortic_resistance_pa_s_per_m3),
                              U(systemic_resistance_pa_s_per_m3)};
  }
};

}  // namespace hmcl::model
