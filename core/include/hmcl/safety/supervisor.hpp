// The safety supervisor runs every control step before outputs are applied.
// Any fault it finds is latched until an explicit clear_faults (and only
// clears if the condition is gone); while latched the valves are held in the
// safe state: the supply and every inlet shut, every vent open but those
// whose tank would take liquid from another (held_vents; which valve is
// which: model/bench_topology.hpp).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "hmcl/model/bench_model.hpp"

namespace hmcl::safety {

// Fault codes: bits of the ValveCommand/Telemetry fault_code word.
namespace faults {
inline constexpr std::uint16_t kOverpressure = 1u << 0;          // a tank above its limit
inline constexpr std::uint16_t kSupplyOverpressure = 1u << 1;    // Tank 1 above its limit
inline constexpr std::uint16_t kSensorMissing = 1u << 2;         // an enabled channel stopped converting / railed
inline constexpr std::uint16_t kSensorImplausible = 1u << 3;     // a channel kept failing the innovation gate, or the model kept disagreeing
inline constexpr std::uint16_t kEstimatorDiverged = 1u << 4;     // EKF state or covariance not physical
inline constexpr std::uint16_t kVolumeOutOfRange = 1u << 5;      // V_LV estimate outside its window
inline constexpr std::uint16_t kOverrun = 1u << 6;               // a step missed its deadline (firmware)
inline constexpr std::uint16_t kLiquidImbalance = 1u << 7;       // the measured heads' total liquid is not the stated fill
inline constexpr std::uint16_t kGasImbalance = 1u << 8;          // a gas space's mass is not what its valves passed
inline constexpr std::uint16_t kUnexpectedReset = 1u << 9;       // the board restarted (watchdog, CPU fault): its latches were lost (firmware)
inline constexpr std::uint16_t kSensorFaults = kSensorMissing | kSensorImplausible | kLiquidImbalance;
// Causes judged on the readings alone, not on the estimator: clear_faults
// keeps one latched until its condition has been gone for a run
// (persisting_causes). The others restart what judges them (the estimator,
// the gas balance) and latch again if still there.
inline constexpr std::uint16_t kPersistentCauses =
    kOverpressure | kSupplyOverpressure | kSensorMissing | kVolumeOutOfRange | kLiquidImbalance;
inline constexpr unsigned kCount = 10;

// Name of fault bit `bit`, or nullptr for a bit the supervisor does not set.
constexpr const char* name(unsigned bit) {
  constexpr const char* kNames[kCount] = {"overpressure",       "supply_overpressure", "sensor_missing",
                                          "sensor_implausible", "estimator_diverged",  "volume_out_of_range",
                                          "overrun",            "liquid_imbalance",    "gas_imbalance",
                                          "unexpected_reset"};
  return bit < kCount ? kNames[bit] : nullptr;
}
}  // namespace faults

template <typename T>
struct SafetyLimits {
  T max_tank_gauge_pa{};      // any LV/AO/LA pressure, gas or bottom
  T max_balance_gauge_pa{};   // Tank 1
  T min_lv_volume_m3{};
  T max_lv_volume_m3{};
  std::uint16_t max_missing_steps = 0;      // consecutive unusable samples of an enabled channel
  std::uint16_t max_rejected_steps = 0;     // consecutive innovation-gate rejections
  T max_fill_error_m3{};                    // the measured heads' total liquid vs the stated fill
  std::uint16_t max_frozen_steps = 0;       // consecutive samples on one ADC code (0: not checked)
};

// A tank's measured head (bottom − gas) may be this far outside [0, full
// tank] (≈ 5σ of two channels' default noise) before it counts as impossible.
inline constexpr double kHeadMarginPa = 533.3;  // 4 mmHg
// The liquid balance allows its mean's own uncertainty times this.
inline constexpr double kLiquidBalanceSigmas = 4.0;

struct SupervisorState {
  std::uint16_t latched = 0;
  std::array<std::uint16_t, layout::kPressureChannelCount> missing_run{};
  std::array<std::uint16_t, layout::kPressureChannelCount> frozen_run{};   // consecutive repeats of one code
  std::array<std::uint16_t, layout::kPressureChannelCount> last_counts{};
  std::array<std::uint16_t, layout::kPressureChannelCount> rejected_run{};
  std::array<std::uint32_t, layout::kPressureChannelCount> rejected_total{};
  std::uint16_t disagreement_run = 0;  // consecutive samples in model disagreement
  std::uint16_t parameter_bound_run = 0;  // consecutive samples with a path conductance scale on a bound
  std::array<std::uint16_t, model::kLiquidTankCount> head_run{};  // consecutive samples with an impossible head
  std::uint8_t implausible_head_mask = 0;  // tanks whose head latched sensor_implausible (bit t: tank t)
  std::uint8_t gas_imbalance_mask = 0;  // gas spaces whose balance latched gas_imbalance (bit n: kGasBalanceSpaces[n])
  std::array<std::uint16_t, faults::kCount> absent_run{};  // consecutive samples without fault bit b's condition
};

// A path resistance estimate held on its bound for this long (1 s at 1 kHz)
// is not a bench the model can describe: two sensors that fail together, or
// a clamp beyond the configured bounds. It latches as estimator_diverged.
inline constexpr std::uint16_t kMaxStepsWithParameterAtBound = 1000;

// What this step observed, for the supervisor to judge.
template <typename T>
struct SupervisorInputs {
  model::BenchPressures<T> measured_gauge_pa;
  std::array<std::uint16_t, layout::kPressureChannelCount> counts{};  // the ADC codes they came from
  std::uint8_t usable_mask = 0;    // channels with a measurement this step
  std::uint8_t railed_mask = 0;    // enabled channels converted at the top code this step (above their range)
  std::uint8_t enabled_mask = 0;   // channels fitted on the bench
  std::uint8_t rejected_mask = 0;  // channels whose innovation was gated out
  // Two or more channels disagreed with the model this sample (estimation/ekf.hpp).
  // A bench change is learned within a few samples; a disagreement that
  // persists is sensors failing together, and latches as implausible.
  bool model_disagreement = false;
  bool parameters_at_bound = false;  // a path conductance scale on a bound (estimation/ekf.hpp)
  bool estimator_healthy = true;
  bool estimating = true;  // false while calibrating: no estimate to judge, only the readings
  T lv_volume_estimate_m3{};
  // The gas balance said its window just ended out (GasBalance, safety/gas_balance.hpp), in these spaces.
  std::uint8_t gas_imbalance_mask = 0;
  // The liquid balance said this sample is out (LiquidBalance, below).
  bool liquid_imbalance = false;
  // Each tank's largest possible head, k_t·V_T (Pa).
  std::array<T, model::kLiquidTankCount> full_head_pa{};
};

// The liquid balance (docs/control.md §9): the three tanks' measured heads,
// Σ_t (P_bottom − P_gas)/k_t, are the liquid in them whatever the bench does
// (the head is hydrostatic), so their mean must be the stated fill. A
// transducer that is off moves one head and with it the total; no model
// error of the estimator's (a valve map that is off, a lag) does. Two windows:
// a fast one (0.5 s) catches a large error at once, a slow one (10 s) a
// small one; each is a running mean until it has its window of samples, an
// exponential one after, and allows safety.max_fill_error plus 4σ of itself.
template <typename T>
struct LiquidBalance {
  static constexpr double kWindowsS[2] = {0.5, 10.0};
  std::array<T, 2> mean_m3{};
  std::uint32_t samples = 0;

