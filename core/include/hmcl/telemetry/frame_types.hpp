// The messages of the serial protocol, version 2 (docs/formats.md, "Message
// types"). Each lists its payload fields once, in wire order, in
// visit_fields; the encoder, the decoder and the size check in
// frame_list.hpp all walk that one list, so they cannot disagree. A new
// message is a struct here, its MessageType enumerator and an entry in
// AllFrames (frame_list.hpp).
//
// Index i of SensorSample::counts is layout::PressureChannel i (P1, P_LV,g,
// P_LV, P_AO,g, P_AO, P_LA,g, P_LA); index i of the valve arrays is
// layout::GasValve i (g1..g7).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/bench_layout.hpp"
#include "hmcl/telemetry/field_codes.hpp"
#include "hmcl/telemetry/message_type.hpp"

namespace hmcl::telemetry {

struct SensorSample {
  static constexpr MessageType kType = MessageType::sensor_sample;
  static constexpr const char* kName = "SensorSample";
  static constexpr std::size_t kPayloadSize = 15;

  std::array<std::uint16_t, layout::kPressureChannelCount> counts{};  // raw 12-bit ADC counts
  std::uint8_t channel_valid_mask = 0;                      // bit i: counts[i] is valid

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.counts);
    visit(self.channel_valid_mask);
  }
};

struct ValveCommand {
  static constexpr MessageType kType = MessageType::valve_command;
  static constexpr const char* kName = "ValveCommand";
  static constexpr std::size_t kPayloadSize = 50;

  std::array<std::uint16_t, layout::kGasValveCount> dac_codes{};  // valve current codes, g1..g7
  std::array<float, layout::kGasValveCount> conductance{};        // kg/(Pa·s), g1..g7
  std::uint16_t status = 0;                            // status_bits
  std::uint16_t fault_code = kFaultCodeNone;
  std::uint32_t step_cycles = 0;  // cycles (board) or instructions (QEMU) of the control step

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.dac_codes);
    visit(self.conductance);
    visit(self.status);
    visit(self.fault_code);
    visit(self.step_cycles);
  }
};

struct Telemetry {
  static constexpr MessageType kType = MessageType::telemetry;
  static constexpr const char* kName = "Telemetry";
  static constexpr std::size_t kPayloadSize = 60;

  float time_s = 0.0f;
  float v_lv_estimate_ml = 0.0f;
  float v_ref_ml = 0.0f;
  float p1_mmhg = 0.0f;  // pressures are gauge (relative to atmosphere)
  float p_lv_mmhg = 0.0f;
  float p_lv_gas_mmhg = 0.0f;
  float p_ao_mmhg = 0.0f;
  float p_la_mmhg = 0.0f;
  float collective_capacitance_mg_per_mmhg = 0.0f;
  float heart_rate_bpm = 0.0f;
  std::uint16_t status = 0;  // status_bits
  std::uint16_t fault_code = kFaultCodeNone;
  std::uint32_t step_cycles_max = 0;  // worst control step since the previous Telemetry
  // The estimator's path resistances, as the controller uses them (0 while
  // the firmware is locked in its safe state for want of a valid configuration).
  float r_ao_estimate_dyn_s_cm5 = 0.0f;
  float r_sys_estimate_dyn_s_cm5 = 0.0f;
  float r_mitral_estimate_dyn_s_cm5 = 0.0f;

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.time_s);
    visit(self.v_lv_estimate_ml);
    visit(self.v_ref_ml);
    visit(self.p1_mmhg);
    visit(self.p_lv_mmhg);
    visit(self.p_lv_gas_mmhg);
    visit(self.p_ao_mmhg);
    visit(self.p_la_mmhg);
    visit(self.collective_capacitance_mg_per_mmhg);
    visit(self.heart_rate_bpm);
    visit(self.status);
    visit(self.fault_code);
    visit(self.step_cycles_max);
    visit(self.r_ao_estimate_dyn_s_cm5);
    visit(self.r_sys_estimate_dyn_s_cm5);
    visit(self.r_mitral_estimate_dyn_s_cm5);
  }
};

