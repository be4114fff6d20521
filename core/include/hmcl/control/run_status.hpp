// Bits of the controller's status word (ValveOutputs::status). The serial
// link carries the word unchanged in ValveCommand and Telemetry
// (docs/formats.md, "Status bits"), so telemetry re-exports this namespace.
// Bits not defined here are sent as 0 and ignored by receivers, so later
// versions can add bits.
#pragma once

#include <array>
#include <cstdint>

namespace hmcl::control::status_bits {

inline constexpr std::uint16_t kRunning = 1u << 0;            // control loop drives the valves
inline constexpr std::uint16_t kSafeState = 1u << 1;          // outputs forced safe: inlets closed, vents open
inline constexpr std::uint16_t kFaultLatched = 1u << 2;       // a fault is latched until clear_faults
inline constexpr std::uint16_t kSensorFault = 1u << 3;        // a sensor failed its plausibility check
inline constexpr std::uint16_t kEstimatorFault = 1u << 4;     // EKF innovation gate tripped or diverged
inline constexpr std::uint16_t kOverrun = 1u << 5;            // a control step missed its period
inline constexpr std::uint16_t kWatchdogResetSeen = 1u << 6;  // the last reset was the watchdog's
inline constexpr std::uint16_t kConfigFallback = 1u << 7;     // no valid config slot: built-in defaults
inline constexpr std::uint16_t kLockstep = 1u << 8;           // samples come from the host, not the ADC
inline constexpr std::uint16_t kOutputSaturated = 1u << 9;    // a valve command was clamped at a limit
// Authority limits (docs/control.md §8): the bench cannot follow V_ref and
// the LV volume error exceeds 1 ml while
inline constexpr std::uint16_t kFillLimited = 1u << 10;        //   filling, with g3 at its limit or the LV gas at atmospheric
inline constexpr std::uint16_t kEjectLimited = 1u << 11;       //   ejecting, with g2 at its limit or P_LV at the P1 ceiling
inline constexpr std::uint16_t kSupplyLimited = 1u << 12;      // g1 at its limit and P1 more than 2 mmHg below its target
inline constexpr std::uint16_t kModelDisagreement = 1u << 13;  // two or more channels beyond the gate: the model is relearned
inline constexpr std::uint16_t kCalibrating = 1u << 14;        // the transducer calibration has the valves
inline constexpr std::uint16_t kDefinedMask = (1u << 15) - 1u;
inline constexpr unsigned kDefinedCount = 15;

// Name of status bit `bit` (0..15), or nullptr for a reserved bit.
[[nodiscard]] constexpr const char* name(unsigned bit) noexcept {
  constexpr std::array<const char*, kDefinedCount> kNames{
      "running",         "safe_state", "fault_latched", "sensor_fault",
      "estimator_fault", "overrun",    "watchdog_reset_seen", "config_fallback",
      "lockstep",        "output_saturated", "fill_limited", "eject_limited",
      "supply_limited",  "model_disagreement", "calibrating"};
  return bit < kNames.size() ? kNames[bit] : nullptr;
}

}  // namespace hmcl::control::status_bits
