// libFuzzer target: the scenario loader (docs/formats.md, "Scenario
// files"), as `hmcl-sim FILE.json` runs it: the input is the file's
// contents, handed over in memory (load_scenario_text: the same loader as
// load_scenario once the file is read — the schema, the field checks, the
// board's validator), then the sweep's runs as hmcl-sim derives them.
// A refusal is a ConfigError naming the key (exit 2 in hmcl-sim); anything
// else — a crash, a sanitizer report, any other exception escaping — is a
// failure.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>

#include "hmcl/sim/scenario/scenario.hpp"

namespace {

// Each sweep run is a whole load again; a mutated list can be long, and
// past the first few runs more of them find nothing new.
constexpr std::size_t kMaxSweepRuns = 3;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  hmcl::sim::ScenarioRequest request;
  request.file = "fuzz-input.json";
  try {
    const hmcl::sim::Scenario scenario = hmcl::sim::load_scenario_text(text, request);
    (void)scenario.period_count();
    const std::size_t runs = std::min(scenario.sweep_heart_rates_bpm.size(), kMaxSweepRuns);
    for (std::size_t i = 0; i < runs; ++i) (void)scenario.at_heart_rate(scenario.sweep_heart_rates_bpm[i]);
  } catch (const hmcl::sim::ConfigError&) {  // hmcl-sim's exit 2, naming the key; nothing else may escape
  }
  return 0;
}
