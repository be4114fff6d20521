// The decimated Telemetry frame: one every `divider` periods (0: none), with
// the gauge pressures of the period's sample and the worst control step since
// the last frame the link took. The controller's estimates are its own to add
// (FillsTelemetry).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/io/sensor_sample.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/units.hpp"

namespace hmcl::firmware {

class TelemetryReport {
 public:
  void note_step_cycles(std::uint32_t step_cycles) {
    step_cycles_max_ = std::max(step_cycles_max_, step_cycles);
  }

  // Counts a period; returns whether its batch carries a Telemetry frame.
  bool period_due(std::uint32_t divider) {
    const bool due = divider != 0 && periods_since_frame_ + 1u >= divider;
    periods_since_frame_ = due ? 0 : periods_since_frame_ + 1u;
    return due;
  }

  // A batch with a Telemetry frame was taken: the worst step starts over.
  void frame_sent() { step_cycles_max_ = 0; }

  telemetry::Telemetry message(const io::SensorSample& sample, const io::SensorCalibration<float>& calibration,
                               float time_s, std::uint16_t status) const {
    telemetry::Telemetry message{};
    message.time_s = time_s;
    auto gauge_mmhg = [&](layout::PressureChannel channel) {
      const auto index = static_cast<int>(channel);
      return units::pa_to_mmhg(calibration.gauge_pa(index, sample.counts[static_cast<std::size_t>(index)]));
    };
    message.p1_mmhg = gauge_mmhg(layout::kBalancePressure);
    message.p_lv_mmhg = gauge_mmhg(layout::kLvPressure);
    message.p_lv_gas_mmhg = gauge_mmhg(layout::kLvGasPressure);
    message.p_ao_mmhg = gauge_mmhg(layout::kAoPressure);
    message.p_la_mmhg = gauge_mmhg(layout::kLaPressure);
    message.status = status;
    message.step_cycles_max = step_cycles_max_;
    return message;
  }

 private:
  std::uint32_t periods_since_frame_ = 0;
  std::uint32_t step_cycles_max_ = 0;
};

}  // namespace hmcl::firmware
