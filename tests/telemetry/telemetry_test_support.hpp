// Shared helpers for the serial protocol tests: a seeded random source,
// random messages of every type, bit-exact comparison, raw frame building.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "hmcl/telemetry/frames.hpp"

namespace hmcl::telemetry::test {

// Uses the raw mt19937 output (fully specified by the standard), not the
// <random> distributions (implementation-defined), so every standard
// library generates the same test data from a seed.
class TestRng {
 public:
  explicit TestRng(std::uint32_t seed) : engine_{seed} {}

  std::uint32_t u32() { return static_cast<std::uint32_t>(engine_()); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u32() >> 16); }
  std::uint8_t u8() { return static_cast<std::uint8_t>(u32() >> 24); }
  std::uint32_t below(std::uint32_t bound) { return static_cast<std::uint32_t>(
      (static_cast<std::uint64_t>(u32()) * bound) >> 32); }

  // Any float bit pattern, with the awkward ones (NaNs with payloads,
  // signalling NaN, infinities, signed zero, subnormals) made frequent.
  float f32() {
    static constexpr std::array<std::uint32_t, 10> kSpecialBits{
        0x7FC00000u,  // quiet NaN
        0xFFC00001u,  // negative quiet NaN with payload
        0x7F800001u,  // signalling NaN
        0x7FBFFFFFu,  // signalling NaN, all payload bits
        0x7F800000u,  // +inf
        0xFF800000u,  // -inf
        0x80000000u,  // -0
        0x00000001u,  // smallest subnormal
        0x807FFFFFu,  // largest negative subnormal
        0x7F7FFFFFu,  // largest finite
    };
    if (below(4) == 0) return std::bit_cast<float>(kSpecialBits[below(kSpecialBits.size())]);
    return std::bit_cast<float>(u32());
  }

  template <class E>
  E enum_value() { return static_cast<E>(u8()); }  // any byte, also undefined ones

 private:
  std::mt19937 engine_;
};

inline bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

template <std::size_t N>
bool same_bits(const std::array<float, N>& a, const std::array<float, N>& b) {
  for (std::size_t i = 0; i < N; ++i) if (!same_bits(a[i], b[i])) return false;
  return true;
}

// ---- random messages -------------------------------------------------------

template <class M> M random_message(TestRng& rng);

template <> inline SensorSample random_message<SensorSample>(TestRng& rng) {
  SensorSample m;
  for (auto& c : m.counts) c = rng.u16();  // full u16 range, not only 12 bits: the codec must not mask
  m.channel_valid_mask = rng.u8();
  return m;
}
template <> inline ValveCommand random_message<ValveCommand>(TestRng& rng) {
  ValveCommand m;
  for (auto& d : m.dac_codes) d = rng.u16();
  for (auto& g : m.conductance) g = rng.f32();
  m.status = rng.u16();
  m.fault_code = rng.u16();
  m.step_cycles = rng.u32();
  return m;
}
template <> inline Telemetry random_message<Telemetry>(TestRng& rng) {
  Telemetry m;
  m.time_s = rng.f32();
  m.v_lv_estimate_ml = rng.f32();
  m.v_ref_ml = rng.f32();
  m.p1_mmhg = rng.f32();
  m.p_lv_mmhg = rng.f32();
  m.p_lv_gas_mmhg = rng.f32();
  m.p_ao_mmhg = rng.f32();
  m.p_la_mmhg = rng.f32();
  m.collective_capacitance_mg_per_mmhg = rng.f32();
  m.heart_rate_bpm = rng.f32();
  m.status = rng.u16();
  m.fault_code = rng.u16();
  m.step_cycles_max = rng.u32();
  m.r_ao_estimate_dyn_s_cm5 = rng.f32();
  m.r_sys_estimate_dyn_s_cm5 = rng.f32();
  m.r_mitral_estimate_dyn_s_cm5 = rng.f32();
  return m;
}
template <> inline Command random_message<Command>(TestRng& rng) {
  Command m;
  m.command = rng.enum_value<CommandCode>();
  m.value = rng.f32();
  return m;
}
template <> inline CommandAck random_message<CommandAck>(TestRng& rng) {
  CommandAck m;
  m.command = rng.enum_value<CommandCode>();
  m.result = rng.enum_value<CommandResult>();
  m.value = rng.f32();
  return m;
}
template <> inline FaultRecord random_message<FaultRecord>(TestRng& rng) {
  FaultRecord m;
  m.fault_kind = rng.enum_value<FaultKind>();
  m.boot_count = rng.u32();
  m.pc = rng.u32();
  m.lr = rng.u32();
  m.psr = rng.u32();
  m.cfsr = rng.u32();
  m.hfsr = rng.u32();
  m.mmfar = rng.u32();
  m.bfar = rng.u32();
  return m;
}
template <> inline Hello random_message<Hello>(TestRng& rng) {
  Hello m;
  m.firmware_version = rng.u32();
  m.protocol_version = rng.u8();
  m.config_crc = rng.u16();
  m.board_id = rng.enum_value<BoardId>();
  return m;
}

