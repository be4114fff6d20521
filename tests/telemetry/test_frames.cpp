#include "hmcl/telemetry/frames.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "hmcl/model/bench_state.hpp"
#include "telemetry_test_support.hpp"

namespace hmcl::telemetry {
namespace {

using test::Bytes;

std::uint16_t le16(const Bytes& raw, std::size_t offset) {
  return static_cast<std::uint16_t>(raw.at(offset) | (raw.at(offset + 1) << 8));
}
std::uint32_t le32(const Bytes& raw, std::size_t offset) {
  return static_cast<std::uint32_t>(raw.at(offset)) | (static_cast<std::uint32_t>(raw.at(offset + 1)) << 8) |
         (static_cast<std::uint32_t>(raw.at(offset + 2)) << 16) | (static_cast<std::uint32_t>(raw.at(offset + 3)) << 24);
}
std::uint32_t bits(float value) { return std::bit_cast<std::uint32_t>(value); }

Bytes with_payload(Bytes head, std::size_t payload_bytes, std::uint8_t fill = 0x5A) {
  head.insert(head.end(), payload_bytes, fill);
  return head;
}

// ---- sizes -------------------------------------------------------------------

TEST(Frames, SizesMatchTheSpecification) {
  EXPECT_EQ(SensorSample::kPayloadSize, 7u * 2 + 1);
  EXPECT_EQ(ValveCommand::kPayloadSize, 7u * 2 + 7 * 4 + 2 + 2 + 4);
  EXPECT_EQ(Telemetry::kPayloadSize, 10u * 4 + 2 + 2 + 4 + 3 * 4);
  EXPECT_EQ(Command::kPayloadSize, 1u + 4);
  EXPECT_EQ(CommandAck::kPayloadSize, 1u + 1 + 4);
  EXPECT_EQ(FaultRecord::kPayloadSize, 1u + 8 * 4);
  EXPECT_EQ(Hello::kPayloadSize, 4u + 1 + 2 + 1);
  EXPECT_EQ(ConfigChunk::kPayloadSize, 2u + 2 + 1 + kConfigChunkDataSize);
  EXPECT_EQ(ConfigAck::kPayloadSize, 1u + 1 + 1 + 1 + 2 + 2);
  EXPECT_EQ(CalibrationReport::kPayloadSize, 1u + 1 + 1 + 4 + 7 * 4 + 7 * 2);
  EXPECT_LE(CalibrationReport::kPayloadSize, ValveCommand::kPayloadSize) << "it does not raise the largest frame";
  EXPECT_EQ(kConfigChunkDataSize, 45u);
  EXPECT_EQ(ConfigChunk::kPayloadSize, ValveCommand::kPayloadSize) << "ConfigChunk is as large as ValveCommand";
  EXPECT_EQ(kMaxPayloadSize, Telemetry::kPayloadSize) << "Telemetry, with the resistance estimates, is the largest";
  EXPECT_EQ(kMaxUnstuffedFrameSize, 68u);
  EXPECT_EQ(kMaxStuffedFrameSize, 69u);
  EXPECT_EQ(kMaxFrameSize, 70u);
  EXPECT_EQ(kFrameSizeOf<Command>, 15u);
  EXPECT_EQ(kFrameSizeOf<ConfigChunk>, 60u);
  EXPECT_EQ(kFrameSizeOf<ConfigAck>, 18u);
  EXPECT_EQ(payload_size(static_cast<MessageType>(0x00)), 0u);
  EXPECT_EQ(payload_size(MessageType::config_chunk), 50u);
  EXPECT_EQ(payload_size(MessageType::config_ack), 8u);
  EXPECT_EQ(LinkStatus::kPayloadSize, 10u * 4);
  EXPECT_EQ(kFrameSizeOf<LinkStatus>, 50u);
  EXPECT_EQ(payload_size(MessageType::link_status), 40u);
  EXPECT_EQ(payload_size(MessageType::calibration_report), 49u);
  EXPECT_EQ(payload_size(static_cast<MessageType>(0x0C)), 0u);
}

// ---- the frame list ------------------------------------------------------------

// The specification's name of each MessageType, spelled out here so that
// -Wswitch flags an enumerator this test does not know.
const char* specified_name(MessageType type) {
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
    case MessageType::link_status: return "LinkStatus";
    case MessageType::calibration_report: return "CalibrationReport";
  }
  return nullptr;
}

TEST(FrameList, HasAMessageForEveryMessageTypeAndNoOther) {
  std::size_t specified = 0;
  for (unsigned byte = 0; byte <= 0xFF; ++byte) {
    const auto type = static_cast<MessageType>(byte);
    const char* name = specified_name(type);
    EXPECT_EQ(is_known(type), name != nullptr) << "type 0x" << std::hex << byte;
    if (name == nullptr) continue;
    ++specified;
    EXPECT_STREQ(to_string(type), name);
  }
  EXPECT_EQ(AllFrames::kCount, specified);
  EXPECT_STREQ(to_string(static_cast<MessageType>(0x0C)), "unknown message type");
}

// ---- round trips of every type -----------------------------------------------

template <class M>
class FrameRoundTrip : public ::testing::Test {};
using AllMessages = AllFrames::Apply<::testing::Types>;
TYPED_TEST_SUITE(FrameRoundTrip, AllMessages);

TYPED_TEST(FrameRoundTrip, RandomFieldsSurviveBitForBit) {
  using M = TypeParam;
  test::TestRng rng{0x5EED0000u + static_cast<std::uint32_t>(M::kType)};
  for (int i = 0; i < 2000; ++i) {
    const M original = test::random_message<M>(rng);
    const std::uint32_t sequence = rng.u32();
    const Bytes frame = test::wire_frame(original, sequence);
    ASSERT_EQ(frame.size(), kFrameSizeOf<M>);
    ASSERT_EQ(frame.back(), 0x00);
    ASSERT_EQ(std::count(frame.begin(), frame.end() - 1, 0), 0) << "a zero inside a stuffed frame";

    const DecodeResult decoded = decode(frame);
    ASSERT_TRUE(decoded.ok()) << to_string(decoded.error);
    EXPECT_EQ(decoded.version, kProtocolVersion);
    EXPECT_EQ(decoded.message.type, M::kType);
    EXPECT_EQ(decoded.message.sequence, sequence);
    const M* payload = decoded.message.template get_if<M>();
    ASSERT_NE(payload, nullptr);
    ASSERT_TRUE(test::identical(*payload, original)) << "message " << i;

    // Re-encoding the decoded Message gives the same bytes (recorder/replay path).
    ASSERT_EQ(test::wire_frame(decoded.message), frame);
  }
}

TYPED_TEST(FrameRoundTrip, PayloadSizeOfItsTypeIsItsOwn) {
  using M = TypeParam;
  EXPECT_EQ(payload_size(M::kType), M::kPayloadSize);
  EXPECT_STREQ(to_string(M::kType), M::kName);
  EXPECT_LE(kFrameSizeOf<M>, kMaxFrameSize);
}

TYPED_TEST(FrameRoundTrip, GetIfRefusesOtherTypes) {
  using M = TypeParam;
  test::TestRng rng{1};
  const Message message = Message::from(test::random_message<M>(rng), 9);
  EXPECT_NE(message.template get_if<M>(), nullptr);
  const int others_visible = [&]<class... Frames>(FrameList<Frames...>) {
    return ((!std::is_same_v<M, Frames> && message.template get_if<Frames>() != nullptr) + ...);
  }(AllFrames{});
  EXPECT_EQ(others_visible, 0);
  EXPECT_EQ(Message{}.template get_if<M>(), nullptr) << "a default Message holds no message";
}

TEST(Frames, SpecialFloatBitsArePreservedExactly) {
  const std::uint32_t specials[] = {0x7FC00000u, 0xFFC00001u, 0x7F800001u, 0x7FBFFFFFu, 0xFFFFFFFFu,
                                    0x7F800000u, 0xFF800000u, 0x80000000u, 0x00000001u, 0x807FFFFFu};
  for (const std::uint32_t pattern : specials) {
    const float value = std::bit_cast<float>(pattern);
    ValveCommand valves;
    valves.conductance.fill(value);
    Telemetry telemetry;
    telemetry.p_lv_mmhg = value;
    telemetry.heart_rate_bpm = value;
    Command command{CommandCode::set_p1_ref_mmhg, value};

    const DecodeResult v = decode(test::wire_frame(valves, 1));
    const DecodeResult t = decode(test::wire_frame(telemetry, 2));
    const DecodeResult c = decode(test::wire_frame(command, 3));
    ASSERT_TRUE(v.ok() && t.ok() && c.ok());
    for (const float g : v.message.get_if<ValveCommand>()->conductance) EXPECT_EQ(bits(g), pattern);
    EXPECT_EQ(bits(t.message.get_if<Telemetry>()->p_lv_mmhg), pattern);
    EXPECT_EQ(bits(t.message.get_if<Telemetry>()->heart_rate_bpm), pattern);
    EXPECT_EQ(bits(c.message.get_if<Command>()->value), pattern);
  }
}

// ---- wire layout: offsets as documented in docs/formats.md -------------------

// Checks the header and CRC of an unstuffed frame and returns the payload
// offset (6) for the field checks.
void expect_envelope(const Bytes& raw, MessageType type, std::uint32_t sequence, std::size_t payload) {
  ASSERT_EQ(raw.size(), 6 + payload + 2);
  EXPECT_EQ(raw[0], kProtocolVersion) << "version";
  EXPECT_EQ(raw[1], static_cast<std::uint8_t>(type)) << "type";
  EXPECT_EQ(le32(raw, 2), sequence) << "sequence LE at 2";
  EXPECT_EQ(le16(raw, raw.size() - 2), crc16::compute(std::span(raw).first(raw.size() - 2))) << "crc LE at end";
}
constexpr std::size_t P = 6;  // payload offset in the unstuffed frame

TEST(WireLayout, SensorSample) {
  SensorSample m;
  for (std::size_t i = 0; i < 7; ++i) m.counts[i] = static_cast<std::uint16_t>(0x0A01 + 0x0101 * i);
  m.channel_valid_mask = 0x7F;
  const Bytes raw = test::unstuff(test::wire_frame(m, 0x04030201u));
  expect_envelope(raw, MessageType::sensor_sample, 0x04030201u, 15);
  EXPECT_EQ(raw[2], 0x01) << "sequence is little-endian";
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(le16(raw, P + 2 * i), m.counts[i]) << "counts[" << i << "]";
  EXPECT_EQ(raw[P + 14], 0x7F);
}

TEST(WireLayout, ValveCommand) {
  ValveCommand m;
  for (std::size_t i = 0; i < 7; ++i) {
    m.dac_codes[i] = static_cast<std::uint16_t>(0x1100 + i);
    m.conductance[i] = 1.0e-9f * static_cast<float>(i + 1);
  }
  m.status = status_bits::kRunning | status_bits::kOverrun;
  m.fault_code = 0xBEEF;
  m.step_cycles = 0x00012345u;
  const Bytes raw = test::unstuff(test::wire_frame(m, 7));
  expect_envelope(raw, MessageType::valve_command, 7, 50);
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(le16(raw, P + 2 * i), m.dac_codes[i]) << "dac_codes[" << i << "]";
    EXPECT_EQ(le32(raw, P + 14 + 4 * i), bits(m.conductance[i])) << "conductance[" << i << "]";
  }
  EXPECT_EQ(le16(raw, P + 42), m.status);
  EXPECT_EQ(le16(raw, P + 44), 0xBEEF);
  EXPECT_EQ(le32(raw, P + 46), 0x00012345u);
}

