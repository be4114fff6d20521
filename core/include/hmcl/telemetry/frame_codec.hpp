// Encoding and decoding of whole frames (docs/formats.md, "Framing" and
// "Errors, resynchronisation and counters"):
//
//   COBS( version u8 | type u8 | sequence u32 | payload | crc16 u16 ) 0x00
//
// Every field is written and read through codec::ByteWriter/ByteReader, byte
// by byte: no struct is ever copied, so neither the host's endianness nor its
// struct padding can leak onto the wire. The CRC (crc16.hpp) covers
// version..payload; COBS (cobs.hpp) removes every 0x00 so that the single
// 0x00 after each frame delimits it. No heap, no exceptions: errors are
// returned as values.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/codec/little_endian.hpp"
#include "hmcl/telemetry/cobs.hpp"
#include "hmcl/telemetry/crc16.hpp"
#include "hmcl/telemetry/frame_list.hpp"
#include "hmcl/telemetry/frame_sizes.hpp"
#include "hmcl/telemetry/message.hpp"
#include "hmcl/telemetry/message_type.hpp"

namespace hmcl::telemetry {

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
  codec::ByteWriter writer{unstuffed};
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
  EncodeResult result{0, EncodeError::unknown_type};
  AllFrames::visit(message.type, [&](auto frame) {
    using M = typename decltype(frame)::type;
    result = encode(message.payload.get<M>(), message.sequence, out);
  });
  return result;
}

struct DecodeResult {
  FrameError error = FrameError::none;
  // Once the CRC has matched, `version`, `message.type` and
  // `message.sequence` hold what the frame says even if a later check fails,
  // so tools can say which frame was rejected.
  std::uint8_t version = 0;
  Message message{};

  [[nodiscard]] constexpr bool ok() const noexcept { return error == FrameError::none; }
};

// Decodes a frame after COBS: header, payload, CRC. The CRC is checked
// before anything else is believed, so line noise is reported as noise
// (crc_mismatch) and not as, say, a wrong version. Kept out of line: inlined
// into a firmware's receive loop it changes the registers around the control
// step that loop runs, and with them the step's measured instruction count.
[[nodiscard, gnu::noinline]] constexpr DecodeResult decode_unstuffed(std::span<const std::uint8_t> unstuffed) noexcept {
  DecodeResult result{};
  if (unstuffed.size() < kHeaderSize + kCrcSize) {
    result.error = FrameError::frame_too_short;
    return result;
  }
  const std::size_t crc_offset = unstuffed.size() - kCrcSize;
  std::uint16_t received_crc = 0;
  codec::ByteReader{unstuffed.subspan(crc_offset)}(received_crc);
  if (crc16::compute(unstuffed.first(crc_offset)) != received_crc) {
    result.error = FrameError::crc_mismatch;
    return result;
  }

  codec::ByteReader header{unstuffed.first(kHeaderSize)};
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

  AllFrames::visit(result.message.type, [&](auto frame) {
    using M = typename decltype(frame)::type;
    codec::ByteReader reader{payload};
    M::visit_fields(result.message.payload.get<M>(), reader);
  });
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
