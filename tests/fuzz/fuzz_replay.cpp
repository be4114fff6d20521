// libFuzzer target: the link-log reader and the replay (docs/formats.md,
// "Logs", "Replay"), as hmcl-replay LOG --check runs them: the input is the
// log. A log that cannot be replayed is a ReplayError (exit 1 or 2 in
// hmcl-replay); a crash or a sanitizer report is a failure.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input_file.hpp"
#include "hmcl/sim/link_log.hpp"
#include "hmcl/sim/replay.hpp"
#include "hmcl/sim/run.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = write_input_file("replay.log", data, size);
  try {
    (void)hmcl::sim::read_link_log(path);
  } catch (const hmcl::sim::RunError&) {
  }
  // With and without --check, by the input's last bit: the same log both
  // ways costs twice the time for little more coverage.
  hmcl::sim::ReplayOptions options;
  options.check = size > 0 && (data[size - 1] & 1) != 0;
  try {
    (void)hmcl::sim::replay_log(path, options);
  } catch (const hmcl::sim::ReplayError&) {
  }
  return 0;
}