TEST(WireLayout, Telemetry) {
  Telemetry m;
  m.time_s = 1.5f;
  m.v_lv_estimate_ml = 120.0f;
  m.v_ref_ml = 121.0f;
  m.p1_mmhg = 300.0f;
  m.p_lv_mmhg = 110.0f;
  m.p_lv_gas_mmhg = 100.0f;
  m.p_ao_mmhg = 90.0f;
  m.p_la_mmhg = 8.0f;
  m.collective_capacitance_mg_per_mmhg = 1.25f;
  m.heart_rate_bpm = 72.0f;
  m.status = 0x0101;
  m.fault_code = 0x0203;
  m.step_cycles_max = 7999;
  m.r_ao_estimate_dyn_s_cm5 = 34.5f;
  m.r_sys_estimate_dyn_s_cm5 = 1499.0f;
  m.r_mitral_estimate_dyn_s_cm5 = 66.5f;
  const Bytes raw = test::unstuff(test::wire_frame(m, 0xFFFFFFFFu));
  expect_envelope(raw, MessageType::telemetry, 0xFFFFFFFFu, 60);
  const float floats[] = {m.time_s,    m.v_lv_estimate_ml, m.v_ref_ml,  m.p1_mmhg,
                          m.p_lv_mmhg, m.p_lv_gas_mmhg,    m.p_ao_mmhg, m.p_la_mmhg,
                          m.collective_capacitance_mg_per_mmhg, m.heart_rate_bpm};
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(le32(raw, P + 4 * i), bits(floats[i])) << "float field " << i;
  EXPECT_EQ(le16(raw, P + 40), 0x0101);
  EXPECT_EQ(le16(raw, P + 42), 0x0203);
  EXPECT_EQ(le32(raw, P + 44), 7999u);
  EXPECT_EQ(le32(raw, P + 48), bits(m.r_ao_estimate_dyn_s_cm5));
  EXPECT_EQ(le32(raw, P + 52), bits(m.r_sys_estimate_dyn_s_cm5));
  EXPECT_EQ(le32(raw, P + 56), bits(m.r_mitral_estimate_dyn_s_cm5));
}

