// The fixed-size containers that carry one value per pressure sensor or per
// gas valve across the HAL. The numbering is the bench's
// (hmcl/bench_layout.hpp): sensors P1, P_LV,g, P_LV, P_AO,g, P_AO, P_LA,g,
// P_LA; valves g1..g7.
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/bench_layout.hpp"

namespace hmcl::hal {

// Raw ADC codes, one per pressure channel, in layout::PressureChannel order.
using PressureCounts = std::array<std::uint16_t, layout::kPressureChannelCount>;
// Output codes (PWM compare or DAC value), one per valve, in layout::GasValve order.
using ValveCodes = std::array<std::uint16_t, layout::kGasValveCount>;

}  // namespace hmcl::hal
