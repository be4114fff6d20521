// What a real board's transducer chain adds to the reading model of
// sensor_model.hpp (docs/model.md "The sensor chain of a real board"): the
// transducer's zero wanders (a random walk) and moves with the liquid's
// temperature, its span does too, the ADC is not linear and has an offset,
// the mains couples in and, rarely, a spike. Every part is off by default
// (all figures 0), so a scenario that sets none of them reads as before.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <vector>

namespace hmcl::sim {

// The chain as a scenario sets it (keys sensors.*, docs/formats.md).
struct SensorChainSettings {
  // Zero drift as a random walk: each channel's offset wanders with this σ
  // after one hour (σ grows with √t), independently per channel.
  double zero_walk_mmhg_per_sqrt_h = 0.0;
  // The liquid's temperature, an exponential approach from the start (room
  // temperature at switch-on, where the zero was set) to the end value.
  double liquid_start_degc = 22.0;
  double liquid_end_degc = 22.0;
  double liquid_warming_time_constant_s = 1200.0;
  // Thermal coefficients per channel, from the start temperature on.
  std::array<double, 7> zero_tempco_mmhg_per_degc{};
  std::array<double, 7> span_tempco_percent_per_degc{};
  // The ADC: a bow of ±this at mid-scale (sign seeded per channel), each
  // code's transition moved by a seeded amount within ±half this (so a code
  // is 1 ± this LSB wide at most), and an offset per channel.
  double adc_inl_bow_lsb = 0.0;
  double adc_dnl_lsb = 0.0;
  std::array<double, 7> adc_offset_lsb{};
  // Mains pick-up: amplitude · sin(2π f t + phase of the channel).
  double mains_mmhg = 0.0;
  double mains_hz = 50.0;
  std::array<double, 7> mains_phase_deg{};
  // Rare spikes: a Poisson process per channel, each one sample of ±this.
  double spikes_per_hour = 0.0;
  double spike_mmhg = 0.0;
};

class SensorChain {
 public:
  SensorChain(const SensorChainSettings& settings, int full_scale_counts, std::uint64_t seed);

  // The liquid's temperature at t_s seconds since switch-on.
  double liquid_temperature_degc(double t_s) const;
  // The channel's gain factor on top of its span error (1 when off).
  double span_factor(int channel, double t_s) const;
  // The channel's zero shift: its random walk so far plus its thermal zero.
  double zero_shift_mmhg(int channel, double t_s) const;
  // Moves the random walk and draws the spikes up to the sample at t_s
  // (called once per sample, t_s non-decreasing; every channel draws, so
  // disabling one changes nothing the others see).
  void advance(double t_s);
  // What couples in at this sample: mains and a spike, if one fell on it.
  double pickup_mmhg(int channel, double t_s) const;
  // The ADC's error at an input of `ideal_counts` (its ideal, unrounded code).
  double adc_error_counts(int channel, double ideal_counts) const;
  // Whether any ADC error is set (so that the ideal path stays bit for bit).
  bool adc_is_ideal() const { return adc_ideal_; }

 private:
  SensorChainSettings settings_;
  int full_scale_;
  bool adc_ideal_;
  double last_sample_s_ = 0.0;
  std::array<double, 7> walked_mmhg_{};
  std::array<double, 7> spike_now_mmhg_{};
  std::array<double, 7> bow_sign_{};
  std::vector<std::vector<double>> transition_shift_counts_;  // [channel][code], empty without DNL
  // Their own generators: turning one part on does not change the noise,
  // the bursts or another part of the chain for the same seed.
  std::mt19937_64 walk_rng_;
  std::mt19937_64 spike_rng_;
  std::normal_distribution<double> walk_normal_{0.0, 1.0};
  std::uniform_real_distribution<double> spike_uniform_{0.0, 1.0};
};

}  // namespace hmcl::sim
