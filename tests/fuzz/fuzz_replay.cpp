// libFuzzer target: the replay (docs/formats.md, "Logs", "Replay"), as
// hmcl-replay LOG [--check] runs it: the input is the log's contents, handed
// over in memory (replay_bytes: the same replay as replay_log once the file
// is read — frame decoding, the configuration from its ConfigChunks, the
// control step per SensorSample, the comparison with each ValveCommand). A
// log that cannot be replayed is a ReplayError (exit 1 or 2 in
// hmcl-replay); a crash, a sanitizer report or any other exception escaping
// is a failure.
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/sim/replay/replay.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> log{data, size};
  // With and without --check, by the input's last bit: the same log both
  // ways costs twice the time for little more coverage.
  hmcl::sim::ReplayOptions options;
  options.check = size > 0 && (data[size - 1] & 1) != 0;
  try {
    (void)hmcl::sim::replay_bytes(log, "fuzz-input.log", options);
  } catch (const hmcl::sim::ReplayError&) {
  }
  return 0;
}