template <> inline ConfigChunk random_message<ConfigChunk>(TestRng& rng) {
  ConfigChunk m;
  m.total_length = rng.u16();
  m.offset = rng.u16();
  m.length = rng.u8();  // any byte, also > kConfigChunkDataSize: the codec carries it, the target judges it
  for (auto& byte : m.data) byte = rng.u8();
  return m;
}
template <> inline ConfigAck random_message<ConfigAck>(TestRng& rng) {
  ConfigAck m;
  m.result = rng.enum_value<ConfigResult>();
  m.blob_error = rng.u8();
  m.field = rng.u8();
  m.index = rng.u8();
  m.next_offset = rng.u16();
  m.config_crc = rng.u16();
  return m;
}

template <> inline LinkStatus random_message<LinkStatus>(TestRng& rng) {
  LinkStatus m;
  m.valve_commands_dropped = rng.u32();
  m.telemetry_dropped = rng.u32();
  m.command_acks_dropped = rng.u32();
  m.config_acks_dropped = rng.u32();
  m.receive_bytes_lost = rng.u32();
  m.frames_received = rng.u32();
  m.frame_errors = rng.u32();
  m.commands_received = rng.u32();
  m.samples_received = rng.u32();
  m.config_chunks_received = rng.u32();
  return m;
}
template <> inline CalibrationReport random_message<CalibrationReport>(TestRng& rng) {
  CalibrationReport m;
  m.succeeded = rng.u8();
  m.failure = rng.u8();
  m.channel = rng.u8();
  m.failure_value = rng.f32();
  for (auto& v : m.offset_pa) v = rng.f32();
  for (auto& v : m.span_error_e5) v = static_cast<std::int16_t>(rng.u16());
  return m;
}

// A random message of a random type, as a Message.
inline Message random_any_message(TestRng& rng) {
  const std::uint32_t sequence = rng.u32();
  switch (rng.below(11)) {
    case 9: return Message::from(random_message<CalibrationReport>(rng), sequence);
    case 8: return Message::from(random_message<LinkStatus>(rng), sequence);
    case 6: return Message::from(random_message<ConfigChunk>(rng), sequence);
    case 7: return Message::from(random_message<ConfigAck>(rng), sequence);
    case 0: return Message::from(random_message<SensorSample>(rng), sequence);
    case 1: return Message::from(random_message<ValveCommand>(rng), sequence);
    case 2: return Message::from(random_message<Telemetry>(rng), sequence);
    case 3: return Message::from(random_message<Command>(rng), sequence);
    case 4: return Message::from(random_message<CommandAck>(rng), sequence);
    case 5: return Message::from(random_message<FaultRecord>(rng), sequence);
    default: return Message::from(random_message<Hello>(rng), sequence);
  }
}

// ---- bit-exact comparison, naming the first differing field ----------------

#define HMCL_SAME(field, equal)                                                   \
  if (!(equal)) return ::testing::AssertionFailure() << "field " #field " differs"

