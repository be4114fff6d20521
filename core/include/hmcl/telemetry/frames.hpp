// Messages of the serial protocol, version 2, and their framing.
//
// A frame on the wire is
//
//   COBS( version u8 | type u8 | sequence u32 | payload | crc16 u16 ) 0x00
//
// with every multi-byte field little-endian, floats sent as their IEEE-754
// binary32 bits, and the CRC (CRC-16/CCITT-FALSE, see crc16.hpp) computed over
// version..payload. COBS (see cobs.hpp) removes every 0x00 so that the single
// 0x00 after each frame delimits it. docs/formats.md, "Serial protocol
// (version 2)", is the reference for offsets, units and status bits.
//
// Serialisation writes and reads each field byte by byte: it never copies a
// struct, so neither the host's endianness nor its struct padding can leak
// onto the wire. Each message lists its fields once (visit_fields); encoder,
// decoder and the size check all walk that one list, so they cannot disagree.
//
// No heap, no exceptions, no RTTI: every buffer is a std::array sized by the
// constants below, and errors are returned as values.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <type_traits>

#include "hmcl/bench_layout.hpp"
#include "hmcl/codec/little_endian.hpp"
#include "hmcl/telemetry/cobs.hpp"
#include "hmcl/telemetry/crc16.hpp"

namespace hmcl::telemetry {

static_assert(std::numeric_limits<float>::is_iec559 && sizeof(float) == 4,
              "the protocol sends floats as IEEE-754 binary32 bits");

inline constexpr std::uint8_t kProtocolVersion = 2;
inline constexpr std::uint8_t kFrameDelimiter = 0x00;

// Index i of SensorSample::counts is layout::PressureChannel i (P1, P_LV,g,
// P_LV, P_AO,g, P_AO, P_LA,g, P_LA); index i of the valve arrays is
// layout::GasValve i (g1..g7).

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
};

// Bits of the `status` word of ValveCommand and Telemetry. Bits not defined
// here are sent as 0 and ignored by receivers, so later versions can add bits.
namespace status_bits {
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
inline constexpr std::uint16_t kDefinedMask = (1u << 14) - 1u;
inline constexpr unsigned kDefinedCount = 14;

// Name of status bit `bit` (0..15), or nullptr for a reserved bit.
[[nodiscard]] constexpr const char* name(unsigned bit) noexcept {
  constexpr std::array<const char*, kDefinedCount> kNames{
      "running",         "safe_state", "fault_latched", "sensor_fault",
      "estimator_fault", "overrun",    "watchdog_reset_seen", "config_fallback",
      "lockstep",        "output_saturated", "fill_limited", "eject_limited",
      "supply_limited",  "model_disagreement"};
  return bit < kNames.size() ? kNames[bit] : nullptr;
}
}  // namespace status_bits

inline constexpr std::uint16_t kFaultCodeNone = 0;  // fault codes proper belong to the supervisor

enum class CommandCode : std::uint8_t {
  start = 1,
  stop = 2,
  set_heart_rate_bpm = 3,
  set_v_ref_max_ml = 4,
  set_v_ref_min_ml = 5,
  set_p1_ref_mmhg = 6,
  clear_faults = 7,
  ping = 8,
};

enum class CommandResult : std::uint8_t {
  ok = 0,
  rejected_out_of_range = 1,
  rejected_while_faulted = 2,
  unknown_command = 3,
};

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

// ---------------------------------------------------------------------------
// Messages. Each lists its payload fields in wire order in visit_fields; the
// kPayloadSize stated here is checked against that list at compile time.

