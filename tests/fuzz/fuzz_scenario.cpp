// libFuzzer target: the scenario reader (docs/formats.md, "Scenario
// files"), as `hmcl-sim FILE.json` reads it: the input is the file.
// A refusal is a ConfigError naming the key (exit 2 in hmcl-sim); anything
// else — a crash, a sanitizer report, any other exception escaping — is a
// failure.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input_file.hpp"
#include "hmcl/sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = write_input_file("scenario.json", data, size);
  hmcl::sim::ScenarioRequest request;
  request.file = path;
  try {
    const hmcl::sim::Scenario scenario = hmcl::sim::load_scenario(request);
    (void)scenario.period_count();
  } catch (const hmcl::sim::ConfigError&) {  // hmcl-sim's exit 2, naming the key; nothing else may escape
  }
  return 0;
}
