// ADC counts ↔ gauge pressure, a straight line per channel:
//   P_gauge = offset + gain · counts.
// A reading at the top rail is not a measurement (the sensor may be beyond
// its range, or its line open to the supply), nor is one at the bottom rail
// when code 0 lies below atmospheric pressure (no tank of the bench reads
// that: the line is shorted or open). A sensor whose code 0 is atmospheric
// (a 0–300 mmHg gauge part) reads 0 from any vented tank, so there the
// bottom rail is a measurement: a broken line then shows as innovations the
// model cannot explain as soon as the tank is pressurised (supervisor:
// sensor implausible).
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/io/sensor_sample.hpp"

namespace hmcl::io {

template <typename T>
struct ChannelCalibration {
  T offset_pa{};         // gauge pressure at 0 counts
  T gain_pa_per_count{};
};

template <typename T>
struct SensorCalibration {
  std::array<ChannelCalibration<T>, layout::kPressureChannelCount> channels{};
  std::uint16_t full_scale_counts = 4095;
  std::uint8_t enabled_mask = layout::kAllChannelsMask;  // channels fitted on this bench

  T gauge_pa(int channel, std::uint16_t counts) const {
    const auto& c = channels[channel];
    return c.offset_pa + c.gain_pa_per_count * T(counts);
  }

  // Nearest code of a gauge pressure, clamped to the ADC's range.
  std::uint16_t counts(int channel, T gauge_pa) const {
    const auto& c = channels[channel];
    const T code = (gauge_pa - c.offset_pa) / c.gain_pa_per_count;
    if (!(code > T(0))) return 0;
    if (code >= T(full_scale_counts)) return full_scale_counts;
    return static_cast<std::uint16_t>(code + T(0.5));
  }

  bool usable(int channel, const SensorSample& s) const {
    const bool present = ((s.valid_mask & enabled_mask) >> channel) & 1u;
    const std::uint16_t c = s.counts[channel];
    return present && c < full_scale_counts && (c > 0 || bottom_rail_is_atmospheric(channel));
  }

  // Converted, on an enabled channel, at the top code: above the range.
  bool railed_high(int channel, const SensorSample& s) const {
    return (((s.valid_mask & enabled_mask) >> channel) & 1u) && s.counts[channel] >= full_scale_counts;
  }
  // Code 0 is atmospheric pressure to within one count.
  bool bottom_rail_is_atmospheric(int channel) const {
    const auto& c = channels[channel];
    return c.offset_pa <= c.gain_pa_per_count && -c.offset_pa <= c.gain_pa_per_count;
  }

  // The same line for every channel over [min, max] gauge pascals.
  static SensorCalibration uniform(T min_gauge_pa, T max_gauge_pa, std::uint16_t full_scale) {
    SensorCalibration cal;
    cal.full_scale_counts = full_scale;
    for (auto& c : cal.channels) c = {min_gauge_pa, (max_gauge_pa - min_gauge_pa) / T(full_scale)};
    return cal;
  }
};

}  // namespace hmcl::io
