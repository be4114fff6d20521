// What the transducer calibration (calibration/sensor_calibration_procedure.hpp,
// docs/control.md §9) is told and what it reports: its settings, its phases,
// the ways it fails and the report a CalibrationReport frame carries.
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/bench_layout.hpp"

namespace hmcl::calibration {

template <typename T>
struct CalibrationSettings {
  T total_fill_m3{};         // liquid in the three tanks, as stated; 0: not stated (no calibration)
  T hold_gauge_pa{};         // P_c, below the safety limits
  T max_offset_pa{};         // a larger offset is refused: the transducer is broken, or the bench was not at rest
  T max_span_error{};        // a larger |s_i| is refused (a fraction)
  T max_reading_change_pa{};  // a window's halves, or the two zero windows, differing by more: unstable
};

enum class Phase : std::uint8_t { idle, settle, zero, pressurize, hold_settle, hold, vent, zero_check, succeeded, failed };

// Why a calibration failed; `channel` names the transducer where there is one.
enum class Failure : std::uint8_t {
  none = 0,
  fill_not_stated = 1,       // calibration.total_fill_ml is 0
  channel_missing = 2,       // a fitted channel gave no usable sample in a window (railed, not converting)
  unstable = 3,              // a reading moved within a window: the bench was not at rest, or it drifts
  noisy = 4,                 // scatter far above the configured noise
  offset_out_of_range = 5,   // |offset| > max_offset
  stuck = 6,                 // no rise between zero and hold: stuck, or its line is disconnected
  span_out_of_range = 7,     // |span error| > max_span_error
  pressure_not_reached = 8,  // the bench did not reach P_c: no supply, or a large leak
  leak = 9,                  // a pressure fell during the hold (valve seat, fitting)
  zero_moved = 10,           // the second zero differs from the first
  fault = 11,                // the supervisor latched a fault (overpressure, a sensor)
  stopped = 12,              // a stop command
};
inline constexpr unsigned kFailureCount = 13;

constexpr const char* to_string(Failure f) {
  constexpr const char* kNames[kFailureCount] = {
      "none",   "fill_not_stated",   "channel_missing",      "unstable", "noisy",      "offset_out_of_range",
      "stuck",  "span_out_of_range", "pressure_not_reached", "leak",     "zero_moved", "fault",
      "stopped"};
  return unsigned(f) < kFailureCount ? kNames[unsigned(f)] : "unknown";
}

inline constexpr std::uint8_t kNoChannel = 0xFF;

template <typename T>
struct CalibrationReport {
  Phase phase = Phase::idle;
  Failure failure = Failure::none;
  std::uint8_t channel = kNoChannel;       // the channel the failure is about
  T failure_value{};                        // what was measured there (Pa, or the span error)
  std::array<T, layout::kPressureChannelCount> offset_pa{};  // what each read at zero gauge
  std::array<T, layout::kPressureChannelCount> span_error{};  // s_i
  T hold_gauge_pa{};                        // P_c as the gas channels' median rise saw it
  T head_pa{};                              // the common head of the stated fill
  std::uint32_t periods = 0;                // since the command
};

}  // namespace hmcl::calibration
