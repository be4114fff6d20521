// What a run in lockstep with a target reports (LockstepReport): the step
// counts' median and worst, and whether every valve frame was the host
// core's; as the summary's "target" object and as lines for a person.
#include "hmcl/sim/drive/target_report.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <vector>

namespace hmcl::sim {
namespace {

// Median and worst of the target's per-step instruction (or cycle) counts.
struct StepCycleStatistics {
  std::uint32_t median = 0, worst = 0;
  long worst_period = -1;
};
StepCycleStatistics step_cycle_statistics(std::vector<std::uint32_t> cycles) {
  StepCycleStatistics stats;
  if (cycles.empty()) return stats;
  const auto worst = std::max_element(cycles.begin(), cycles.end());
  stats.worst = *worst;
  stats.worst_period = worst - cycles.begin();
  std::nth_element(cycles.begin(), cycles.begin() + static_cast<std::ptrdiff_t>(cycles.size() / 2), cycles.end());
  stats.median = cycles[cycles.size() / 2];
  return stats;
}

}  // namespace

nlohmann::json target_json(const std::string& kind, const LockstepReport& report) {
  const StepCycleStatistics stats = step_cycle_statistics(report.step_cycles);
  nlohmann::json j;
  j["kind"] = kind;
  j["link"] = report.target;
  j["board_id"] = static_cast<int>(report.hello.board_id);
  j["periods"] = report.periods;
  j["periods_differing_from_host_core"] = report.mirror_mismatches;
  j["first_period_differing_from_host_core"] = report.first_mismatch;
  j["step_cycles_median"] = stats.median;
  j["step_cycles_max"] = stats.worst;
  j["step_cycles_max_period"] = stats.worst_period;
  return j;
}

void print_target_report(const std::string& target, TargetSpec::Kind kind, const LockstepReport& report) {
  const StepCycleStatistics stats = step_cycle_statistics(report.step_cycles);
  const char* unit = kind == TargetSpec::Kind::qemu ? "instructions" : "cycles";
  std::printf("  target %s: %ld periods in lockstep; step %s median %u, worst %u (period %ld)\n",
              target.c_str(), report.periods, unit, stats.median, stats.worst, stats.worst_period);
  if (report.mirror_mismatches == 0) {
    std::printf("  every valve frame equals the host float core's, bit for bit\n");
  } else {
    std::printf("  WARNING: %ld valve frames differ from the host float core's; first at period %ld:%s\n",
                report.mirror_mismatches, report.first_mismatch, report.first_mismatch_detail.c_str());
  }
}

}  // namespace hmcl::sim
