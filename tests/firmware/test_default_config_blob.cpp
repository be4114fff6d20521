// The board's built-in configuration (default_config_blob.hpp): it is what
// hmcl-export-config makes of the pv scenario today, it decodes, and it
// agrees with the board's wiring constants.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "config_test_support.hpp"
#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/boards/stm32f746g_disco/default_config_blob.hpp"
#include "hmcl/units.hpp"

namespace hmcl::firmware::testing {
namespace {

namespace board = boards::stm32f746g_disco;
namespace fs = std::filesystem;

const std::string kCommittedHeader =
    std::string(HMCL_SOURCE_DIR) + "/boards/stm32f746g-disco/include/hmcl/boards/stm32f746g_disco/default_config_blob.hpp";
const std::string kTool = std::string(HMCL_BINARY_DIR) + "/sim_host/hmcl-export-config";
const std::string kArguments = "--scenario pv --namespace hmcl::boards::stm32f746g_disco --name kDefaultConfigBlob";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

int run(const std::string& command, std::string& output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe) != nullptr) output += buffer.data();
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(DefaultConfigBlob, CommittedHeaderIsWhatTheExportToolWritesToday) {
  const fs::path regenerated =
      fs::temp_directory_path() / ("hmcl-default-config-blob-" + std::to_string(::getpid()) + ".hpp");
  std::string output;
  const int exit_code = run(kTool + " " + kArguments + " --output " + regenerated.string(), output);
  ASSERT_EQ(exit_code, 0) << output;
  const std::string fresh = read_file(regenerated.string());
  fs::remove(regenerated);
  const std::string committed = read_file(kCommittedHeader);
  ASSERT_FALSE(committed.empty()) << kCommittedHeader;
  if (fresh == committed) return;
  std::istringstream fresh_lines(fresh), committed_lines(committed);
  std::string fresh_line, committed_line;
  int line = 0;
  while (true) {
    ++line;
    const bool more_fresh = static_cast<bool>(std::getline(fresh_lines, fresh_line));
    const bool more_committed = static_cast<bool>(std::getline(committed_lines, committed_line));
    if (fresh_line != committed_line || more_fresh != more_committed || !more_fresh) break;
  }
  ADD_FAILURE() << "the board's default configuration is out of date (the pv scenario, the defaults or the blob "
                   "format changed); first difference at line "
                << line << ":\n  committed:   " << committed_line << "\n  regenerated: " << fresh_line
                << "\nRegenerate it from the repository root with\n  " << kTool << " " << kArguments << " --output "
                << kCommittedHeader << "\nand commit the result.";
}

TEST(DefaultConfigBlob, DecodesToThePvConfigurationAndFitsTheBoard) {
  config::Config decoded{};
  const auto result = config::decode_for_board(board::kDefaultConfigBlob, board::kConfigConstraints, decoded);
  ASSERT_TRUE(result.ok()) << describe(result.error);
  EXPECT_EQ(result.crc, board::kDefaultConfigBlobCrc);
  EXPECT_TRUE(same_bits(decoded, pv_config())) << "sim::control_config<float>(pv), bit for bit";
}

TEST(DefaultConfigBlob, AgreesWithTheBoardWiring) {
  config::Config c{};
  ASSERT_TRUE(config::decode(board::kDefaultConfigBlob, c).ok());
  // Valve drive: 0..165 mA over codes 0..4095 (board.hpp, docs/firmware.md).
  for (std::size_t v = 0; v < c.valves.size(); ++v) {
    EXPECT_EQ(c.valves[v].full_scale_current_ma, 165.0f) << "g" << v + 1;
    EXPECT_EQ(c.valves[v].full_scale_current_ma, board::kValveFullScaleCurrentMa);
    EXPECT_EQ(c.valves[v].full_scale_code, 4095);
    EXPECT_EQ(c.valves[v].full_scale_code, board::kValveFullScaleCode);
  }
  EXPECT_EQ(c.valve_characteristic.current_ma[static_cast<std::size_t>(c.valve_characteristic.current_points - 1)],
            board::kValveFullScaleCurrentMa)
      << "the valve map reaches the drive's full scale, no further";
  // Sensors: -20..300 mmHg over 4095 counts, the board's default calibration.
  EXPECT_EQ(c.sensors.full_scale_counts, 4095);
  EXPECT_EQ(c.sensors.full_scale_counts, board::kAdcFullScaleCode);
  EXPECT_EQ(c.sensors.enabled_mask, layout::kAllChannelsMask);
  for (std::size_t ch = 0; ch < c.sensors.channels.size(); ++ch) {
    const auto& channel = c.sensors.channels[ch];
    const auto& wired = board::kDefaultCalibration.channels[ch];
    EXPECT_NEAR(channel.offset_pa, units::mmhg_to_pa(-20.0f), 1e-6f * units::mmhg_to_pa(20.0f));
    EXPECT_NEAR(channel.offset_pa, wired.offset_pa, 1e-6f * units::mmhg_to_pa(20.0f));
    EXPECT_NEAR(channel.gain_pa_per_count * 4095.0f, units::mmhg_to_pa(320.0f), 1e-6f * units::mmhg_to_pa(320.0f));
    EXPECT_NEAR(channel.gain_pa_per_count, wired.gain_pa_per_count, 1e-6f * wired.gain_pa_per_count)
        << "channel " << ch << ": the blob's calibration and board.hpp's default agree";
  }
  EXPECT_EQ(c.control_period_s, board::kControlPeriodS);
}

}  // namespace
}  // namespace hmcl::firmware::testing
