#include "hmcl/sim/sensor_model.hpp"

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
      rng_(seed) {}

AdcSample SensorModel::sample(const model::BenchPressures<double>& absolute_pa) {
  AdcSample out;
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    // Draw noise for every channel, enabled or not, so that disabling one
    // does not change the noise the others see for the same seed.
    const double noise_pa = units::mmhg_to_pa(settings_.noise_mmhg) * unit_normal_(rng_);
    if (!settings_.enabled[ch]) continue;
    const double gauge_pa = absolute_pa[ch] - atmospheric_pa_ + units::mmhg_to_pa(settings_.bias_mmhg[ch]) + noise_pa;
    const double counts = std::nearbyint((gauge_pa - offset_pa_) / pa_per_count_);
    out.counts[ch] = static_cast<std::uint16_t>(std::clamp(counts, 0.0, double(full_scale_)));
    out.valid_mask = static_cast<std::uint8_t>(out.valid_mask | (1u << ch));
  }
  return out;
}

}  // namespace hmcl::sim
