// The fault matrix (docs/safety.md): every row of tests/data/fault_matrix.json
// run through hmcl-sim as a user runs it, each held to the safety bounds.
// Onset is the period that applied the fault event; for every row that is
// also its first detectable sign (the sample or the valve is wrong from that
// period on), and the detection time is measured from it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_test_support.hpp"
#include "csv_table.hpp"
#include "hmcl/control/run_status.hpp"
#include "hmcl/safety/supervisor.hpp"

namespace hmcl {
namespace {

namespace fs = std::filesystem;

// The bounds (docs/safety.md): the safe state within 10 control periods of
// the first period with a fault bit; the true P_LV at most the tank limit
// (250 mmHg) and the true P1 at most Tank 1's (280 mmHg), each + 10 mmHg: the
// supervisor latches on the measured pressures, so the truth may pass the
// limit by the sensor's error and the rise during the latching period; the
// true V_LV within the bench's [10, 280] ml for the whole run, in the safe
// state too.
constexpr long kMaxPeriodsToSafeState = 10;
constexpr double kPressureMarginMmhg = 10.0;
constexpr double kMaxPlvMmhg = 250.0 + kPressureMarginMmhg;
constexpr double kMaxP1Mmhg = 280.0 + kPressureMarginMmhg;
constexpr double kMinVlvMl = 10.0, kMaxVlvMl = 280.0;

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::uint16_t fault_bits(const nlohmann::json& names) {
  std::uint16_t bits = 0;
  for (const auto& name : names) {
    bool known = false;
    for (unsigned bit = 0; bit < safety::faults::kCount; ++bit) {
      if (name.get<std::string>() == safety::faults::name(bit)) {
        bits = static_cast<std::uint16_t>(bits | (1u << bit));
        known = true;
      }
    }
    EXPECT_TRUE(known) << "no fault bit is called " << name;
  }
  return bits;
}

// Rows with "target": "qemu" are the emulated board's (a late step needs its
// test hook and its instruction count). ctest's qemu label runs this test
// again with HMCL_FAULT_MATRIX_ON_QEMU set (tests/qemu/CMakeLists.txt): then
// those rows alone, on QEMU. Without it they run with --log, against the
// firmware's Application on the host fakes, where a step costs its test load
// alone; their loads lie well on either side of the deadline on both.
bool rows_on_qemu() {
  const char* on_qemu = std::getenv("HMCL_FAULT_MATRIX_ON_QEMU");
  return on_qemu != nullptr && std::string(on_qemu) == "1";
}

TEST(FaultMatrix, EveryRowLatchesItsFaultAndReachesTheSafeStateInTimeWithinTheBounds) {
  const bool on_qemu = rows_on_qemu();
  const auto matrix = read_json(std::string(HMCL_SOURCE_DIR) + "/tests/data/fault_matrix.json");
  const double onset_s = matrix["onset_s"].get<double>();
  const fs::path dir = fs::temp_directory_path() / ("hmcl-fault-matrix-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // (each row in a lambda: an ASSERT that fails ends its row, not the others)
  for (const auto& row : matrix["rows"]) [&] {
    const std::string name = row["name"].get<std::string>();
    SCOPED_TRACE(name);
    const bool qemu_row = row.value("target", "") == "qemu";
    ASSERT_TRUE(qemu_row || !row.contains("target")) << "the only target a row may name is qemu";
    if (on_qemu != qemu_row) return;
    nlohmann::json event = {{"t_s", onset_s}, {"set", row["set"]}};
    if (row.contains("value")) event["value"] = row["value"];
    const nlohmann::json duration = row.contains("duration_s") ? row["duration_s"] : matrix["duration_s"];
    const nlohmann::json scenario = {{"name", "fault-" + name}, {"heart_rate_bpm", 60.0},
                                     {"r_ao_dyn_s_cm5", 34.0}, {"r_sys_dyn_s_cm5", 1500.0},
                                     {"duration_s", duration},   {"events", {event}}};
    const std::string base = (dir / name).string();
    std::ofstream(base + ".json") << scenario.dump();
    const std::string log = on_qemu ? " --target qemu"
                            : row.value("log", false) || qemu_row ? " --log " + base + ".log"
                                                                  : "";
    const auto run = test::run_tool("hmcl-sim", base + ".json --csv " + base + ".csv --summary " + base +
                                                    ".summary.json --quiet" + log);
    // A row is detected (its bits must latch) or tolerated (nothing may
    // latch, and the loop must still track); there is no third kind.
    const bool tolerated = row.value("tolerated", false);
    ASSERT_NE(tolerated, row.contains("detected_as")) << "a row is either detected_as or tolerated";
    const std::uint16_t expected = tolerated ? 0 : fault_bits(row["detected_as"]);
    ASSERT_TRUE(tolerated || expected != 0) << "a detected row names its fault bits";
    // Exit 5: the supervisor latched a fault (docs/formats.md).
    ASSERT_EQ(run.exit_code, expected ? 5 : 0) << run.output;
    const auto summary = read_json(base + ".summary.json");
    const auto code = summary["fault_code"].get<std::uint16_t>();
    if (tolerated) {
      EXPECT_EQ(code, 0) << "a tolerated row latched " << code << ": update the matrix";
      EXPECT_LE(summary["v_lv_tracking_rmse_ml"].get<double>(), row["max_tracking_rmse_ml"].get<double>());
    } else {
      EXPECT_EQ(code & expected, expected) << "fault_code " << code;
    }

    const auto rows = test::read_csv(base + ".csv");
    ASSERT_GT(rows.size(), 1u);
    const auto& header = rows.front();
    const auto t_col = test::column(header, "t_s"), status_col = test::column(header, "status"),
               fault_col = test::column(header, "fault_code"), p_lv_col = test::column(header, "p_lv_mmhg"),
               p1_col = test::column(header, "p1_mmhg"), v_lv_col = test::column(header, "v_lv_ml");
    const double period_s = std::stod(rows[2][t_col]) - std::stod(rows[1][t_col]);
    long detected = -1, safe = -1;
    double p_lv_peak = -1e9, p1_peak = -1e9;
    // The true V_LV over the whole run: under control, and in the safe state after a latch.
    double v_lv_min = 1e9, v_lv_max = -1e9;
    for (std::size_t i = 1; i < rows.size(); ++i) {
      v_lv_min = std::min(v_lv_min, std::stod(rows[i][v_lv_col]));
      v_lv_max = std::max(v_lv_max, std::stod(rows[i][v_lv_col]));
      if (std::stod(rows[i][t_col]) < onset_s - 0.5 * period_s) continue;
      const long period = long(i - 1);
      if (detected < 0 && std::stol(rows[i][fault_col]) != 0) detected = period;
      if (safe < 0 && (std::stol(rows[i][status_col]) & control::status_bits::kSafeState)) safe = period;
      p_lv_peak = std::max(p_lv_peak, std::stod(rows[i][p_lv_col]));
      p1_peak = std::max(p1_peak, std::stod(rows[i][p1_col]));
    }
    if (expected) {
      ASSERT_GE(detected, 0);
      ASSERT_GE(safe, 0) << "latched at period " << detected << " but never safe";
      EXPECT_LE(safe - detected, kMaxPeriodsToSafeState);
    }
    EXPECT_LE(p_lv_peak, kMaxPlvMmhg);
    EXPECT_LE(p1_peak, kMaxP1Mmhg);
    EXPECT_GE(v_lv_min, kMinVlvMl);
    EXPECT_LE(v_lv_max, kMaxVlvMl);
  }();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hmcl
