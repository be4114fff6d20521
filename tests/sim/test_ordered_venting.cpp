// The safe state's ordered venting on the simulated bench (docs/control.md
// §7): with g4 stuck open the LA stays pressurised from Tank 1 after the
// latch, and the LV, held until it is the margin above the LA, takes its
// liquid only as its cushion compresses — at every Tank 1 pressure the
// bench allows, not only pv's 160 mmHg (the fault matrix's row).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include "cli_test_support.hpp"
#include "csv_table.hpp"

namespace {

TEST(OrderedVenting, AStuckLaInletFloodsNoTankAtAnyTankOnePressure) {
  const auto csv = std::filesystem::temp_directory_path() / ("hmcl-ordered-venting-" + std::to_string(::getpid()) + ".csv");
  // P1_ref stays below the tanks' limit (250 mmHg): 249 is the highest the
  // shipped limits allow, 275 needs them raised to 285 (tanks) and 290 (Tank 1).
  for (int p1_mmhg : {160, 200, 249, 275}) {
    SCOPED_TRACE(p1_mmhg);
    const std::string p1 = std::to_string(p1_mmhg);
    const std::string limits = p1_mmhg > 249 ? " --set safety.max_tank_mmhg=285 --set safety.max_balance_mmhg=290" : "";
    const auto run = hmcl::test::run_tool(
        "hmcl-sim", "--scenario pv --set p1_ref_mmhg=" + p1 + " --set initial.p1_mmhg=" + p1 + limits +
                        R"( --set 'events=[{"t_s": 6, "set": "fault.valve_stuck_open[3]"}]' --quiet --csv )" +
                        csv.string());
    ASSERT_EQ(run.exit_code, 5) << "latched, the run completed:\n" << run.output;
    const auto t = hmcl::test::csv_column(csv.string(), "t_s");
    const auto v_lv = hmcl::test::csv_column(csv.string(), "v_lv_ml");
    double v_max = 0.0, v_min = 1e9;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] < 6.0) continue;
      v_max = std::max(v_max, v_lv[i]);
      v_min = std::min(v_min, v_lv[i]);
    }
    RecordProperty("v_lv_max_ml_at_p1_" + p1, std::to_string(v_max));
    EXPECT_LE(v_max, 200.0) << "measured 141-159 ml; 248-300 ml (a flood at 270) before the heart-valve hold";
    EXPECT_GE(v_min, 10.0);
  }
  std::filesystem::remove(csv);
}

}  // namespace
