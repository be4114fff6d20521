// What a board fixes, which a configuration for it must agree with
// (config::check_board). Plain data with no control code, so that a board's
// pin and clock tables include only this.
#pragma once

#include <cstdint>

namespace hmcl::config {

struct BoardConstraints {
  float control_period_s = 0.0f;             // the board's control tick
  std::uint16_t adc_full_scale_counts = 0;   // sensors.full_scale_counts
  std::uint16_t valve_full_scale_code = 0;   // every valves[i].full_scale_code
  float valve_full_scale_current_ma = 0.0f;  // every valves[i].full_scale_current_ma
  // The transducers' front end: the gauge pressures at ADC code 0 and at the
  // top code. Every channel's line must be this one within the calibration's
  // own bounds (calibration.max_offset_pa, max_span_error); a span of 0 states none.
  float sensor_bottom_gauge_pa = 0.0f;
  float sensor_top_gauge_pa = 0.0f;
};

}  // namespace hmcl::config