inline ::testing::AssertionResult identical(const SensorSample& a, const SensorSample& b) {
  HMCL_SAME(counts, a.counts == b.counts);
  HMCL_SAME(channel_valid_mask, a.channel_valid_mask == b.channel_valid_mask);
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const ValveCommand& a, const ValveCommand& b) {
  HMCL_SAME(dac_codes, a.dac_codes == b.dac_codes);
  HMCL_SAME(conductance, same_bits(a.conductance, b.conductance));
  HMCL_SAME(status, a.status == b.status);
  HMCL_SAME(fault_code, a.fault_code == b.fault_code);
  HMCL_SAME(step_cycles, a.step_cycles == b.step_cycles);
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const Telemetry& a, const Telemetry& b) {
  HMCL_SAME(time_s, same_bits(a.time_s, b.time_s));
  HMCL_SAME(v_lv_estimate_ml, same_bits(a.v_lv_estimate_ml, b.v_lv_estimate_ml));
  HMCL_SAME(v_ref_ml, same_bits(a.v_ref_ml, b.v_ref_ml));
  HMCL_SAME(p1_mmhg, same_bits(a.p1_mmhg, b.p1_mmhg));
  HMCL_SAME(p_lv_mmhg, same_bits(a.p_lv_mmhg, b.p_lv_mmhg));
  HMCL_SAME(p_lv_gas_mmhg, same_bits(a.p_lv_gas_mmhg, b.p_lv_gas_mmhg));
  HMCL_SAME(p_ao_mmhg, same_bits(a.p_ao_mmhg, b.p_ao_mmhg));
  HMCL_SAME(p_la_mmhg, same_bits(a.p_la_mmhg, b.p_la_mmhg));
  HMCL_SAME(collective_capacitance_mg_per_mmhg,
            same_bits(a.collective_capacitance_mg_per_mmhg, b.collective_capacitance_mg_per_mmhg));
  HMCL_SAME(heart_rate_bpm, same_bits(a.heart_rate_bpm, b.heart_rate_bpm));
  HMCL_SAME(status, a.status == b.status);
  HMCL_SAME(fault_code, a.fault_code == b.fault_code);
  HMCL_SAME(step_cycles_max, a.step_cycles_max == b.step_cycles_max);
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const Command& a, const Command& b) {
  HMCL_SAME(command, a.command == b.command);
  HMCL_SAME(value, same_bits(a.value, b.value));
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const CommandAck& a, const CommandAck& b) {
  HMCL_SAME(command, a.command == b.command);
  HMCL_SAME(result, a.result == b.result);
  HMCL_SAME(value, same_bits(a.value, b.value));
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const FaultRecord& a, const FaultRecord& b) {
  HMCL_SAME(fault_kind, a.fault_kind == b.fault_kind);
  HMCL_SAME(boot_count, a.boot_count == b.boot_count);
  HMCL_SAME(pc, a.pc == b.pc);
  HMCL_SAME(lr, a.lr == b.lr);
  HMCL_SAME(psr, a.psr == b.psr);
  HMCL_SAME(cfsr, a.cfsr == b.cfsr);
  HMCL_SAME(hfsr, a.hfsr == b.hfsr);
  HMCL_SAME(mmfar, a.mmfar == b.mmfar);
  HMCL_SAME(bfar, a.bfar == b.bfar);
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const Hello& a, const Hello& b) {
  HMCL_SAME(firmware_version, a.firmware_version == b.firmware_version);
  HMCL_SAME(protocol_version, a.protocol_version == b.protocol_version);
  HMCL_SAME(config_crc, a.config_crc == b.config_crc);
  HMCL_SAME(board_id, a.board_id == b.board_id);
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const ConfigChunk& a, const ConfigChunk& b) {
  HMCL_SAME(total_length, a.total_length == b.total_length);
  HMCL_SAME(offset, a.offset == b.offset);
  HMCL_SAME(length, a.length == b.length);
  HMCL_SAME(data, a.data == b.data);
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const ConfigAck& a, const ConfigAck& b) {
  HMCL_SAME(result, a.result == b.result);
  HMCL_SAME(blob_error, a.blob_error == b.blob_error);
  HMCL_SAME(field, a.field == b.field);
  HMCL_SAME(index, a.index == b.index);
  HMCL_SAME(next_offset, a.next_offset == b.next_offset);
  HMCL_SAME(config_crc, a.config_crc == b.config_crc);
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const LinkStatus& a, const LinkStatus& b) {
  HMCL_SAME(valve_commands_dropped, a.valve_commands_dropped == b.valve_commands_dropped);
  HMCL_SAME(telemetry_dropped, a.telemetry_dropped == b.telemetry_dropped);
  HMCL_SAME(command_acks_dropped, a.command_acks_dropped == b.command_acks_dropped);
  HMCL_SAME(config_acks_dropped, a.config_acks_dropped == b.config_acks_dropped);
  HMCL_SAME(receive_bytes_lost, a.receive_bytes_lost == b.receive_bytes_lost);
  HMCL_SAME(frames_received, a.frames_received == b.frames_received);
  HMCL_SAME(frame_errors, a.frame_errors == b.frame_errors);
  HMCL_SAME(commands_received, a.commands_received == b.commands_received);
  HMCL_SAME(samples_received, a.samples_received == b.samples_received);
  HMCL_SAME(config_chunks_received, a.config_chunks_received == b.config_chunks_received);
  return ::testing::AssertionSuccess();
}
inline ::testing::AssertionResult identical(const CalibrationReport& a, const CalibrationReport& b) {
  HMCL_SAME(succeeded, a.succeeded == b.succeeded);
  HMCL_SAME(failure, a.failure == b.failure);
  HMCL_SAME(channel, a.channel == b.channel);
  HMCL_SAME(failure_value, same_bits(a.failure_value, b.failure_value));
  for (std::size_t i = 0; i < a.offset_pa.size(); ++i) HMCL_SAME(offset_pa, same_bits(a.offset_pa[i], b.offset_pa[i]));
  HMCL_SAME(span_error_e5, a.span_error_e5 == b.span_error_e5);
  return ::testing::AssertionSuccess();
}
#undef HMCL_SAME