struct Command {
  static constexpr MessageType kType = MessageType::command;
  static constexpr const char* kName = "Command";
  static constexpr std::size_t kPayloadSize = 5;

  CommandCode command{};  // any byte is carried, so a target can answer unknown_command
  float value = 0.0f;     // unit given by the command's name; 0 when it takes none

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.command);
    visit(self.value);
  }
};

struct CommandAck {
  static constexpr MessageType kType = MessageType::command_ack;
  static constexpr const char* kName = "CommandAck";
  static constexpr std::size_t kPayloadSize = 6;

  CommandCode command{};  // echoed from the Command
  CommandResult result = CommandResult::ok;
  float value = 0.0f;  // the value now in effect

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.command);
    visit(self.result);
    visit(self.value);
  }
};

struct FaultRecord {
  static constexpr MessageType kType = MessageType::fault_record;
  static constexpr const char* kName = "FaultRecord";
  static constexpr std::size_t kPayloadSize = 33;

  FaultKind fault_kind{};
  std::uint32_t boot_count = 0;
  std::uint32_t pc = 0;  // stacked exception frame of the faulting context
  std::uint32_t lr = 0;
  std::uint32_t psr = 0;
  std::uint32_t cfsr = 0;  // SCB fault status and address registers at the fault
  std::uint32_t hfsr = 0;
  std::uint32_t mmfar = 0;
  std::uint32_t bfar = 0;

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.fault_kind);
    visit(self.boot_count);
    visit(self.pc);
    visit(self.lr);
    visit(self.psr);
    visit(self.cfsr);
    visit(self.hfsr);
    visit(self.mmfar);
    visit(self.bfar);
  }
};

struct Hello {
  static constexpr MessageType kType = MessageType::hello;
  static constexpr const char* kName = "Hello";
  static constexpr std::size_t kPayloadSize = 8;

  std::uint32_t firmware_version = 0;  // make_firmware_version()
  std::uint8_t protocol_version = kProtocolVersion;
  std::uint16_t config_crc = 0;  // CRC of the active configuration
  BoardId board_id = BoardId::unknown;

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.firmware_version);
    visit(self.protocol_version);
    visit(self.config_crc);
    visit(self.board_id);
  }
};

// A configuration blob (config/control_config_blob.hpp) travels in chunks,
// in order from offset 0; the target answers each with a ConfigAck.
inline constexpr std::size_t kConfigChunkDataSize = 45;  // keeps the payload at the 50 bytes of ValveCommand

struct ConfigChunk {
  static constexpr MessageType kType = MessageType::config_chunk;
  static constexpr const char* kName = "ConfigChunk";
  static constexpr std::size_t kPayloadSize = 50;

  std::uint16_t total_length = 0;  // bytes of the whole blob
  std::uint16_t offset = 0;        // of data[0] in the blob; 0 starts a new upload
  std::uint8_t length = 0;         // bytes of data used, 1..kConfigChunkDataSize; the rest is sent as 0
  std::array<std::uint8_t, kConfigChunkDataSize> data{};

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.total_length);
    visit(self.offset);
    visit(self.length);
    visit(self.data);
  }
};

// The chunk of `blob` that starts at `offset` (below blob.size()), as a
// host sends it: up to kConfigChunkDataSize bytes, the rest of data 0.
inline ConfigChunk config_chunk_at(std::span<const std::uint8_t> blob, std::size_t offset) {
  ConfigChunk chunk{};
  chunk.total_length = static_cast<std::uint16_t>(blob.size());
  chunk.offset = static_cast<std::uint16_t>(offset);
  chunk.length = static_cast<std::uint8_t>(std::min(kConfigChunkDataSize, blob.size() - offset));
  std::copy_n(blob.begin() + static_cast<std::ptrdiff_t>(offset), chunk.length, chunk.data.begin());
  return chunk;
}

