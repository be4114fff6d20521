// The seven pressure channels by name, as the CSV's columns, the summary and
// the messages give them, and a calibration's failure naming its channel.
#pragma once

#include <array>
#include <string>

#include "hmcl/calibration/sensor_calibration_procedure.hpp"
#include "hmcl/model/bench_state.hpp"

namespace hmcl::sim {

// The pressure channels as the summary names them (model::PressureChannel
// order, the CSV's columns without their unit).
inline constexpr std::array<const char*, layout::kPressureChannelCount> kPressureChannelNames = {
    "p1", "p_lv_gas", "p_lv", "p_ao_gas", "p_ao", "p_la_gas", "p_la"};

// A calibration's failure and the channel it names ("leak on p_lv_gas").
inline std::string calibration_failure_text(const calibration::CalibrationReport<double>& report) {
  std::string text = calibration::to_string(report.failure);
  if (report.channel < layout::kPressureChannelCount) text += std::string(" on ") + kPressureChannelNames[report.channel];
  return text;
}

}  // namespace hmcl::sim
