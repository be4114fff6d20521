// The gas balance (docs/control.md §7): a gas space holds m = P·V_gas/RT, P
// its measured pressure and V_gas its volume less the estimated liquid, and
// that mass changes by what its valves pass, g·ΔP each at the conductances
// the step applied (eq. 13–14). A valve that does not do what it was
// commanded (stuck shut or open), a supply that is gone, a leak that
// matters, leaves the mass away from that; a model error of the liquid side
// (a resistance, a heart valve) does not enter it at all.
//
// Judged for the two spaces whose valves the controller drives, Tank 1 and
// the LV cushion. The AO and LA cushions' valves are held while running, and
// their liquid is too weakly seen for their gas volume to be known to the
// few millilitres this needs (1 ml of LA liquid is 0.007 mmHg of head).
//
// Over windows of kWindowPeriods, the residual Δm_measured − Σ g·ΔP·Δt may
// be kGasBalanceRelativeTolerance of the flow the space's valves were
// commanded to pass (the valve map's error, a valve's lag: a map 20 % off
// or a 10 ms lag use at most 0.7 of the allowance on the simulated bench,
// docs/safety.md), plus kGasBalanceNoiseSigmas of the two readings that
// difference the mass.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "hmcl/model/bench_model.hpp"
#include "hmcl/safety/protections.hpp"

namespace hmcl::safety {

inline constexpr int kGasBalanceSpaceCount = 2;
inline constexpr std::array<model::GasNode, kGasBalanceSpaceCount> kGasBalanceSpaces{model::GasNode::balance_tank,
                                                                                     model::GasNode::lv_cushion};
// The pressure channels the balance reads: it runs while all of them are usable.
inline constexpr std::uint8_t kGasBalanceChannelMask = [] {
  unsigned mask = 0;
  for (model::GasNode n : kGasBalanceSpaces) mask |= 1u << model::node(n).pressure;
  return static_cast<std::uint8_t>(mask);
}();
// The protections' table names what the balance reads: these and the LV's
// bottom, whose head gives the liquid under the LV cushion.
static_assert((kGasBalanceChannelMask | channel_bits::bit(layout::kLvPressure)) ==
              spec(Protection::gas_balance).channels);

inline constexpr double kGasBalanceRelativeTolerance = 0.5;
inline constexpr double kGasBalanceNoiseSigmas = 6.0;
// The LV cushion's volume comes from the estimated liquid: the balance runs
// (and restarts its windows) only while the estimator's σ of it is at most
// this. 1 ml of it is ≈ 1.4 mg of gas, a fifth of what the smallest leak the
// balance latches on moves in a window; at start-up, from one noisy head,
// the σ is ≈ 20 ml (docs/control.md §7).
inline constexpr double kGasBalanceMaxLvLiquidSigmaM3 = 1.0e-6;

template <typename T>
struct GasBalance {
  static constexpr int kWindowPeriods = 100;

  std::array<T, kGasBalanceSpaceCount> window_start_mass_kg{};
  std::array<T, kGasBalanceSpaceCount> commanded_kg{};  // Σ net inflow over the window
  std::array<T, kGasBalanceSpaceCount> allowed_kg{};    // Σ what the residual may be, less the noise
  model::GasConductances<T> last_flow_kg_per_s = model::GasConductances<T>::Zero();  // each valve's, last sample
  int periods = -1;           // into the open window; -1: none open (no previous sample)
  std::uint8_t out_mask = 0;  // spaces out of balance at the last window's end (bit n: kGasBalanceSpaces[n])

  void restart() { periods = -1; }

  // One sample: `absolute` the measured pressures (every judged space's
  // channel usable, or restart() instead) and `sigma_pa` their noise,
  // `estimate` the estimator's state (its LV liquid), `applied` the
  // conductances the last step applied. True at the end of a window in
  // which a space was out of balance (out_mask says which).
  bool add(const model::BenchParameters<T>& bench, const model::BenchPressures<T>& absolute,
           const std::array<T, layout::kPressureChannelCount>& sigma_pa, const model::BenchState<T>& estimate,
           const model::GasConductances<T>& applied, T control_period_s) {
    const model::GasConductances<T> flow = applied.cwiseProduct(model::gas_valve_pressure_differences(bench, absolute));
    std::array<T, kGasBalanceSpaceCount> mass{}, volume{};
    static_assert(kGasBalanceSpaces[0] == model::GasNode::balance_tank && kGasBalanceSpaces[1] == model::GasNode::lv_cushion,
                  "the volumes below are Tank 1's and the LV cushion's");
    volume[0] = bench.balance_tank_volume_m3;
    volume[1] = bench.lv.total_volume_m3 - estimate[model::kLvLiquidVolume];
    for (int n = 0; n < kGasBalanceSpaceCount; ++n) {
      mass[n] = absolute[model::node(kGasBalanceSpaces[n]).pressure] * volume[n] / bench.rt();
    }
    bool out = false;
    if (periods >= 0) {
      // The period's flow by the trapezoid rule on its two samples.
      for (int v = 0; v < model::kGasValveCount; ++v) {
        const T passed = T(0.5) * (flow[v] + last_flow_kg_per_s[v]) * control_period_s;
        const model::GasValveLink& link = model::kGasValveLinks[v];
        for (int n = 0; n < kGasBalanceSpaceCount; ++n) {
          const bool into = kGasBalanceSpaces[n] == link.to, from = kGasBalanceSpaces[n] == link.from;
          if (into) commanded_kg[n] += passed;
          if (from) commanded_kg[n] -= passed;
          if (into || from) allowed_kg[n] += T(kGasBalanceRelativeTolerance) * std::abs(passed);
        }
      }
      if (++periods == kWindowPeriods) {
        out_mask = 0;
        for (int n = 0; n < kGasBalanceSpaceCount; ++n) {
          // Two readings difference the mass: √2 σ of one, at this volume.
          const int channel = model::node(kGasBalanceSpaces[n]).pressure;
          const T noise = T(kGasBalanceNoiseSigmas * 1.4142135623730951) * sigma_pa[channel] * volume[n] / bench.rt();
          const T residual = mass[n] - window_start_mass_kg[n] - commanded_kg[n];
          if (!(std::abs(residual) <= allowed_kg[n] + noise)) out_mask = static_cast<std::uint8_t>(out_mask | (1u << n));
        }
        out = out_mask != 0;
        periods = 0;
      }
    } else {
      periods = 0;
    }
    if (periods == 0) {
      window_start_mass_kg = mass;
      commanded_kg = {};
      allowed_kg = {};
    }
    last_flow_kg_per_s = flow;
    return out;
  }
};

}  // namespace hmcl::safety
