// The cushion charge (commands set_ao_cushion_mmhg, set_la_cushion_mmhg,
// docs/control.md §10): the AO
// or LA cushion's gas brought to the mass that gives a target pressure at the
// liquid volume the configuration states for that tank (ekf.prior_liquid_m3:
// a scenario's initial.*_liquid_ml) — how the bench sets its compliance. While
// running, the cushion's inlet (from Tank 1) or vent drives the estimated gas
// mass to that mass with a time constant of kCushionChargeTimeConstantS; the
// charge ends when the mass is within kCushionChargeToleranceMmhg of it.
#pragma once

#include <array>
#include <limits>

#include "hmcl/bench_layout.hpp"
#include "hmcl/control/control_config.hpp"
#include "hmcl/model/bench_model.hpp"
#include "hmcl/model/tank.hpp"
#include "hmcl/units.hpp"

namespace hmcl::control {

inline constexpr float kCushionChargeTimeConstantS = 0.5f;
inline constexpr float kCushionChargeToleranceMmhg = 0.1f;

template <typename T>
struct CushionCharge {
  struct Target {
    bool active = false;
    T gauge_pa{};  // as commanded, at the stated liquid volume
    T gas_mass_kg{};
  };
  // AO (index 0) and LA (index 1).
  std::array<Target, 2> cushions{};

  static constexpr int tank_of(int cushion) { return cushion == 0 ? model::kAoTank : model::kLaTank; }
  static constexpr int inlet_of(int cushion) { return cushion == 0 ? layout::kAoInletValve : layout::kLaInletValve; }
  static constexpr int vent_of(int cushion) { return cushion == 0 ? layout::kAoVentValve : layout::kLaVentValve; }

  // The value a CommandAck reports for `cushion` (0 or 1): the target in
  // effect in mmHg gauge, NaN while it has none (charged, or never set).
  float value_in_effect(int cushion) const {
    const Target& t = cushions[cushion];
    return t.active ? float(units::pa_to_mmhg(t.gauge_pa)) : std::numeric_limits<float>::quiet_NaN();
  }

  // Range-checks `gauge_mmhg` for `cushion`; false (nothing changes) when
  // it is not finite or outside [0, P1 target) and the overpressure limit.
  bool request(const ControlConfig<T>& c, T p1_ref_pa, int cushion, float gauge_mmhg) {
    if (!(gauge_mmhg == gauge_mmhg && gauge_mmhg - gauge_mmhg == 0.0f)) return false;  // NaN, ±∞
    const T gauge_pa = units::mmhg_to_pa(T(gauge_mmhg));
    const T atm = c.bench.atmospheric_pressure_pa;
    if (!(gauge_pa >= T(0) && gauge_pa + atm < p1_ref_pa && gauge_pa < c.safety.max_tank_gauge_pa)) return false;
    const int tank = tank_of(cushion);
    Target& t = cushions[cushion];
    t.gauge_pa = gauge_pa;
    t.gas_mass_kg = model::cushion_gas_mass(c.bench, c.bench.tank(tank), atm + gauge_pa, c.ekf.prior_liquid_m3[tank]);
    t.active = true;
    return true;
  }

  // This period's conductances for g4..g7: `held` (the configuration's)
  // with each charging cushion's inlet or vent set to move its estimated gas
  // mass toward the target. A charge within tolerance ends here.
  model::GasConductances<T> conductances(const ControlConfig<T>& c, const model::BenchState<T>& x,
                                         const model::BenchPressures<T>& absolute_pa,
                                         const model::GasConductances<T>& held, const model::GasConductances<T>& g_max) {
    model::GasConductances<T> g = held;
    const T atm = c.bench.atmospheric_pressure_pa;
    for (int k = 0; k < 2; ++k) {
      Target& t = cushions[k];
      if (!t.active) continue;
      const int tank = tank_of(k);
      const auto& geometry = c.bench.tank(tank);
      const T tolerance_kg = model::cushion_gas_mass(c.bench, geometry, units::mmhg_to_pa(T(kCushionChargeToleranceMmhg)),
                                                     c.ekf.prior_liquid_m3[tank]);
      const T error_kg = t.gas_mass_kg - x[model::tank_gas_index(tank)];
      if (!(error_kg > tolerance_kg || error_kg < -tolerance_kg)) {
        t.active = false;
        continue;
      }
      const T rate = error_kg / T(kCushionChargeTimeConstantS);  // kg/s wanted
      const T gas_pa = absolute_pa[model::tank_gas_index(tank)];
      const T supply_drop = absolute_pa[layout::kBalancePressure] - gas_pa, vent_drop = gas_pa - atm;
      const int inlet = inlet_of(k), vent = vent_of(k);
      g[inlet] = g[vent] = T(0);
      // No drop to drive the flow: the valve stays shut and the charge waits.
      if (rate > T(0) && supply_drop > T(0)) g[inlet] = rate / supply_drop < g_max[inlet] ? rate / supply_drop : g_max[inlet];
      if (rate < T(0) && vent_drop > T(0)) g[vent] = -rate / vent_drop < g_max[vent] ? -rate / vent_drop : g_max[vent];
    }
    return g;
  }
};

}  // namespace hmcl::control