struct SensorSample {
  static constexpr MessageType kType = MessageType::sensor_sample;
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

struct ConfigAck {
  static constexpr MessageType kType = MessageType::config_ack;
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

template <class M>
concept WireMessage =
    std::same_as<M, SensorSample> || std::same_as<M, ValveCommand> || std::same_as<M, Telemetry> ||
    std::same_as<M, Command> || std::same_as<M, CommandAck> || std::same_as<M, FaultRecord> ||
    std::same_as<M, Hello> || std::same_as<M, ConfigChunk> || std::same_as<M, ConfigAck>;

// ---------------------------------------------------------------------------
// Byte packing.

namespace detail {

using codec::ByteReader;
using codec::ByteWriter;

// Counts the bytes a message's field list puts on the wire.
template <WireMessage M>
constexpr std::size_t counted_payload_size() noexcept {
  std::array<std::uint8_t, 0> nothing{};
  ByteWriter counter{nothing};
  const M message{};
  M::visit_fields(message, counter);
  return counter.size();
}

}  // namespace detail

static_assert(detail::counted_payload_size<SensorSample>() == SensorSample::kPayloadSize);
static_assert(detail::counted_payload_size<ValveCommand>() == ValveCommand::kPayloadSize);
static_assert(detail::counted_payload_size<Telemetry>() == Telemetry::kPayloadSize);
static_assert(detail::counted_payload_size<Command>() == Command::kPayloadSize);
static_assert(detail::counted_payload_size<CommandAck>() == CommandAck::kPayloadSize);
static_assert(detail::counted_payload_size<FaultRecord>() == FaultRecord::kPayloadSize);
static_assert(detail::counted_payload_size<Hello>() == Hello::kPayloadSize);
static_assert(detail::counted_payload_size<ConfigChunk>() == ConfigChunk::kPayloadSize);
static_assert(detail::counted_payload_size<ConfigAck>() == ConfigAck::kPayloadSize);
static_assert(ConfigChunk::kPayloadSize <= ValveCommand::kPayloadSize,
              "ConfigChunk must not raise the largest frame (receive buffers, frame_too_long)");

// ---------------------------------------------------------------------------
// Frame sizes.

inline constexpr std::size_t kHeaderSize = 6;  // version, type, sequence
inline constexpr std::size_t kCrcSize = 2;

// Payload size of a message type, 0 for a type this version does not know.
[[nodiscard]] constexpr std::size_t payload_size(MessageType type) noexcept {
  switch (type) {
    case MessageType::sensor_sample: return SensorSample::kPayloadSize;
    case MessageType::valve_command: return ValveCommand::kPayloadSize;
    case MessageType::telemetry: return Telemetry::kPayloadSize;
    case MessageType::command: return Command::kPayloadSize;
    case MessageType::command_ack: return CommandAck::kPayloadSize;
    case MessageType::fault_record: return FaultRecord::kPayloadSize;
    case MessageType::hello: return Hello::kPayloadSize;
    case MessageType::config_chunk: return ConfigChunk::kPayloadSize;
    case MessageType::config_ack: return ConfigAck::kPayloadSize;
  }
  return 0;
}

[[nodiscard]] constexpr bool is_known(MessageType type) noexcept { return payload_size(type) != 0; }

inline constexpr std::size_t kMaxPayloadSize = [] {
  std::size_t largest = 0;
  for (unsigned type = 0; type <= 0xFF; ++type) {
    const std::size_t size = payload_size(static_cast<MessageType>(type));
    if (size > largest) largest = size;
  }
  return largest;
}();

// Frame before COBS: header, payload, CRC.
inline constexpr std::size_t kMaxUnstuffedFrameSize = kHeaderSize + kMaxPayloadSize + kCrcSize;
// Frame after COBS, without the delimiter: what a receiver buffers.
inline constexpr std::size_t kMaxStuffedFrameSize = cobs::max_encoded_size(kMaxUnstuffedFrameSize);
// Bytes on the wire, delimiter included: the buffer size encode() needs.
inline constexpr std::size_t kMaxFrameSize = kMaxStuffedFrameSize + 1;

// Exact wire size of a frame of type M. Frames shorter than 254 bytes
// before stuffing always stuff to one byte more, so the size is fixed.
template <WireMessage M>
inline constexpr std::size_t kFrameSizeOf =
    cobs::max_encoded_size(kHeaderSize + M::kPayloadSize + kCrcSize) + 1;

static_assert(kMaxUnstuffedFrameSize < 254, "every frame is a single COBS block");

// ---------------------------------------------------------------------------
// Decoded messages.

// One slot per message type rather than a union: no lifetime rules to get
// wrong, and the extra ~130 bytes are nothing next to the clarity. The slot
// that `type` names is the one that holds the message.
struct Payloads {
  SensorSample sensor_sample{};
  ValveCommand valve_command{};
  Telemetry telemetry{};
  Command command{};
  CommandAck command_ack{};
  FaultRecord fault_record{};
  Hello hello{};
  ConfigChunk config_chunk{};
  ConfigAck config_ack{};
};

namespace detail {
template <WireMessage M, class P>
constexpr auto& payload_slot(P& payloads) noexcept {
  if constexpr (std::is_same_v<M, SensorSample>) return payloads.sensor_sample;
  else if constexpr (std::is_same_v<M, ValveCommand>) return payloads.valve_command;
  else if constexpr (std::is_same_v<M, Telemetry>) return payloads.telemetry;
  else if constexpr (std::is_same_v<M, Command>) return payloads.command;
  else if constexpr (std::is_same_v<M, CommandAck>) return payloads.command_ack;
  else if constexpr (std::is_same_v<M, FaultRecord>) return payloads.fault_record;
  else if constexpr (std::is_same_v<M, Hello>) return payloads.hello;
  else if constexpr (std::is_same_v<M, ConfigChunk>) return payloads.config_chunk;
  else return payloads.config_ack;
}
}  // namespace detail

struct Message {
  MessageType type{};  // 0 (no known type) until a message is stored
  std::uint32_t sequence = 0;
  Payloads payload{};

