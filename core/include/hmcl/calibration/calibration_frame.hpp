// A transducer calibration's report as the serial link carries it
// (telemetry::CalibrationReport, docs/formats.md): made by the firmware when
// its calibration ends, and by the host from its mirror of the same core to
// compare with it bit for bit.
#pragma once

#include <cstdint>

#include "hmcl/calibration/sensor_calibration_procedure.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::calibration {

template <typename T>
telemetry::CalibrationReport report_frame(const CalibrationReport<T>& report) {
  telemetry::CalibrationReport frame{};
  frame.succeeded = report.phase == Phase::succeeded ? 1 : 0;
  frame.failure = static_cast<std::uint8_t>(report.failure);
  frame.channel = report.channel;
  frame.failure_value = static_cast<float>(report.failure_value);
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    frame.offset_pa[ch] = static_cast<float>(report.offset_pa[ch]);
    const T units = report.span_error[ch] / T(telemetry::CalibrationReport::kSpanErrorUnit);
    const T limited = units > T(32767) ? T(32767) : (units < T(-32767) ? T(-32767) : units);
    frame.span_error_e5[ch] = static_cast<std::int16_t>(limited < T(0) ? limited - T(0.5) : limited + T(0.5));
  }
  return frame;
}

// The frame back into a report (what a host knows of a target's calibration):
// the hold pressure, head and duration do not travel.
inline CalibrationReport<double> report_from_frame(const telemetry::CalibrationReport& frame) {
  CalibrationReport<double> report;
  report.phase = frame.succeeded ? Phase::succeeded : Phase::failed;
  report.failure = frame.failure < kFailureCount ? static_cast<Failure>(frame.failure) : Failure::fault;
  report.channel = frame.channel;
  report.failure_value = frame.failure_value;
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    report.offset_pa[ch] = frame.offset_pa[ch];
    report.span_error[ch] = double(frame.span_error_e5[ch]) * double(telemetry::CalibrationReport::kSpanErrorUnit);
  }
  return report;
}

}  // namespace hmcl::calibration
