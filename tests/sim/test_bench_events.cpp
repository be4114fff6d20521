// The simulated bench's own events — a tank that runs dry or full — are
// reported whatever the controller believes (docs/formats.md, Run outputs):
// in the summary, the CSV's bench_event column and one console line each.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "cli_test_support.hpp"
#include "csv_table.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace {

using namespace hmcl;

sim::Scenario pv_with(std::vector<std::string> overrides) {
  sim::ScenarioRequest request;
  request.name = "pv";
  request.overrides = std::move(overrides);
  return sim::load_scenario(request);
}

// A 40 ml/s liquid leak from the LV tank from 1 s, the controller not told:
// the liquid balance latches at 1.9 s (docs/control.md §9) and the safe state
// stops driving, but no valve stops a leak: the LV tank runs dry at ≈ 6.5 s.
// The summary says what the plant did, whatever the controller believed.
const std::string kDryingLeak = R"(events=[{"t_s": 1, "set": "fault.liquid_leak_ml_per_s[0]", "value": 40}])";

TEST(BenchEvents, ATankThatRunsDryIsReportedInTheSummaryAndTheCsv) {
  const auto csv = std::filesystem::temp_directory_path() / ("hmcl-bench-events-" + std::to_string(::getpid()) + ".csv");
  const sim::RunSummary r = sim::run_scenario(pv_with({kDryingLeak}), {csv.string(), true});
  EXPECT_GT(r.tank_dry_periods[0], 100) << "the LV tank";
  EXPECT_EQ(r.tank_dry_periods[1], 0);
  EXPECT_EQ(r.tank_dry_periods[2], 0);
  EXPECT_EQ(r.tank_full_periods, (std::array<long, 3>{0, 0, 0}));
  ASSERT_TRUE(std::isfinite(r.first_bench_event_s));
  const auto json = r.to_json();
  EXPECT_EQ(json["tank_dry_periods"][0].get<long>(), r.tank_dry_periods[0]);
  EXPECT_EQ(json["first_bench_event_s"].get<double>(), r.first_bench_event_s);

  const auto events = test::csv_column(csv.string(), "bench_event");
  const auto v_lv = test::csv_column(csv.string(), "v_lv_ml");
  std::filesystem::remove(csv);
  long flagged = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const bool dry = v_lv[i] < 1.0;
    EXPECT_EQ(events[i] == 1.0, dry) << "row " << i << ": V_LV " << v_lv[i] << " ml, bench_event " << events[i];
    flagged += events[i] == 1.0;
  }
  EXPECT_EQ(flagged, r.tank_dry_periods[0]);
}

TEST(BenchEvents, NoneOnTheConfiguredBench) {
  const sim::RunSummary r = sim::run_scenario(pv_with({"duration_s=10"}), {});
  EXPECT_EQ(r.tank_dry_periods, (std::array<long, 3>{0, 0, 0}));
  EXPECT_EQ(r.tank_full_periods, (std::array<long, 3>{0, 0, 0}));
  EXPECT_TRUE(r.to_json()["first_bench_event_s"].is_null());
}

TEST(BenchEvents, TheConsoleSaysWhichTankRanDry) {
  const auto run = test::run_tool("hmcl-sim", "--scenario pv --set '" + kDryingLeak + "'");
  EXPECT_EQ(run.exit_code, 5) << "the leak latched liquid_imbalance first: " << run.output;
  EXPECT_NE(run.output.find("BENCH EVENT: the LV tank ran dry"), std::string::npos) << run.output;
  const auto quiet = test::run_tool("hmcl-sim", "--scenario pv --duration 10");
  EXPECT_EQ(quiet.output.find("BENCH EVENT"), std::string::npos) << quiet.output;
}

}  // namespace
