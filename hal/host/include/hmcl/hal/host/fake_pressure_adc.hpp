// Host stand-in for the pressure ADC: the test publishes scans, the
// application reads them through the same PressureAdc interface.
#pragma once

#include <cstdint>

#include "hmcl/hal/pressure_adc.hpp"

namespace hmcl::hal::host {

class FakePressureAdc {
 public:
  // Makes `counts` the latest complete scan.
  void publish(const PressureCounts& counts, std::uint8_t valid_mask = layout::kAllChannelsMask) {
    latest_.counts = counts;
    latest_.valid_mask = valid_mask;
    ++latest_.sequence;
  }

  bool latest(PressureSample& out) {
    out = latest_;
    const bool fresh = latest_.sequence != last_handed_out_;
    last_handed_out_ = latest_.sequence;
    return fresh;
  }

 private:
  PressureSample latest_{};
  std::uint32_t last_handed_out_ = 0;
};

static_assert(PressureAdc<FakePressureAdc>);

}  // namespace hmcl::hal::host