TEST(WireLayout, CommandAndAck) {
  const Bytes command = test::unstuff(test::wire_frame(Command{CommandCode::set_v_ref_min_ml, 50.0f}, 3));
  expect_envelope(command, MessageType::command, 3, 5);
  EXPECT_EQ(command[P + 0], 5);
  EXPECT_EQ(le32(command, P + 1), bits(50.0f));

  const Bytes ack = test::unstuff(
      test::wire_frame(CommandAck{CommandCode::set_v_ref_min_ml, CommandResult::rejected_out_of_range, 40.0f}, 4));
  expect_envelope(ack, MessageType::command_ack, 4, 6);
  EXPECT_EQ(ack[P + 0], 5);
  EXPECT_EQ(ack[P + 1], 1);
  EXPECT_EQ(le32(ack, P + 2), bits(40.0f));
}

TEST(WireLayout, FaultRecord) {
  FaultRecord m{FaultKind::busfault, 12, 0x08001234u, 0xFFFFFFF9u, 0x21000000u,
                0x00008200u, 0x40000000u, 0xE000ED34u, 0x2004FFF0u};
  const Bytes raw = test::unstuff(test::wire_frame(m, 0));
  expect_envelope(raw, MessageType::fault_record, 0, 33);
  EXPECT_EQ(raw[P + 0], 3);
  EXPECT_EQ(le32(raw, P + 1), 12u);
  EXPECT_EQ(le32(raw, P + 5), 0x08001234u);
  EXPECT_EQ(le32(raw, P + 9), 0xFFFFFFF9u);
  EXPECT_EQ(le32(raw, P + 13), 0x21000000u);
  EXPECT_EQ(le32(raw, P + 17), 0x00008200u);
  EXPECT_EQ(le32(raw, P + 21), 0x40000000u);
  EXPECT_EQ(le32(raw, P + 25), 0xE000ED34u);
  EXPECT_EQ(le32(raw, P + 29), 0x2004FFF0u);
}

