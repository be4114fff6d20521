// The fault codes of a board locked in the safe state until reset: the
// firmware's bits of the fault code, above the supervisor's (safety::faults
// uses the low bits). clear_faults does not clear them: a lock is not a latch.
// Apart from application.hpp so that the host's docs tool (hmcl-export-config
// --tables) names them without the application.
#pragma once

#include <cstdint>

namespace hmcl::firmware {

// No valid configuration slot and no valid built-in default.
inline constexpr std::uint16_t kNoValidConfigFaultCode = 1u << 15;
// The watchdog did not take its timeout at start (firmware/main.cpp).
inline constexpr std::uint16_t kWatchdogStartFailedFaultCode = 1u << 14;

// Name of lockout fault bit `bit`, or nullptr for a bit that is not one.
// Host only (docs/formats.md, "Fault code bits"): the image never names a bit.
[[nodiscard]] constexpr const char* lockout_fault_name(unsigned bit) noexcept {
  if (bit < 16 && (1u << bit) == kNoValidConfigFaultCode) return "no_valid_configuration";
  if (bit < 16 && (1u << bit) == kWatchdogStartFailedFaultCode) return "watchdog_start_failed";
  return nullptr;
}

}  // namespace hmcl::firmware
