// tools/plot_run.py's beat panel with hemodynamic targets (docs/formats.md,
// "Plot"): a scenario's `targets`, or a bare object, marked on the plot; a
// target that is not a number is refused by name, nothing drawn.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using hmcl::test::run_shell;
using hmcl::test::run_tool;

// Debian's matplotlib is /usr/bin/python3's (as hmcl-sim finds it).
std::string python() { return ::access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3"; }

std::string plot(const fs::path& dir, const std::string& extra) {
  return python() + " " HMCL_SOURCE_DIR "/tools/plot_run.py --csv " + (dir / "run.csv").string() + " --summary " +
         (dir / "run.json").string() + " --out " + (dir / "run.png").string() + " --quiet " + extra + " 2>&1";
}

TEST(PlotTargets, TheBeatPanelTakesTargetsFromAScenarioOrAnObject) {
  const fs::path dir = fs::temp_directory_path() / ("hmcl-plot-targets-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto sim = run_tool("hmcl-sim", "--scenario pv --set reference.shape=physiological --duration 3 "
                                        "--set summary_beats=1 --quiet --csv " + (dir / "run.csv").string() +
                                            " --summary " + (dir / "run.json").string());
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  if (run_shell(python() + " -c 'import matplotlib' 2>&1").exit_code != 0) {
    fs::remove_all(dir);
    GTEST_SKIP() << "matplotlib missing: nothing to draw";
  }
  std::ofstream(dir / "scenario.json")
      << R"({"name": "t", "targets": {"heart_rate_bpm": 70, "co_l_min": 5, "map_mmhg": 100, "sbp_mmhg": 120,
            "dbp_mmhg": 80, "systolic_fraction": 0.35}})";
  std::ofstream(dir / "object.json") << R"({"map_mmhg": 100, "unrelated": "ignored"})";
  std::ofstream(dir / "bad.json") << R"({"targets": {"sbp_mmhg": "120"}})";
  for (const char* targets : {"scenario.json", "object.json"}) {
    fs::remove(dir / "run.png");
    const auto r = run_shell(plot(dir, std::string("--targets ") + (dir / targets).string()));
    EXPECT_EQ(r.exit_code, 0) << targets << ": " << r.output;
    EXPECT_TRUE(fs::exists(dir / "run.png") && fs::file_size(dir / "run.png") > 10000u) << targets;
  }
  fs::remove(dir / "run.png");
  const auto bad = run_shell(plot(dir, "--targets " + (dir / "bad.json").string()));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("target sbp_mmhg must be a number"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "run.png"));
  fs::remove_all(dir);
}

}  // namespace