TEST(WireLayout, Hello) {
  Hello m{make_firmware_version(0, 1, 2), kProtocolVersion, 0xC1C2, BoardId::stm32f746g_disco};
  const Bytes raw = test::unstuff(test::wire_frame(m, 0));
  expect_envelope(raw, MessageType::hello, 0, 8);
  EXPECT_EQ(le32(raw, P + 0), 0x00010002u);
  EXPECT_EQ(raw[P + 4], kProtocolVersion);
  EXPECT_EQ(le16(raw, P + 5), 0xC1C2);
  EXPECT_EQ(raw[P + 7], 1);
}

TEST(WireLayout, ConfigChunk) {
  ConfigChunk m{};
  m.total_length = 727;
  m.offset = 0x0102;
  m.length = 3;
  m.data[0] = 0xA1;
  m.data[1] = 0xA2;
  m.data[2] = 0xA3;
  m.data[44] = 0xEE;  // carried even beyond `length`; the target ignores it
  const Bytes raw = test::unstuff(test::wire_frame(m, 21));
  expect_envelope(raw, MessageType::config_chunk, 21, 50);
  EXPECT_EQ(le16(raw, P + 0), 727);
  EXPECT_EQ(le16(raw, P + 2), 0x0102);
  EXPECT_EQ(raw[P + 4], 3);
  EXPECT_EQ(raw[P + 5], 0xA1);
  EXPECT_EQ(raw[P + 6], 0xA2);
  EXPECT_EQ(raw[P + 7], 0xA3);
  EXPECT_EQ(raw[P + 8], 0x00);
  EXPECT_EQ(raw[P + 49], 0xEE);
}

