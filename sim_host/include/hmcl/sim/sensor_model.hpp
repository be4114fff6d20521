// The seven pressure transducers as the ADC sees them, each like a real one
// (docs/control.md §9): its reading is
//   (1 + span_error) · P_gauge + offset + drift · t + noise,
// the noise seeded Gaussian, quantised by an N-bit ADC over the sensor's
// range and clipped at its ends. The controller is told none of these
// errors. A disabled channel reads 0 and is flagged invalid.
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "hmcl/model/bench_state.hpp"
#include "hmcl/sim/scenario.hpp"

namespace hmcl::sim {

struct AdcSample {
  std::array<std::uint16_t, layout::kPressureChannelCount> counts{};
  std::uint8_t valid_mask = 0;  // bit i: channel i present
};

class SensorModel {
 public:
  SensorModel(const SensorSettings& settings, double atmospheric_pressure_pa, std::uint64_t seed);

  // The sample at t_s seconds since the transducers were switched on (the
  // clock of their drift).
  AdcSample sample(const model::BenchPressures<double>& absolute_pa, double t_s);
  // A transducer's offset changes (a scenario event: a sensor that fails).
  void set_bias_mmhg(int channel, double bias_mmhg) { settings_.bias_mmhg[static_cast<std::size_t>(channel)] = bias_mmhg; }
  // A transducer starts drifting at `rate` from t_s on (a scenario event);
  // the offset it drifted to so far stays.
  void set_drift_mmhg_per_min(int channel, double rate, double t_s);
  // What channel `channel` reads, before noise and the ADC, for a true gauge pressure.
  double reading_pa(int channel, double gauge_pa, double t_s) const;

  // The counts → gauge-Pa line of an ideal sensor over this range (what a
  // calibrated board reports); exact inverse of the quantiser's midpoints.
  double pa_per_count() const { return pa_per_count_; }
  double offset_pa() const { return offset_pa_; }
  int full_scale_counts() const { return full_scale_; }

 private:
  SensorSettings settings_;
  std::array<double, 7> drifted_mmhg_{};   // offset drifted until drift_since_s_
  std::array<double, 7> drift_since_s_{};  // when the current drift rate began
  double atmospheric_pa_;
  double pa_per_count_;
  double offset_pa_;
  int full_scale_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};
};

}  // namespace hmcl::sim
