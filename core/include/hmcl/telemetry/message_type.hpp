// The serial protocol's version, its frame delimiter and the type byte of
// each message (docs/formats.md, "Message types").
#pragma once

#include <cstdint>

namespace hmcl::telemetry {

inline constexpr std::uint8_t kProtocolVersion = 2;
inline constexpr std::uint8_t kFrameDelimiter = 0x00;

// Each enumerator has its struct in frame_types.hpp, listed in AllFrames
// (frame_list.hpp).
enum class MessageType : std::uint8_t {
  sensor_sample = 0x01,  // host -> target (lockstep / replay)
  valve_command = 0x02,  // target -> host, every control period
  telemetry = 0x03,      // target -> host, decimated
  command = 0x04,        // host -> target
  command_ack = 0x05,    // target -> host, one per command
  fault_record = 0x06,   // target -> host, once at boot after a faulted run
  hello = 0x07,          // target -> host, at boot
  config_chunk = 0x08,   // host -> target, a piece of a configuration blob
  config_ack = 0x09,     // target -> host, one per ConfigChunk
  link_status = 0x0A,    // target -> host, with each Telemetry and after each ping's ack
  calibration_report = 0x0B,  // target -> host, when a transducer calibration ends
};

}  // namespace hmcl::telemetry