  // This sample's total and its σ (from the channels' noise); true when a
  // window is out of balance.
  bool add(T total_m3, T sample_sigma_m3, T stated_m3, T tolerance_m3, T control_period_s) {
    if (samples < 0xFFFF'FFFFu) ++samples;
    const T n = T(samples);
    bool out = false;
    for (int i = 0; i < 2; ++i) {
      const T window = T(kWindowsS[i]) / control_period_s;
      const T weight = n < window ? T(1) / n : T(1) / window;
      mean_m3[i] += weight * (total_m3 - mean_m3[i]);
      const T variance = sample_sigma_m3 * sample_sigma_m3 * (n < window ? weight : weight / (T(2) - weight));
      const T allowed = tolerance_m3 + T(kLiquidBalanceSigmas) * std::sqrt(variance);
      const T error = mean_m3[i] - stated_m3;
      out = out || !(error <= allowed && -error <= allowed);
    }
    return out;
  }
};

// The overpressure limit of channel `ch`: Tank 1's, or the tanks'.
template <typename T>
T pressure_limit_pa(const SafetyLimits<T>& limits, int ch) {
  return ch == model::kBalancePressure ? limits.max_balance_gauge_pa : limits.max_tank_gauge_pa;
}

// A run of consecutive steps with `condition`, saturating at its type's top.
inline void count_run(std::uint16_t& run, bool condition) {
  run = condition ? static_cast<std::uint16_t>(run + (run < 0xFFFF)) : 0;
}

// Channel `ch` is as good as missing: unusable, or frozen on one code, for too long.
template <typename T>
bool channel_missing(const SupervisorState& s, const SafetyLimits<T>& limits, int ch) {
  return s.missing_run[ch] > limits.max_missing_steps ||
         (limits.max_frozen_steps != 0 && s.frozen_run[ch] > limits.max_frozen_steps);
}

// The runs that judge the estimator restart with it (clear_faults): a
// condition still present latches again once its run passes its limit anew.
// The runs on the readings alone (missing, frozen, heads) go on: a channel
// still gone is still missing. The totals are kept.
inline void restart_estimator_runs(SupervisorState& s) {
  s.rejected_run = {};
  s.disagreement_run = 0;
  s.parameter_bound_run = 0;
}

// The latched causes clear_faults must keep: those of kPersistentCauses
// whose condition was present within the last `limits.max_missing_steps`
// samples (the channel has not been good for a run yet).
template <typename T>
std::uint16_t persisting_causes(const SupervisorState& s, const SafetyLimits<T>& limits) {
  std::uint16_t keep = 0;
  for (unsigned b = 0; b < faults::kCount; ++b) {
    const auto bit = static_cast<std::uint16_t>(1u << b);
    if ((faults::kPersistentCauses & bit) && s.absent_run[b] < limits.max_missing_steps) keep |= bit;
  }
  return static_cast<std::uint16_t>(keep & s.latched);
}

template <typename T>
std::uint16_t conditions(SupervisorState& s, const SafetyLimits<T>& limits, const SupervisorInputs<T>& in);

// Conditions present now (not latched), and how long each persistent cause
// has been absent (only those are read: persisting_causes).
template <typename T>
std::uint16_t evaluate(SupervisorState& s, const SafetyLimits<T>& limits, const SupervisorInputs<T>& in) {
  const std::uint16_t now = conditions(s, limits, in);
  for (unsigned b = 0; b < faults::kCount; ++b) {
    if ((faults::kPersistentCauses >> b) & 1u) count_run(s.absent_run[b], ((now >> b) & 1u) == 0);
  }
  return now;
}

template <typename T>
std::uint16_t conditions(SupervisorState& s, const SafetyLimits<T>& limits, const SupervisorInputs<T>& in) {
  std::uint16_t now = 0;
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    const bool enabled = (in.enabled_mask >> ch) & 1u;
    const bool usable = (in.usable_mask >> ch) & 1u;
    const bool rejected = (in.rejected_mask >> ch) & 1u;
    if (!enabled) continue;
    count_run(s.missing_run[ch], !usable);
    // A transducer with noise moves its code every few samples; one that
    // repeats a code for long has stopped (a stuck amplifier, a frozen
    // converter): as good as missing.
    count_run(s.frozen_run[ch], usable && in.counts[ch] == s.last_counts[ch]);
    s.last_counts[ch] = in.counts[ch];
    count_run(s.rejected_run[ch], rejected);
    if (rejected) ++s.rejected_total[ch];
    if (channel_missing(s, limits, ch)) now |= faults::kSensorMissing;
    if (s.rejected_run[ch] > limits.max_rejected_steps) now |= faults::kSensorImplausible;
    // A reading above the limit, or at the top rail: the limit lies below
    // the top of the range (validate()), so a tank that passed the rail
    // within a period, however close the limit is to it, is over the limit
    // (a line open to the supply reads so too; it is also missing).
    const bool railed = (in.railed_mask >> ch) & 1u;
    if ((usable && in.measured_gauge_pa[ch] > pressure_limit_pa(limits, ch)) || railed) {
      now |= ch == model::kBalancePressure ? faults::kSupplyOverpressure : faults::kOverpressure;
    }
  }
  // While calibrating, the procedure judges the readings itself (and names
  // the channel); only overpressure and missing channels are watched.
  if (!in.estimating) return now;
  // Gas and bottom of one tank: the head between them is hydrostatic, so it
  // lies within [0, full tank] whatever the bench does; outside, one of the
  // two transducers is wrong.
  for (int t = 0; t < model::kLiquidTankCount; ++t) {
    const int gas = model::tank_gas_index(t), bottom = model::tank_liquid_index(t);
    const bool both = ((in.usable_mask >> gas) & 1u) && ((in.usable_mask >> bottom) & 1u);
    const T head = in.measured_gauge_pa[bottom] - in.measured_gauge_pa[gas];
    count_run(s.head_run[t], both && !(head >= -T(kHeadMarginPa) && head <= in.full_head_pa[t] + T(kHeadMarginPa)));
    if (s.head_run[t] > limits.max_rejected_steps) {
      now |= faults::kSensorImplausible;
      s.implausible_head_mask = static_cast<std::uint8_t>(s.implausible_head_mask | (1u << t));
    }
  }
  count_run(s.disagreement_run, in.model_disagreement);
  if (s.disagreement_run > limits.max_rejected_steps) now |= faults::kSensorImplausible;
  count_run(s.parameter_bound_run, in.parameters_at_bound);
  if (s.parameter_bound_run > kMaxStepsWithParameterAtBound) now |= faults::kEstimatorDiverged;
  if (!in.estimator_healthy) now |= faults::kEstimatorDiverged;
  const T v = in.lv_volume_estimate_m3;
  if (!(v >= limits.min_lv_volume_m3 && v <= limits.max_lv_volume_m3)) now |= faults::kVolumeOutOfRange;
  if (in.liquid_imbalance) now |= faults::kLiquidImbalance;
  if (in.gas_imbalance_mask != 0) {
    now |= faults::kGasImbalance;
    s.gas_imbalance_mask = static_cast<std::uint8_t>(s.gas_imbalance_mask | in.gas_imbalance_mask);
  }
  return now;
}

// The safe state's ordered venting (docs/control.md §7): the margin m of
// held_vents below. 2 mmHg: ≈ 3σ of the difference of two channels at the
// shipped noise (0.5 mmHg each), so across R_sys a bench at rest holds
// nothing but the odd period, and a vented tank takes liquid from one at
// most m above it, until their bottoms level.
inline constexpr double kVentHoldMarginPa = 266.6;  // 2 mmHg

// Bit v: vent v held shut while a tank that can push liquid into its tank
// (model::kLiquidSources) could: through a heart valve while the source's
// bottom is above the tank's less m (the tank vents only once m above it),
// across R_sys while it is above the tank's plus m. Judged on the measured
// bottom pressures (what drives liquid between tanks), and only while its cushion is above
// atmospheric: venting one at or below it lets air in, which raises the
// tank's pressure (held, a tank that feeds another would draw its cushion
// below atmospheric and stop feeding it); and only while it is below
// `release_gauge_pa` (the step passes Tank 1's limit: a held cushion can
// rise to the pressure of the tank that feeds it, and past what Tank 1 may
// hold only by gas from a stuck inlet, which a vent must then let out). A
// channel not usable this step holds nothing. All three are held only while
// the AO is more than m above the LA, whose liquid then runs into the LA
// until the LA vents. Not inlined: the step and the calibration's share one
// copy (flash), and only the safe state calls it.
template <typename T>
[[gnu::noinline]] std::uint8_t held_vents(const model::BenchPressures<T>& measured_gauge_pa, std::uint8_t usable_mask,
                                          T release_gauge_pa) {
  const auto usable = [&](int ch) { return ((usable_mask >> ch) & 1u) != 0; };
  std::uint8_t held = 0;
  model::for_each_index<model::kGasValveCount>([&](auto v) {
    if constexpr (model::is_vent(v)) {
      constexpr int tank = model::vented_tank(v);
      constexpr int gas = model::tank_gas_index(tank), bottom = model::tank_liquid_index(tank);
      const T cushion = measured_gauge_pa[gas];
      if (!(usable(gas) && usable(bottom) && cushion > T(0) && cushion < release_gauge_pa &&
            measured_gauge_pa[bottom] < release_gauge_pa)) {
        return;
      }
      for (int source = 0; source < model::kLiquidTankCount; ++source) {
        const int source_bottom = model::tank_liquid_index(source);
        // Behind a heart valve the tank vents only once it is the margin
        // above its source, so the valve stays shut while it vents; across
        // R_sys, both ways, within the margin of it (or neither would vent).
        const bool one_way = ((model::kOneWaySources[tank] >> source) & 1u) != 0;
        const T margin = one_way ? -T(kVentHoldMarginPa) : T(kVentHoldMarginPa);
        if (((model::kLiquidSources[tank] >> source) & 1u) && usable(source_bottom) &&
            measured_gauge_pa[source_bottom] > measured_gauge_pa[bottom] + margin) {
          held = static_cast<std::uint8_t>(held | (1u << v));
        }
      }
    }
  });
  return held;
}

// Supply and inlets shut, vents fully open but the `held` ones (bit v: vent v), shut.
template <typename T>
model::GasConductances<T> safe_state_conductances(const model::GasConductances<T>& g_max, std::uint8_t held) {
  model::GasConductances<T> g = model::GasConductances<T>::Zero();
  model::for_each_index<model::kGasValveCount>([&](auto v) {
    if constexpr (model::is_vent(v)) g[v] = ((held >> v) & 1u) ? T(0) : g_max[v];
  });
  return g;
}

using model::is_vent;

}  // namespace hmcl::safety