struct ConfigAck {
  static constexpr MessageType kType = MessageType::config_ack;
  static constexpr const char* kName = "ConfigAck";
  static constexpr std::size_t kPayloadSize = 8;

  ConfigResult result = ConfigResult::chunk_stored;
  std::uint8_t blob_error = 0;  // config::BlobError when result is rejected_invalid_blob, else 0
  std::uint8_t field = 0;       // config::Field of that error
  std::uint8_t index = 0;       // element of that field
  std::uint16_t next_offset = 0;  // the offset the target expects next (0: start over)
  std::uint16_t config_crc = 0;   // CRC of the configuration in effect after this chunk (Hello::config_crc)

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.result);
    visit(self.blob_error);
    visit(self.field);
    visit(self.index);
    visit(self.next_offset);
    visit(self.config_crc);
  }
};

// The target's link accounting (docs/formats.md, "Flow control and
// accounting"): what it dropped, why, and what it received. Cumulative
// since boot and wrapping at 2^32, so a lost LinkStatus loses nothing.
struct LinkStatus {
  static constexpr MessageType kType = MessageType::link_status;
  static constexpr const char* kName = "LinkStatus";
  static constexpr std::size_t kPayloadSize = 40;

  std::uint32_t valve_commands_dropped = 0;  // ValveCommands the link could not take
  std::uint32_t telemetry_dropped = 0;       // Telemetry frames the link could not take
  std::uint32_t command_acks_dropped = 0;    // CommandAcks pushed out of a full ack queue
  std::uint32_t config_acks_dropped = 0;     // ConfigAcks replaced before they were sent
  std::uint32_t receive_bytes_lost = 0;      // bytes the receiver lost before decoding (overrun)
  std::uint32_t frames_received = 0;         // intact frames decoded
  std::uint32_t frame_errors = 0;            // received frames that failed to decode (any FrameError)
  std::uint32_t commands_received = 0;
  std::uint32_t samples_received = 0;        // SensorSamples run as periods (lockstep)
  std::uint32_t config_chunks_received = 0;

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.valve_commands_dropped);
    visit(self.telemetry_dropped);
    visit(self.command_acks_dropped);
    visit(self.config_acks_dropped);
    visit(self.receive_bytes_lost);
    visit(self.frames_received);
    visit(self.frame_errors);
    visit(self.commands_received);
    visit(self.samples_received);
    visit(self.config_chunks_received);
  }
};

// Once, when a transducer calibration ends (docs/control.md §9): how it
// ended and, if it succeeded, what it found — the lines it put in the
// configuration are P_true = (P_read − offset) / (1 + span_error).
struct CalibrationReport {
  static constexpr MessageType kType = MessageType::calibration_report;
  static constexpr const char* kName = "CalibrationReport";
  static constexpr std::size_t kPayloadSize = 49;
  // span_error_e5 is the span error in units of 1e-5, saturated at ±32767.
  static constexpr float kSpanErrorUnit = 1.0e-5f;

  std::uint8_t succeeded = 0;
  std::uint8_t failure = 0;    // calibration::Failure
  std::uint8_t channel = 0xFF;  // the channel the failure names (0xFF: none)
  float failure_value = 0.0f;  // what was measured there (Pa, a span error, or missing samples)
  std::array<float, layout::kPressureChannelCount> offset_pa{};  // each channel's reading at zero gauge
  std::array<std::int16_t, layout::kPressureChannelCount> span_error_e5{};

  template <class Self, class Visitor>
  static constexpr void visit_fields(Self& self, Visitor& visit) {
    visit(self.succeeded);
    visit(self.failure);
    visit(self.channel);
    visit(self.failure_value);
    visit(self.offset_pa);
    visit(self.span_error_e5);
  }
};

static_assert(ConfigChunk::kPayloadSize <= ValveCommand::kPayloadSize,
              "ConfigChunk must not raise the largest frame (receive buffers, frame_too_long)");

}  // namespace hmcl::telemetry
