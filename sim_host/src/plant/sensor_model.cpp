// The transducers' readings (sensor_model.hpp, docs/control.md §9): span,
// offset, drift and noise, quantised by the ADC, and their failures.
#include "hmcl/sim/plant/sensor_model.hpp"

#include <algorithm>
#include <cmath>

#include "hmcl/units.hpp"

namespace hmcl::sim {

SensorModel::SensorModel(const SensorSettings& settings, double atmospheric_pressure_pa, std::uint64_t seed)
    : settings_(settings),
      atmospheric_pa_(atmospheric_pressure_pa),
      pa_per_count_(units::mmhg_to_pa(settings.range_max_mmhg - settings.range_min_mmhg) /
                    double((1 << settings.adc_bits) - 1)),
      offset_pa_(units::mmhg_to_pa(settings.range_min_mmhg)),
      full_scale_((1 << settings.adc_bits) - 1),
      rng_(seed),
      chain_(settings.chain, full_scale_, seed),
      fault_rng_(seed ^ 0x9E3779B97F4A7C15ull) {}

void SensorModel::set_drift_mmhg_per_min(int channel, double rate, double t_s) {
  const auto i = static_cast<std::size_t>(channel);
  drifted_mmhg_[i] += settings_.drift_mmhg_per_min[i] * (t_s - drift_since_s_[i]) / 60.0;
  drift_since_s_[i] = t_s;
  settings_.drift_mmhg_per_min[i] = rate;
}

double SensorModel::reading_pa(int channel, double gauge_pa, double t_s) const {
  const auto i = static_cast<std::size_t>(channel);
  const double drift_mmhg = drifted_mmhg_[i] + settings_.drift_mmhg_per_min[i] * (t_s - drift_since_s_[i]) / 60.0;
  // (The chain's terms are exactly 1 and 0 when it is off: the same bits as before it.)
  const double offset_mmhg = settings_.bias_mmhg[i] + drift_mmhg + chain_.zero_shift_mmhg(channel, t_s);
  const double span = (1.0 + settings_.span_error_percent[i] / 100.0) * chain_.span_factor(channel, t_s);
  return span * gauge_pa + units::mmhg_to_pa(offset_mmhg);
}

AdcSample SensorModel::sample(const model::BenchPressures<double>& absolute_pa, double t_s) {
  AdcSample out;
  chain_.advance(t_s);
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    // Draw noise for every channel, enabled or not, so that disabling one
    // does not change the noise the others see for the same seed.
    const double noise_pa = units::mmhg_to_pa(settings_.noise_mmhg) * unit_normal_(rng_);
    if (!settings_.enabled[ch]) continue;
    const auto i = static_cast<std::size_t>(ch);
    const double burst_pa =
        extra_noise_mmhg_[i] > 0.0 ? units::mmhg_to_pa(extra_noise_mmhg_[i]) * fault_normal_(fault_rng_) : 0.0;
    const double pickup_pa = units::mmhg_to_pa(chain_.pickup_mmhg(ch, t_s));
    const double gauge_pa = reading_pa(ch, absolute_pa[ch] - atmospheric_pa_, t_s) + noise_pa + burst_pa + pickup_pa;
    double ideal_counts = (gauge_pa - offset_pa_) / pa_per_count_;
    if (!chain_.adc_is_ideal()) ideal_counts += chain_.adc_error_counts(ch, ideal_counts);
    const double counts = std::nearbyint(ideal_counts);
    const auto healthy = static_cast<std::uint16_t>(std::clamp(counts, 0.0, double(full_scale_)));
    switch (failure_[i]) {
      case Failure::none: out.counts[ch] = healthy; break;
      case Failure::open: out.counts[ch] = 0; break;
      case Failure::shorted: out.counts[ch] = static_cast<std::uint16_t>(full_scale_); break;
      case Failure::stuck: out.counts[ch] = last_counts_[i]; break;
    }
    last_counts_[i] = out.counts[ch];
    out.valid_mask = static_cast<std::uint8_t>(out.valid_mask | (1u << ch));
  }
  return out;
}

}  // namespace hmcl::sim
