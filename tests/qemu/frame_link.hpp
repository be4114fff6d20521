// The pieces the QEMU clients share (link_flood.cpp, board_protections.cpp):
// starting the emulated board with the link a test names, frames encoded
// onto the wire, and frames decoded off it one at a time.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hmcl/sim/drive/target_link.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/telemetry/stream_decoder.hpp"

namespace hmcl::qemu_tests {

// The lockstep firmware IMAGE under QEMU on `link` ("semihosting" or
// "uart"; empty: the board's default). QEMU is $HMCL_QEMU, else
// qemu-system-arm on PATH.
inline std::unique_ptr<sim::ByteLink> start_board(const std::string& image, const std::string& link = "") {
  sim::QemuOptions options;
  options.image = image;
  if (const char* qemu = std::getenv("HMCL_QEMU")) options.program = qemu;
  if (!link.empty()) options.link = sim::parse_qemu_link(link);
  return sim::start_qemu(options);
}

// `message` as its wire frame, numbered `sequence`, appended to `out`.
template <telemetry::WireMessage M>
void append_frame(std::vector<std::uint8_t>& out, const M& message, std::uint32_t sequence) {
  std::array<std::uint8_t, telemetry::kMaxFrameSize> buffer{};
  const auto encoded = telemetry::encode(message, sequence, buffer);
  out.insert(out.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(encoded.size));
}

// The frames the target sends, in order. Bytes before its Hello (the boot's
// noise) are not frames; after it, any byte that does not decode is counted.
class FrameReader {
 public:
  explicit FrameReader(sim::ByteLink& link) : link_(link) {}

  // The next intact frame from the Hello on, or nothing if none came within
  // `timeout`. Throws when the link closed (the target is gone).
  std::optional<telemetry::Message> next(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      while (unread_position_ < unread_.size()) {
        const auto event = decoder_.push(unread_[unread_position_++]);
        if (event.is_error() && seen_hello_) ++decode_errors_;
        if (!event.has_message()) continue;
        if (decoder_.message().get_if<telemetry::Hello>() != nullptr) seen_hello_ = true;
        if (seen_hello_) return decoder_.message();
      }
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return std::nullopt;
      unread_.resize(4096);
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now);
      unread_.resize(link_.read(unread_, std::min(left, std::chrono::milliseconds(50))));
      unread_position_ = 0;
    }
  }
  std::uint32_t decode_errors() const { return decode_errors_; }

 private:
  sim::ByteLink& link_;
  telemetry::StreamDecoder decoder_;
  std::vector<std::uint8_t> unread_;
  std::size_t unread_position_ = 0;
  bool seen_hello_ = false;
  std::uint32_t decode_errors_ = 0;
};

}  // namespace hmcl::qemu_tests