  // The payload if this message is an M, else nullptr.
  template <WireMessage M>
  [[nodiscard]] constexpr const M* get_if() const noexcept {
    return type == M::kType ? &detail::payload_slot<M>(payload) : nullptr;
  }
  template <WireMessage M>
  [[nodiscard]] constexpr M* get_if() noexcept {
    return type == M::kType ? &detail::payload_slot<M>(payload) : nullptr;
  }

  template <WireMessage M>
  [[nodiscard]] static constexpr Message from(const M& message, std::uint32_t sequence) noexcept {
    Message result{};
    result.type = M::kType;
    result.sequence = sequence;
    detail::payload_slot<M>(result.payload) = message;
    return result;
  }
};

// ---------------------------------------------------------------------------
// Errors.

enum class FrameError : std::uint8_t {
  none = 0,
  empty_frame,          // a delimiter with no bytes since the previous one
  frame_too_long,       // more bytes than the largest frame without a delimiter
  cobs_error,           // stuffing broken: corrupted or cut-off frame
  frame_too_short,      // fewer bytes than header and CRC
  crc_mismatch,         // corrupted frame
  unsupported_version,  // intact frame of another protocol version
  unknown_type,         // intact frame of a type this version does not know
  bad_length_for_type,  // intact frame whose payload length does not fit its type
};
inline constexpr std::size_t kFrameErrorCount = 9;  // including none

[[nodiscard]] constexpr const char* to_string(FrameError error) noexcept {
  switch (error) {
    case FrameError::none: return "no error";
    case FrameError::empty_frame: return "empty_frame: two 0x00 delimiters with nothing between them";
    case FrameError::frame_too_long: return "frame_too_long: no 0x00 delimiter within the largest frame size";
    case FrameError::cobs_error: return "cobs_error: COBS stuffing broken (corrupted or cut-off frame)";
    case FrameError::frame_too_short: return "frame_too_short: fewer bytes than header and CRC";
    case FrameError::crc_mismatch: return "crc_mismatch: CRC-16 does not match (corrupted frame)";
    case FrameError::unsupported_version: return "unsupported_version: frame of another protocol version";
    case FrameError::unknown_type: return "unknown_type: message type not defined in this protocol version";
    case FrameError::bad_length_for_type: return "bad_length_for_type: payload length does not match the message type";
  }
  return "unknown frame error";
}

[[nodiscard]] constexpr const char* to_string(MessageType type) noexcept {
  switch (type) {
    case MessageType::sensor_sample: return "SensorSample";
    case MessageType::valve_command: return "ValveCommand";
    case MessageType::telemetry: return "Telemetry";
    case MessageType::command: return "Command";
    case MessageType::command_ack: return "CommandAck";
    case MessageType::fault_record: return "FaultRecord";
    case MessageType::hello: return "Hello";
    case MessageType::config_chunk: return "ConfigChunk";
    case MessageType::config_ack: return "ConfigAck";
  }
  return "unknown message type";
}

[[nodiscard]] constexpr const char* to_string(CommandCode command) noexcept {
  switch (command) {
    case CommandCode::start: return "start";
    case CommandCode::stop: return "stop";
    case CommandCode::set_heart_rate_bpm: return "set_heart_rate_bpm";
    case CommandCode::set_v_ref_max_ml: return "set_v_ref_max_ml";
    case CommandCode::set_v_ref_min_ml: return "set_v_ref_min_ml";
    case CommandCode::set_p1_ref_mmhg: return "set_p1_ref_mmhg";
    case CommandCode::clear_faults: return "clear_faults";
    case CommandCode::ping: return "ping";
  }
  return "unknown command";
}

[[nodiscard]] constexpr const char* to_string(CommandResult result) noexcept {
  switch (result) {
    case CommandResult::ok: return "ok";
    case CommandResult::rejected_out_of_range: return "rejected_out_of_range";
    case CommandResult::rejected_while_faulted: return "rejected_while_faulted";
    case CommandResult::unknown_command: return "unknown_command";
  }
  return "unknown command result";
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

// ---------------------------------------------------------------------------
// Encoding.

enum class EncodeError : std::uint8_t {
  none = 0,
  output_too_small,  // the output span is shorter than the frame
  unknown_type,      // encode(Message) with a type this version does not know
};

struct EncodeResult {
  std::size_t size = 0;  // bytes written, delimiter included; 0 on error
  EncodeError error = EncodeError::none;

  [[nodiscard]] constexpr bool ok() const noexcept { return error == EncodeError::none; }
};

namespace detail {

// COBS-encodes an unstuffed frame into `out` and appends the delimiter.
constexpr EncodeResult stuff_and_delimit(std::span<const std::uint8_t> unstuffed,
                                         std::span<std::uint8_t> out) noexcept {
  const cobs::CobsResult stuffed = cobs::encode(unstuffed, out);
  if (!stuffed.ok() || stuffed.size >= out.size()) return {0, EncodeError::output_too_small};
  out[stuffed.size] = kFrameDelimiter;
  return {stuffed.size + 1, EncodeError::none};
}

}  // namespace detail

// Writes one complete frame (delimiter included) into `out`, which should
// hold kFrameSizeOf<M> (or simply kMaxFrameSize) bytes. On error nothing
// outside `out` is touched and its contents are unspecified.
template <WireMessage M>
[[nodiscard]] constexpr EncodeResult encode(const M& message, std::uint32_t sequence,
                                            std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, kHeaderSize + M::kPayloadSize + kCrcSize> unstuffed{};
  detail::ByteWriter writer{unstuffed};
  writer(kProtocolVersion);
  writer(M::kType);
  writer(sequence);
  M::visit_fields(message, writer);
  const auto checked = std::span<const std::uint8_t>{unstuffed}.first(unstuffed.size() - kCrcSize);
  writer(crc16::compute(checked));
  return detail::stuff_and_delimit(unstuffed, out);
}

// Re-encodes a decoded message (recorders, replay, forwarding).
[[nodiscard]] constexpr EncodeResult encode(const Message& message,
                                            std::span<std::uint8_t> out) noexcept {
  const Payloads& p = message.payload;
  switch (message.type) {
    case MessageType::sensor_sample: return encode(p.sensor_sample, message.sequence, out);
    case MessageType::valve_command: return encode(p.valve_command, message.sequence, out);
    case MessageType::telemetry: return encode(p.telemetry, message.sequence, out);
    case MessageType::command: return encode(p.command, message.sequence, out);
    case MessageType::command_ack: return encode(p.command_ack, message.sequence, out);
    case MessageType::fault_record: return encode(p.fault_record, message.sequence, out);
    case MessageType::hello: return encode(p.hello, message.sequence, out);
    case MessageType::config_chunk: return encode(p.config_chunk, message.sequence, out);
    case MessageType::config_ack: return encode(p.config_ack, message.sequence, out);
  }
  return {0, EncodeError::unknown_type};
}

// ---------------------------------------------------------------------------
// Decoding.

struct DecodeResult {
  FrameError error = FrameError::none;
  // Once the CRC has matched, `version`, `message.type` and
  // `message.sequence` hold what the frame says even if a later check fails,
  // so tools can say which frame was rejected.
  std::uint8_t version = 0;
  Message message{};

  [[nodiscard]] constexpr bool ok() const noexcept { return error == FrameError::none; }
};

namespace detail {

template <WireMessage M>
constexpr void read_payload(std::span<const std::uint8_t> payload, Payloads& payloads) noexcept {
  ByteReader reader{payload};
  M::visit_fields(payload_slot<M>(payloads), reader);
}

}  // namespace detail

// Decodes a frame after COBS: header, payload, CRC. The CRC is checked
// before anything else is believed, so line noise is reported as noise
// (crc_mismatch) and not as, say, a wrong version.
[[nodiscard]] constexpr DecodeResult decode_unstuffed(std::span<const std::uint8_t> unstuffed) noexcept {
  DecodeResult result{};
  if (unstuffed.size() < kHeaderSize + kCrcSize) {
    result.error = FrameError::frame_too_short;
    return result;
  }
  const std::size_t crc_offset = unstuffed.size() - kCrcSize;
  std::uint16_t received_crc = 0;
  detail::ByteReader{unstuffed.subspan(crc_offset)}(received_crc);
  if (crc16::compute(unstuffed.first(crc_offset)) != received_crc) {
    result.error = FrameError::crc_mismatch;
    return result;
  }

  detail::ByteReader header{unstuffed.first(kHeaderSize)};
  header(result.version);
  header(result.message.type);
  header(result.message.sequence);
  if (result.version != kProtocolVersion) {
    result.error = FrameError::unsupported_version;
    return result;
  }
  const std::size_t expected_payload_size = payload_size(result.message.type);
  if (expected_payload_size == 0) {
    result.error = FrameError::unknown_type;
    return result;
  }
  const auto payload = unstuffed.subspan(kHeaderSize, crc_offset - kHeaderSize);
  if (payload.size() != expected_payload_size) {
    result.error = FrameError::bad_length_for_type;
    return result;
  }

  Payloads& slots = result.message.payload;
  switch (result.message.type) {
    case MessageType::sensor_sample: detail::read_payload<SensorSample>(payload, slots); break;
    case MessageType::valve_command: detail::read_payload<ValveCommand>(payload, slots); break;
    case MessageType::telemetry: detail::read_payload<Telemetry>(payload, slots); break;
    case MessageType::command: detail::read_payload<Command>(payload, slots); break;
    case MessageType::command_ack: detail::read_payload<CommandAck>(payload, slots); break;
    case MessageType::fault_record: detail::read_payload<FaultRecord>(payload, slots); break;
    case MessageType::hello: detail::read_payload<Hello>(payload, slots); break;
    case MessageType::config_chunk: detail::read_payload<ConfigChunk>(payload, slots); break;
    case MessageType::config_ack: detail::read_payload<ConfigAck>(payload, slots); break;
  }
  return result;
}

// Decodes one frame as it came off the wire: the COBS bytes, with or without
// the trailing 0x00 delimiter (a stuffed frame never contains 0x00, so a
// final 0x00 can only be the delimiter).
[[nodiscard]] constexpr DecodeResult decode(std::span<const std::uint8_t> frame) noexcept {
  auto rejected = [](FrameError error) {
    DecodeResult result{};
    result.error = error;
    return result;
  };
  if (!frame.empty() && frame.back() == kFrameDelimiter) frame = frame.first(frame.size() - 1);
  if (frame.empty()) return rejected(FrameError::empty_frame);
  if (frame.size() > kMaxStuffedFrameSize) return rejected(FrameError::frame_too_long);
  std::array<std::uint8_t, kMaxUnstuffedFrameSize> unstuffed{};
  const cobs::CobsResult unstuffing = cobs::decode(frame, unstuffed);
  if (!unstuffing.ok()) {
    return rejected(unstuffing.error == cobs::CobsError::output_too_small ? FrameError::frame_too_long
                                                                           : FrameError::cobs_error);
  }
  return decode_unstuffed(std::span<const std::uint8_t>{unstuffed}.first(unstuffing.size));
}

}  // namespace hmcl::telemetry
