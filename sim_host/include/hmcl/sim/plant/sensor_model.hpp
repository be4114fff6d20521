// The seven pressure transducers as the ADC sees them, each like a real one
// (docs/control.md §9): its reading is
//   (1 + span_error) · P_gauge + offset + drift · t + noise,
// the noise seeded Gaussian, quantised by an N-bit ADC over the sensor's
// range and clipped at its ends; the chain of a real board (sensor_chain.hpp:
// random-walk and thermal zero, thermal span, ADC INL/DNL/offset, mains,
// spikes) adds to it when set. The controller is told none of these
// errors. A disabled channel reads 0 and is flagged invalid.
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "hmcl/model/bench_state.hpp"
#include "hmcl/sim/plant/sensor_chain.hpp"

namespace hmcl::sim {

// The transducers as a scenario sets them (key sensors.*).
struct SensorSettings {
  double noise_mmhg = 0.0;
  std::array<double, 7> bias_mmhg{};           // offset
  std::array<double, 7> span_error_percent{};  // gain error: reads (1 + this/100) × the gauge pressure
  std::array<double, 7> drift_mmhg_per_min{};  // the offset moves this much per minute from switch-on
  std::array<bool, 7> enabled{};
  int adc_bits = 12;
  double range_min_mmhg = 0.0;
  double range_max_mmhg = 0.0;
  // ekf.model_error_mmhg: the discrete model's one-step prediction error as a
  // sensor sees it; the EKF assumes it on top of the sensor's noise.
  double model_error_mmhg = 0.0;
  SensorChainSettings chain;  // all off by default
};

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
  // A transducer that fails (scenario fault events): from now on it reads
  // the bottom rail (open: its line or supply broken), the top rail (short)
  // or holds its last counts (stuck); or it gets extra Gaussian noise of
  // `mmhg` σ on top of the configured noise (a burst: a loose connector).
  enum class Failure : std::uint8_t { none, open, shorted, stuck };
  void fail(int channel, Failure failure) { failure_[static_cast<std::size_t>(channel)] = failure; }
  void set_extra_noise_mmhg(int channel, double mmhg) { extra_noise_mmhg_[static_cast<std::size_t>(channel)] = mmhg; }
  // What channel `channel` reads, before noise, pick-up and the ADC, for a
  // true gauge pressure (the chain's zero walk as of the last sample).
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
  SensorChain chain_;
  std::array<Failure, 7> failure_{};
  std::array<double, 7> extra_noise_mmhg_{};
  std::array<std::uint16_t, 7> last_counts_{};  // what a stuck channel holds
  // Its own generator: a noise burst must not change the noise every other
  // channel sees for the same seed.
  std::mt19937_64 fault_rng_;
  std::normal_distribution<double> fault_normal_{0.0, 1.0};  // (a distribution caches draws: one per generator)
  std::normal_distribution<double> unit_normal_{0.0, 1.0};
};

}  // namespace hmcl::sim
