// One ADC scan of the seven pressure sensors, as the firmware's DMA delivers
// it and as the serial protocol carries it (SensorSample frame).
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/bench_layout.hpp"

namespace hmcl::io {

struct SensorSample {
  std::array<std::uint16_t, layout::kPressureChannelCount> counts{};
  std::uint8_t valid_mask = 0;  // bit i set: channel i was converted (layout::kAllChannelsMask: all)
};

}  // namespace hmcl::io
