// The transducer chain of a real board (sensor_chain.hpp): random-walk and
// thermal zero, thermal span, the ADC's INL, DNL and offset, mains pick-up
// and spikes.
#include "hmcl/sim/plant/sensor_chain.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hmcl::sim {

namespace {

constexpr double kSecondsPerHour = 3600.0;
// Seeds of the chain's generators, apart from the noise's and the bursts'.
constexpr std::uint64_t kWalkSeed = 0xD1B54A32D192ED03ull;
constexpr std::uint64_t kSpikeSeed = 0x8CB92BA72F3D8DD7ull;
constexpr std::uint64_t kAdcSeed = 0xA0761D6478BD642Full;

}  // namespace

SensorChain::SensorChain(const SensorChainSettings& settings, int full_scale_counts, std::uint64_t seed)
    : settings_(settings),
      full_scale_(full_scale_counts),
      adc_ideal_(settings.adc_inl_bow_lsb == 0.0 && settings.adc_dnl_lsb == 0.0 &&
                 std::all_of(settings.adc_offset_lsb.begin(), settings.adc_offset_lsb.end(),
                             [](double v) { return v == 0.0; })),
      walk_rng_(seed ^ kWalkSeed),
      spike_rng_(seed ^ kSpikeSeed) {
  // The ADC's curve is fixed per channel (a part's property, not noise):
  // drawn once here from its own generator.
  std::mt19937_64 adc_rng(seed ^ kAdcSeed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (auto& sign : bow_sign_) sign = unit(adc_rng) < 0.0 ? -1.0 : 1.0;
  if (settings_.adc_dnl_lsb > 0.0) {
    transition_shift_counts_.assign(bow_sign_.size(), std::vector<double>(std::size_t(full_scale_) + 1));
    for (auto& channel : transition_shift_counts_) {
      for (double& shift : channel) shift = 0.5 * settings_.adc_dnl_lsb * unit(adc_rng);
    }
  }
}

double SensorChain::liquid_temperature_degc(double t_s) const {
  const double tau = settings_.liquid_warming_time_constant_s;
  return settings_.liquid_end_degc + (settings_.liquid_start_degc - settings_.liquid_end_degc) * std::exp(-t_s / tau);
}

double SensorChain::span_factor(int channel, double t_s) const {
  const double coefficient = settings_.span_tempco_percent_per_degc[std::size_t(channel)];
  if (coefficient == 0.0) return 1.0;
  return 1.0 + coefficient / 100.0 * (liquid_temperature_degc(t_s) - settings_.liquid_start_degc);
}

double SensorChain::zero_shift_mmhg(int channel, double t_s) const {
  const auto i = std::size_t(channel);
  const double coefficient = settings_.zero_tempco_mmhg_per_degc[i];
  const double thermal = coefficient == 0.0 ? 0.0 : coefficient * (liquid_temperature_degc(t_s) - settings_.liquid_start_degc);
  return walked_mmhg_[i] + thermal;
}

void SensorChain::advance(double t_s) {
  const double dt_s = std::max(0.0, t_s - last_sample_s_);
  last_sample_s_ = t_s;
  if (settings_.zero_walk_mmhg_per_sqrt_h > 0.0) {
    const double step_sigma = settings_.zero_walk_mmhg_per_sqrt_h * std::sqrt(dt_s / kSecondsPerHour);
    for (double& walked : walked_mmhg_) walked += step_sigma * walk_normal_(walk_rng_);
  }
  if (settings_.spikes_per_hour > 0.0) {
    // One sample of a Poisson process: a spike with 1 − e^(−rate·dt).
    const double p = -std::expm1(-settings_.spikes_per_hour * dt_s / kSecondsPerHour);
    for (double& spike : spike_now_mmhg_) {
      const double draw = spike_uniform_(spike_rng_);
      const double sign = spike_uniform_(spike_rng_) < 0.5 ? -1.0 : 1.0;
      spike = draw < p ? sign * settings_.spike_mmhg : 0.0;
    }
  }
}

double SensorChain::pickup_mmhg(int channel, double t_s) const {
  const auto i = std::size_t(channel);
  double mmhg = spike_now_mmhg_[i];
  if (settings_.mains_mmhg != 0.0) {
    const double phase_rad = settings_.mains_phase_deg[i] * std::numbers::pi / 180.0;
    mmhg += settings_.mains_mmhg * std::sin(2.0 * std::numbers::pi * settings_.mains_hz * t_s + phase_rad);
  }
  return mmhg;
}

double SensorChain::adc_error_counts(int channel, double ideal_counts) const {
  const auto i = std::size_t(channel);
  const double x = std::clamp(ideal_counts / full_scale_, 0.0, 1.0);
  // A bow through both ends, its peak of adc_inl_bow_lsb at mid-scale.
  double error = settings_.adc_offset_lsb[i] + bow_sign_[i] * settings_.adc_inl_bow_lsb * 4.0 * x * (1.0 - x);
  if (!transition_shift_counts_.empty()) {
    const auto code = static_cast<std::size_t>(std::clamp(std::floor(ideal_counts + error), 0.0, double(full_scale_)));
    error += transition_shift_counts_[i][code];
  }
  return error;
}

}  // namespace hmcl::sim
