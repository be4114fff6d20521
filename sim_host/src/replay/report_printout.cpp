// A replay's report printed for a person (hmcl-replay without --quiet).
#include "hmcl/sim/replay/replay.hpp"

#include <cstdio>

namespace hmcl::sim {

void print_report(const ReplayReport& r) {
  std::printf("%s: %llu bytes, %llu frames from %s (configuration CRC 0x%04X)\n", r.log.c_str(),
              static_cast<unsigned long long>(r.bytes), static_cast<unsigned long long>(r.frames),
              r.board.empty() ? "an unnamed board (no Hello frame)" : r.board.c_str(), r.config_crc);
  std::printf("  %llu periods replayed, %llu ValveCommands compared, %llu differ; %llu bad frames\n",
              static_cast<unsigned long long>(r.periods), static_cast<unsigned long long>(r.compared),
              static_cast<unsigned long long>(r.mismatches), static_cast<unsigned long long>(r.bad_frames));
  if (!r.first_bad_frame.empty()) std::printf("  first bad frame: %s\n", r.first_bad_frame.c_str());
  if (!r.first_mismatch.empty()) std::printf("  first difference: %s\n", r.first_mismatch.c_str());
  if (r.step_cycles_max != 0) {
    std::printf("  control step on the target: median %u, worst %u (step_cycles: CPU cycles on a board, "
                "instructions under QEMU)\n", r.step_cycles_median, r.step_cycles_max);
  }
  if (r.fault_records != 0) {
    std::printf("  %llu FaultRecord frames: the target's supervisor latched a fault\n",
                static_cast<unsigned long long>(r.fault_records));
  }
  if (r.wall_time_s > 0) {
    std::printf("  replayed in %.3f s (%.0f frames/s, %.0f periods/s)\n", r.wall_time_s,
                double(r.frames) / r.wall_time_s, double(r.periods) / r.wall_time_s);
  }
  if (r.ok() && r.compared != 0) std::printf("  every ValveCommand equals the core's replay, bit for bit\n");
}

}  // namespace hmcl::sim
