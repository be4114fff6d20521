// Codes and packed numbers that message payloads carry. The command codes
// and the status word belong to the controller (control/command.hpp,
// control/run_status.hpp); they are re-exported here under the names the
// protocol has always used.
#pragma once

#include <cstdint>

#include "hmcl/control/command.hpp"
#include "hmcl/control/run_status.hpp"

namespace hmcl::telemetry {

using control::CommandCode;
using control::CommandResult;
using control::to_string;
namespace status_bits = control::status_bits;

inline constexpr std::uint16_t kFaultCodeNone = 0;  // fault codes proper belong to the supervisor

// Outcome of a ConfigChunk (ConfigAck::result).
enum class ConfigResult : std::uint8_t {
  chunk_stored = 0,            // taken; more of the blob is expected at next_offset
  applied = 1,                 // the blob is complete and valid and now in effect (controller reset)
  rejected_while_running = 2,  // uploads are taken only while stopped
  rejected_out_of_order = 3,   // offset is not next_offset (nor 0, which restarts the upload)
  rejected_bad_length = 4,     // total_length is not this target's blob size, or the chunk overruns it
  rejected_invalid_blob = 5,   // complete but invalid: see blob_error, field, index
  not_supported = 6,           // this firmware takes no configuration uploads
  rejected_while_faulted = 7,  // the target holds the safe state for good (no valid configuration)
};

enum class FaultKind : std::uint8_t {
  hardfault = 1,
  memmanage = 2,
  busfault = 3,
  usagefault = 4,
  nmi = 5,
  watchdog = 6,
};

enum class BoardId : std::uint8_t {
  unknown = 0,
  stm32f746g_disco = 1,
  qemu_mps2_an500 = 2,
  host_simulation = 3,
};

// Hello::firmware_version packs a semantic version as major.minor.patch in
// bits 31..24, 23..16 and 15..0.
[[nodiscard]] constexpr std::uint32_t make_firmware_version(std::uint8_t major, std::uint8_t minor,
                                                            std::uint16_t patch) noexcept {
  return (std::uint32_t{major} << 24) | (std::uint32_t{minor} << 16) | patch;
}

[[nodiscard]] constexpr const char* to_string(ConfigResult result) noexcept {
  switch (result) {
    case ConfigResult::chunk_stored: return "chunk_stored";
    case ConfigResult::applied: return "applied";
    case ConfigResult::rejected_while_running: return "rejected_while_running";
    case ConfigResult::rejected_out_of_order: return "rejected_out_of_order";
    case ConfigResult::rejected_bad_length: return "rejected_bad_length";
    case ConfigResult::rejected_invalid_blob: return "rejected_invalid_blob";
    case ConfigResult::not_supported: return "not_supported";
    case ConfigResult::rejected_while_faulted: return "rejected_while_faulted";
  }
  return "unknown config result";
}

[[nodiscard]] constexpr const char* to_string(FaultKind kind) noexcept {
  switch (kind) {
    case FaultKind::hardfault: return "hardfault";
    case FaultKind::memmanage: return "memmanage";
    case FaultKind::busfault: return "busfault";
    case FaultKind::usagefault: return "usagefault";
    case FaultKind::nmi: return "nmi";
    case FaultKind::watchdog: return "watchdog";
  }
  return "unknown fault kind";
}

}  // namespace hmcl::telemetry