// Compares type, sequence and the payload the type names.
inline ::testing::AssertionResult identical(const Message& a, const Message& b) {
  if (a.type != b.type) {
    return ::testing::AssertionFailure() << "type " << int(a.type) << " vs " << int(b.type);
  }
  if (a.sequence != b.sequence) {
    return ::testing::AssertionFailure() << "sequence " << a.sequence << " vs " << b.sequence;
  }
  ::testing::AssertionResult same = ::testing::AssertionFailure() << "unknown type " << int(a.type);
  AllFrames::visit(a.type, [&](auto frame) {
    using M = typename decltype(frame)::type;
    same = identical(a.payload.get<M>(), b.payload.get<M>());
  });
  return same;
}

// ---- frame building --------------------------------------------------------

using Bytes = std::vector<std::uint8_t>;

template <class M>
Bytes wire_frame(const M& message, std::uint32_t sequence) {
  std::array<std::uint8_t, kMaxFrameSize> out{};
  const EncodeResult encoded = encode(message, sequence, out);
  EXPECT_TRUE(encoded.ok());
  return Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(encoded.size));
}

inline Bytes wire_frame(const Message& message) {
  std::array<std::uint8_t, kMaxFrameSize> out{};
  const EncodeResult encoded = encode(message, out);
  EXPECT_TRUE(encoded.ok());
  return Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(encoded.size));
}

// The frame before COBS (version .. crc), from a complete wire frame.
inline Bytes unstuff(const Bytes& frame) {
  Bytes raw(frame.size());
  EXPECT_FALSE(frame.empty());
  EXPECT_EQ(frame.back(), 0x00);
  const auto body = std::span<const std::uint8_t>(frame).first(frame.size() - 1);
  const cobs::CobsResult r = cobs::decode(body, raw);
  EXPECT_TRUE(r.ok());
  raw.resize(r.size);
  return raw;
}

// Builds a wire frame by hand from version..payload: appends the CRC (LE),
// stuffs and delimits. Lets tests make frames the encoder refuses to make.
inline Bytes seal(Bytes unstuffed) {
  const std::uint16_t crc = crc16::compute(unstuffed);
  unstuffed.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  unstuffed.push_back(static_cast<std::uint8_t>(crc >> 8));
  Bytes frame(cobs::max_encoded_size(unstuffed.size()) + 1);
  const cobs::CobsResult r = cobs::encode(unstuffed, frame);
  EXPECT_TRUE(r.ok());
  frame.resize(r.size);
  frame.push_back(0x00);
  return frame;
}

inline Bytes header(std::uint8_t version, std::uint8_t type, std::uint32_t sequence) {
  return {version, type, static_cast<std::uint8_t>(sequence), static_cast<std::uint8_t>(sequence >> 8),
          static_cast<std::uint8_t>(sequence >> 16), static_cast<std::uint8_t>(sequence >> 24)};
}

inline std::string hex(std::span<const std::uint8_t> bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string text;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i != 0) text += ' ';
    text += kDigits[bytes[i] >> 4];
    text += kDigits[bytes[i] & 0xF];
  }
  return text;
}

}  // namespace hmcl::telemetry::test