TEST(WireLayout, ConfigAck) {
  const ConfigAck m{ConfigResult::rejected_invalid_blob, 7, 42, 3, 0x0405, 0xDA5F};
  const Bytes raw = test::unstuff(test::wire_frame(m, 22));
  expect_envelope(raw, MessageType::config_ack, 22, 8);
  EXPECT_EQ(raw[P + 0], 5);
  EXPECT_EQ(raw[P + 1], 7);
  EXPECT_EQ(raw[P + 2], 42);
  EXPECT_EQ(raw[P + 3], 3);
  EXPECT_EQ(le16(raw, P + 4), 0x0405);
  EXPECT_EQ(le16(raw, P + 6), 0xDA5F);
}

TEST(WireLayout, CalibrationReport) {
  CalibrationReport m{};
  m.succeeded = 0;
  m.failure = 6;  // stuck
  m.channel = 2;
  m.failure_value = 1.5f;
  m.offset_pa = {1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f};
  m.span_error_e5 = {-1, 2, -3, 4, -5, 6, -32767};
  const Bytes raw = test::unstuff(test::wire_frame(m, 23));
  expect_envelope(raw, MessageType::calibration_report, 23, 49);
  EXPECT_EQ(raw[P + 0], 0);
  EXPECT_EQ(raw[P + 1], 6);
  EXPECT_EQ(raw[P + 2], 2);
  EXPECT_EQ(le32(raw, P + 3), std::bit_cast<std::uint32_t>(1.5f));
  EXPECT_EQ(le32(raw, P + 7), std::bit_cast<std::uint32_t>(1.0f));
  EXPECT_EQ(le32(raw, P + 31), std::bit_cast<std::uint32_t>(7.0f));
  EXPECT_EQ(le16(raw, P + 35), 0xFFFF);  // −1, two's complement
  EXPECT_EQ(le16(raw, P + 37), 2);
  EXPECT_EQ(le16(raw, P + 47), 0x8001);  // −32767
}

// ---- corruption --------------------------------------------------------------

