// The link log written frame by frame and read back split into frames
// (link_log.hpp, docs/formats.md "Logs").
#include "hmcl/sim/drive/link_log.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>

namespace hmcl::sim {

LinkLogWriter::LinkLogWriter(std::string path) : file_(std::move(path)) {
  if (file_.failed()) throw RunError("cannot write the link log '" + file_.path() + "'");
}

void LinkLogWriter::record(std::span<const std::uint8_t> wire_frame) {
  if (std::fwrite(wire_frame.data(), 1, wire_frame.size(), file_.get()) != wire_frame.size()) {
    throw RunError("cannot write the link log '" + file_.path() + "' (disk full?)");
  }
  ++frames_;
}

void LinkLogWriter::commit() {
  if (!file_.commit()) throw RunError("cannot write the link log '" + file_.path() + "' (disk full?)");
}

std::vector<LoggedFrame> read_link_log(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RunError("cannot read the link log '" + path + "'");
  const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::vector<LoggedFrame> frames;
  std::size_t start = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (bytes[i] != telemetry::kFrameDelimiter) continue;
    LoggedFrame frame;
    frame.offset = start;
    frame.wire.assign(bytes.begin() + static_cast<std::ptrdiff_t>(start), bytes.begin() + static_cast<std::ptrdiff_t>(i + 1));
    frame.decoded = telemetry::decode(frame.wire);
    frames.push_back(std::move(frame));
    start = i + 1;
  }
  if (start < bytes.size()) {  // a last frame cut off (a log kept as .partial)
    LoggedFrame frame;
    frame.offset = start;
    frame.wire.assign(bytes.begin() + static_cast<std::ptrdiff_t>(start), bytes.end());
    frame.decoded = telemetry::decode(frame.wire);
    if (frame.decoded.ok()) frame.decoded.error = telemetry::FrameError::cobs_error;  // no delimiter: not a frame
    frames.push_back(std::move(frame));
  }
  return frames;
}

}  // namespace hmcl::sim
