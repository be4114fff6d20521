// The readers' in-memory entry points, the fuzz targets' way in
// (tests/fuzz, docs/formats.md "Fuzzing"): a scenario file's text and a link
// log's bytes give what reading the file gives — the same scenario or
// report, the same refusal word for word — so that fuzzing them fuzzes what
// hmcl-sim and hmcl-replay run.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "hmcl/sim/replay/replay.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace {

namespace fs = std::filesystem;
using hmcl::sim::ConfigError;
using hmcl::sim::ReplayError;
using hmcl::sim::ScenarioRequest;

ScenarioRequest file_request(const std::string& path) {
  ScenarioRequest request;
  request.file = path;
  return request;
}

hmcl::sim::ReplayOptions with_check() {
  hmcl::sim::ReplayOptions options;
  options.check = true;
  return options;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// What load_scenario (reading `path`) and load_scenario_text (given its text) refuse it with.
struct Refusals {
  std::string from_file, from_text;
};

Refusals refusals(const std::string& path) {
  Refusals r;
  try {
    (void)hmcl::sim::load_scenario(file_request(path));
  } catch (const ConfigError& e) {
    r.from_file = e.key() + " | " + e.what();
  }
  try {
    (void)hmcl::sim::load_scenario_text(read_text(path), file_request(path));
  } catch (const ConfigError& e) {
    r.from_text = e.key() + " | " + e.what();
  }
  return r;
}

TEST(InMemoryReaders, ScenarioTextLoadsAsItsFile) {
  const std::string path = hmcl::sim::scenario_directory() + "/svr-step.json";
  const auto from_file = hmcl::sim::load_scenario(file_request(path));
  const auto from_text = hmcl::sim::load_scenario_text(read_text(path), file_request(path));
  EXPECT_EQ(from_text.document, from_file.document);
  EXPECT_EQ(from_text.name, "svr-step");
  ASSERT_EQ(from_text.events.size(), from_file.events.size());
  EXPECT_FALSE(from_text.events.empty());
}

TEST(InMemoryReaders, ScenarioTextIsRefusedAsItsFileIs) {
  const fs::path dir = fs::temp_directory_path() / ("hmcl-in-memory-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // Bad JSON, a key the schema lacks, a value out of range, one the board's validator refuses.
  const std::vector<std::string> texts = {"{\"duration_s\": ", "{\"no_such_key\": 1}", "{\"heart_rate_bpm\": 1000}",
                                          "{\"p1_ref_mmhg\": 290}"};
  for (std::size_t i = 0; i < texts.size(); ++i) {
    const std::string path = (dir / ("refused-" + std::to_string(i) + ".json")).string();
    std::ofstream(path, std::ios::binary) << texts[i];
    const Refusals r = refusals(path);
    EXPECT_NE(r.from_file, "") << texts[i] << ": loaded";
    EXPECT_EQ(r.from_text, r.from_file) << texts[i];
  }
  fs::remove_all(dir);
}

TEST(InMemoryReaders, LogBytesReplayAsTheirFile) {
  const std::string log = std::string(HMCL_SOURCE_DIR) + "/tests/data/pv-qemu-protocol2.log";
  const std::string text = read_text(log);
  std::vector<std::uint8_t> bytes(text.begin(), text.end());
  auto from_file = hmcl::sim::replay_log(log, with_check());
  auto from_bytes = hmcl::sim::replay_bytes(bytes, log, with_check());
  from_file.wall_time_s = from_bytes.wall_time_s = 0.0;
  EXPECT_EQ(from_bytes.to_json(), from_file.to_json());
  EXPECT_EQ(from_bytes.compared, 3000u);
  EXPECT_EQ(from_bytes.mismatches, 0u);

  // Cut off inside a frame: --check stops at it, with the same words.
  bytes.resize(bytes.size() / 2);
  const std::string cut = (fs::temp_directory_path() / ("hmcl-in-memory-" + std::to_string(::getpid()) + ".log")).string();
  std::ofstream(cut, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  std::string errors[2];
  try {
    (void)hmcl::sim::replay_log(cut, with_check());
  } catch (const ReplayError& e) {
    errors[0] = e.what();
  }
  try {
    (void)hmcl::sim::replay_bytes(bytes, cut, with_check());
  } catch (const ReplayError& e) {
    errors[1] = e.what();
  }
  fs::remove(cut);
  EXPECT_NE(errors[0].find("truncated"), std::string::npos) << errors[0];
  EXPECT_EQ(errors[1], errors[0]);
}

}  // namespace
