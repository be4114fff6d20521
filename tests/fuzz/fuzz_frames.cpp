// libFuzzer target: the serial protocol's receive path (docs/formats.md,
// "Framing", "Errors, resynchronisation and counters"). Every byte goes
// through the StreamDecoder, as the firmware receives it; the whole input is
// also decoded as one frame. Properties checked beyond "no crash, no UB":
// the decoder's counters add up (one event per 0x00), and a frame that
// decodes re-encodes to bytes that decode to the same message.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "hmcl/telemetry/frames.hpp"
#include "hmcl/telemetry/stream_decoder.hpp"

using namespace hmcl::telemetry;

namespace {

void check(bool condition) {
  if (!condition) std::abort();
}

void round_trip(const Message& message) {
  std::array<std::uint8_t, kMaxFrameSize> wire{};
  const EncodeResult encoded = encode(message, wire);
  check(encoded.ok());
  // decode() takes a frame without its delimiter.
  const DecodeResult again = decode(std::span<const std::uint8_t>{wire}.first(encoded.size - 1));
  check(again.ok());
  check(again.message.type == message.type && again.message.sequence == message.sequence);
  std::array<std::uint8_t, kMaxFrameSize> wire_again{};
  const EncodeResult encoded_again = encode(again.message, wire_again);
  check(encoded_again.size == encoded.size);
  for (std::size_t i = 0; i < encoded.size; ++i) check(wire[i] == wire_again[i]);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes{data, size};
  StreamDecoder decoder;
  std::uint32_t delimiters = 0;
  for (const std::uint8_t byte : bytes) {
    if (byte == kFrameDelimiter) ++delimiters;
    const StreamEvent event = decoder.push(byte);
    if (event.has_message()) round_trip(decoder.message());
  }
  const StreamCounters& counters = decoder.counters();
  check(counters.bytes_received == size);
  const std::uint32_t events = counters.good_frames + counters.total_errors();
  check(events == delimiters || events == delimiters + 1);  // + 1 while a too-long run is open

  const DecodeResult whole = decode(bytes);
  if (whole.ok()) round_trip(whole.message);
  return 0;
}
