// The link log (hmcl-sim --log): every frame that crossed the serial link,
// in both directions, in the order they crossed it, as the raw wire bytes
// (each COBS frame with its 0x00 delimiter). Direction is implied by the
// message type (docs/formats.md, "Logs"). hmcl-replay reads these files.
#pragma once

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "hmcl/sim/drive/run_error.hpp"
#include "hmcl/sim/files/output_file.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::sim {

// An OutputFile: "<path>.tmp" while the run goes on, <path> after commit(),
// "<path>.partial" if the run failed, so nothing recorded is lost.
class LinkLogWriter {
 public:
  explicit LinkLogWriter(std::string path);  // throws RunError if the file cannot be created

  // One frame as it went over the wire, delimiter included.
  void record(std::span<const std::uint8_t> wire_frame);
  // Encodes `message` with `sequence` and records it.
  template <telemetry::WireMessage M>
  void record(const M& message, std::uint32_t sequence) {
    std::array<std::uint8_t, telemetry::kMaxFrameSize> wire{};
    const auto encoded = telemetry::encode(message, sequence, wire);
    record(std::span<const std::uint8_t>{wire}.first(encoded.size));
  }

  void commit();
  const std::string& path() const { return file_.path(); }
  std::uint64_t frames() const { return frames_; }

 private:
  OutputFile file_;
  std::uint64_t frames_ = 0;
};

// One frame read back from a log: where it starts, its raw bytes and what
// they decode to (or why they do not).
struct LoggedFrame {
  std::size_t offset = 0;  // of its first byte in the file
  std::vector<std::uint8_t> wire;  // delimiter included
  telemetry::DecodeResult decoded;
};

// Splits a log into its frames (at each 0x00). Throws RunError if the file
// cannot be read; frames that do not decode are returned with their error.
std::vector<LoggedFrame> read_link_log(const std::string& path);

}  // namespace hmcl::sim