TYPED_TEST(FrameRoundTrip, EverySingleBitFlipIsRejectedAsCorruption) {
  using M = TypeParam;
  test::TestRng rng{0xF1190000u + static_cast<std::uint32_t>(M::kType)};
  std::size_t flips = 0;
  for (int i = 0; i < 40; ++i) {
    const Bytes frame = test::wire_frame(test::random_message<M>(rng), rng.u32());
    for (std::size_t bit = 0; bit < frame.size() * 8; ++bit) {  // the delimiter's bits too
      Bytes damaged = frame;
      damaged[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
      const DecodeResult r = decode(damaged);
      ASSERT_FALSE(r.ok()) << "flip of bit " << bit << " accepted, message " << i;
      const bool corrupt = r.error == FrameError::crc_mismatch || r.error == FrameError::cobs_error;
      // A flipped delimiter makes the frame one byte longer, which for the
      // largest type is longer than any frame may be.
      const bool delimiter_hit = bit / 8 == frame.size() - 1;
      ASSERT_TRUE(corrupt || (delimiter_hit && r.error == FrameError::frame_too_long))
          << "bit " << bit << ": " << to_string(r.error);
      ++flips;
    }
  }
  EXPECT_EQ(flips, 40 * kFrameSizeOf<M> * 8);
}

TYPED_TEST(FrameRoundTrip, EveryTruncationIsRejected) {
  using M = TypeParam;
  test::TestRng rng{0x7A11u + static_cast<std::uint32_t>(M::kType)};
  for (int i = 0; i < 40; ++i) {
    const Bytes frame = test::wire_frame(test::random_message<M>(rng), rng.u32());
    const std::size_t body = frame.size() - 1;
    for (std::size_t cut = 0; cut < body; ++cut) {
      Bytes prefix(frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(cut));
      for (const bool delimited : {false, true}) {
        if (delimited) prefix.push_back(0x00);
        const DecodeResult r = decode(prefix);
        ASSERT_FALSE(r.ok()) << "cut at " << cut;
        if (cut == 0) {
          ASSERT_EQ(r.error, FrameError::empty_frame);
        } else {
          ASSERT_TRUE(r.error == FrameError::cobs_error || r.error == FrameError::crc_mismatch ||
                      r.error == FrameError::frame_too_short)
              << "cut at " << cut << ": " << to_string(r.error);
        }
      }
    }
  }
}

// ---- intact frames this version must refuse ----------------------------------

TEST(Frames, WrongVersionIsUnsupportedVersion) {
  for (const std::uint8_t version : std::array<std::uint8_t, 4>{0x00, 0x01, 0x80, 0xFF}) {
    const Bytes frame = test::seal(with_payload(test::header(version, 0x04, 77), Command::kPayloadSize));
    const DecodeResult r = decode(frame);
    EXPECT_EQ(r.error, FrameError::unsupported_version) << "version " << int(version);
    EXPECT_EQ(r.version, version) << "the rejected version is reported";
    EXPECT_EQ(r.message.sequence, 77u);
  }
  // The same frame with this version is accepted: the test above is not vacuous.
  EXPECT_TRUE(decode(test::seal(with_payload(test::header(kProtocolVersion, 0x04, 77), Command::kPayloadSize))).ok());
}

TEST(Frames, UnknownTypeIsUnknownType) {
  for (const std::uint8_t type : std::array<std::uint8_t, 4>{0x00, 0x0C, 0x7F, 0xFF}) {
    const DecodeResult r = decode(test::seal(with_payload(test::header(kProtocolVersion, type, 5), 5)));
    EXPECT_EQ(r.error, FrameError::unknown_type) << "type " << int(type);
    EXPECT_EQ(static_cast<std::uint8_t>(r.message.type), type);
  }
}

TEST(Frames, WrongPayloadLengthIsBadLengthForType) {
  std::size_t checked = 0;
  for (std::uint8_t type = 0x01; type <= 0x0B; ++type) {
    const std::size_t right = payload_size(static_cast<MessageType>(type));
    EXPECT_TRUE(decode(test::seal(with_payload(test::header(kProtocolVersion, type, 1), right))).ok()) << "type " << int(type);
    for (const std::size_t wrong : {std::size_t{0}, right - 1, right + 1, kMaxPayloadSize, std::size_t{1}}) {
      if (wrong == right) continue;
      const Bytes unstuffed_without_crc = with_payload(test::header(kProtocolVersion, type, 1), wrong);
      const DecodeResult r = decode(test::seal(unstuffed_without_crc));
      if (kHeaderSize + wrong + kCrcSize > kMaxUnstuffedFrameSize) {
        // Longer than the longest frame: rejected before it is even unstuffed.
        EXPECT_EQ(r.error, FrameError::frame_too_long) << "type " << int(type) << " payload " << wrong;
      } else {
        EXPECT_EQ(r.error, FrameError::bad_length_for_type) << "type " << int(type) << " payload " << wrong;
        EXPECT_EQ(static_cast<std::uint8_t>(r.message.type), type);
      }
      ++checked;
    }
  }
  EXPECT_GE(checked, 9u * 3);
}

TEST(Frames, TooShortForHeaderAndCrc) {
  for (std::size_t size = 0; size < kHeaderSize; ++size) {
    const DecodeResult r = decode(test::seal(Bytes(size, 0x01)));
    EXPECT_EQ(r.error, FrameError::frame_too_short) << "unstuffed size " << size + kCrcSize;
  }
  EXPECT_EQ(decode(Bytes{0x01, 0x00}).error, FrameError::frame_too_short) << "stuffed empty frame";
}

TEST(Frames, EmptyAndOverlongFrames) {
  EXPECT_EQ(decode(Bytes{}).error, FrameError::empty_frame);
  EXPECT_EQ(decode(Bytes{0x00}).error, FrameError::empty_frame);
  // A run of code bytes equal to the frame's length is valid COBS.
  const auto code = static_cast<std::uint8_t>(kMaxStuffedFrameSize);
  EXPECT_EQ(decode(Bytes(kMaxStuffedFrameSize + 1, code)).error, FrameError::frame_too_long);
  // One byte shorter is a candidate frame (here: corrupt, not too long).
  EXPECT_EQ(decode(Bytes(kMaxStuffedFrameSize, code)).error, FrameError::crc_mismatch);
}

TEST(Frames, DecodeTakesFramesWithOrWithoutDelimiter) {
  const Bytes frame = test::wire_frame(Command{CommandCode::ping, 1.0f}, 1);
  EXPECT_TRUE(decode(frame).ok());
  EXPECT_TRUE(decode(std::span(frame).first(frame.size() - 1)).ok());
  Bytes two_delimiters = frame;
  two_delimiters.push_back(0x00);
  EXPECT_EQ(decode(two_delimiters).error, FrameError::cobs_error) << "only one delimiter may be stripped";
}

// ---- encoding errors -----------------------------------------------------------

TYPED_TEST(FrameRoundTrip, EncodeIntoTooSmallBufferFailsWithoutOverrun) {
  using M = TypeParam;
  test::TestRng rng{99};
  const M message = test::random_message<M>(rng);
  for (std::size_t capacity = 0; capacity < kFrameSizeOf<M>; ++capacity) {
    Bytes backing(capacity + 8, 0xA5);
    const EncodeResult r = encode(message, 1, std::span(backing).first(capacity));
    ASSERT_EQ(r.error, EncodeError::output_too_small) << "capacity " << capacity;
    ASSERT_TRUE(std::all_of(backing.begin() + static_cast<std::ptrdiff_t>(capacity), backing.end(),
                            [](std::uint8_t b) { return b == 0xA5; }))
        << "capacity " << capacity;
  }
  Bytes exact(kFrameSizeOf<M>);
  EXPECT_TRUE(encode(message, 1, exact).ok());
}

TEST(Frames, EncodingAMessageOfUnknownTypeFails) {
  Message message{};
  std::array<std::uint8_t, kMaxFrameSize> out{};
  EXPECT_EQ(encode(message, out).error, EncodeError::unknown_type);
  message.type = static_cast<MessageType>(0x42);
  EXPECT_EQ(encode(message, out).error, EncodeError::unknown_type);
}

// ---- names -----------------------------------------------------------------------

TEST(Frames, EveryErrorHasItsOwnMessageNamingIt) {
  const std::pair<FrameError, std::string> names[] = {
      {FrameError::empty_frame, "empty_frame"},
      {FrameError::frame_too_long, "frame_too_long"},
      {FrameError::cobs_error, "cobs_error"},
      {FrameError::frame_too_short, "frame_too_short"},
      {FrameError::crc_mismatch, "crc_mismatch"},
      {FrameError::unsupported_version, "unsupported_version"},
      {FrameError::unknown_type, "unknown_type"},
      {FrameError::bad_length_for_type, "bad_length_for_type"},
  };
  std::set<std::string> texts{to_string(FrameError::none)};
  for (const auto& [error, name] : names) {
    const std::string text = to_string(error);
    EXPECT_EQ(text.rfind(name, 0), 0u) << text;
    EXPECT_GT(text.size(), name.size() + 10) << "says what is wrong, not just the name";
    texts.insert(text);
  }
  EXPECT_EQ(texts.size(), kFrameErrorCount);
  EXPECT_STREQ(to_string(static_cast<FrameError>(200)), "unknown frame error");
  EXPECT_STREQ(to_string(MessageType::valve_command), "ValveCommand");
  EXPECT_STREQ(to_string(CommandCode::set_p1_ref_mmhg), "set_p1_ref_mmhg");
  EXPECT_STREQ(to_string(CommandResult::rejected_while_faulted), "rejected_while_faulted");
  EXPECT_STREQ(to_string(FaultKind::watchdog), "watchdog");
  EXPECT_STREQ(to_string(static_cast<CommandCode>(0)), "unknown command");
  EXPECT_STREQ(to_string(MessageType::config_chunk), "ConfigChunk");
  EXPECT_STREQ(to_string(MessageType::config_ack), "ConfigAck");
  EXPECT_STREQ(to_string(ConfigResult::rejected_invalid_blob), "rejected_invalid_blob");
  EXPECT_STREQ(to_string(static_cast<ConfigResult>(200)), "unknown config result");
}

TEST(Frames, StatusBitsAreDistinctAndNamed) {
  const std::uint16_t flags[] = {status_bits::kRunning,        status_bits::kSafeState,
                                 status_bits::kFaultLatched,   status_bits::kSensorFault,
                                 status_bits::kEstimatorFault, status_bits::kOverrun,
                                 status_bits::kWatchdogResetSeen, status_bits::kConfigFallback,
                                 status_bits::kLockstep,       status_bits::kOutputSaturated,
                                 status_bits::kFillLimited,    status_bits::kEjectLimited,
                                 status_bits::kSupplyLimited,  status_bits::kModelDisagreement,
                                 status_bits::kCalibrating};
  std::uint16_t all = 0;
  for (std::size_t i = 0; i < std::size(flags); ++i) {
    EXPECT_EQ(std::popcount(flags[i]), 1);
    EXPECT_EQ(flags[i], 1u << i) << "bit " << i;
    EXPECT_EQ(all & flags[i], 0) << "bit used twice";
    all = static_cast<std::uint16_t>(all | flags[i]);
    EXPECT_NE(status_bits::name(static_cast<unsigned>(i)), nullptr);
  }
  EXPECT_EQ(all, status_bits::kDefinedMask);
  EXPECT_STREQ(status_bits::name(1), "safe_state");
  EXPECT_STREQ(status_bits::name(6), "watchdog_reset_seen");
  EXPECT_EQ(status_bits::name(static_cast<unsigned>(std::size(flags))), nullptr);
  EXPECT_EQ(status_bits::name(15), nullptr);
}

// ---- the worked example of docs/formats.md ---------------------------------------

// Prints the example and checks that the document shows exactly these bytes,
// so the document cannot drift from the code.
TEST(Frames, WorkedExampleInFormatsDocMatchesTheEncoder) {
  const Command command{CommandCode::set_heart_rate_bpm, 72.0f};
  const std::uint32_t sequence = 258;
  const Bytes frame = test::wire_frame(command, sequence);
  const Bytes raw = test::unstuff(frame);
  const std::string unstuffed_line = "unstuffed: " + test::hex(raw);
  const std::string frame_line = "on the wire: " + test::hex(frame);
  std::printf("%s\n%s\n", unstuffed_line.c_str(), frame_line.c_str());

  std::ifstream doc{std::string{HMCL_SOURCE_DIR} + "/docs/formats.md"};
  ASSERT_TRUE(doc.good()) << "docs/formats.md not found";
  std::stringstream text;
  text << doc.rdbuf();
  EXPECT_NE(text.str().find(unstuffed_line), std::string::npos) << "docs/formats.md lacks: " << unstuffed_line;
  EXPECT_NE(text.str().find(frame_line), std::string::npos) << "docs/formats.md lacks: " << frame_line;
}

}  // namespace
}  // namespace hmcl::telemetry
