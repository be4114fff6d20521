// hmcl-sim --fit: hemodynamic targets reached from the pv bench by closed-loop
// runs, a scenario file that reproduces them on its own, and the targets the
// bench cannot reach named with their limiting setting (docs/control.md §10).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_test_support.hpp"
#include "hmcl/sim/fit/fit.hpp"

namespace {

using hmcl::test::ScratchDir;

hmcl::test::CommandResult run(const std::string& args) { return hmcl::test::run_tool("hmcl-sim", args); }

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// The targets of the shipped preset normotensive-70 (docs/control.md §10).
constexpr const char* kNormotensive = "heart_rate_bpm=70,co_l_min=5,map_mmhg=100,systolic_fraction=0.35";

// "fit reached in 3 runs": the number, or -1.
int runs_reported(const std::string& output) {
  std::smatch m;
  return std::regex_search(output, m, std::regex("fit reached in ([0-9]+) runs")) ? std::stoi(m[1]) : -1;
}

TEST(FitTargets, ParsesEveryName) {
  const auto t = hmcl::sim::parse_fit_targets(
      "heart_rate_bpm=70,co_l_min=5.5,map_mmhg=100,sbp_mmhg=120,dbp_mmhg=80,systolic_fraction=0.35");
  using Q = hmcl::sim::FitQuantity;
  EXPECT_EQ(*t[Q::heart_rate_bpm], 70.0);
  EXPECT_EQ(*t[Q::co_l_min], 5.5);
  EXPECT_EQ(*t[Q::map_mmhg], 100.0);
  EXPECT_EQ(*t[Q::sbp_mmhg], 120.0);
  EXPECT_EQ(*t[Q::dbp_mmhg], 80.0);
  EXPECT_EQ(*t[Q::systolic_fraction], 0.35);
  EXPECT_FALSE(hmcl::sim::parse_fit_targets("co_l_min=5")[Q::map_mmhg]);
}

TEST(FitTargets, BadListsNameWhatIsWrong) {
  const std::pair<const char*, const char*> cases[] = {
      {"", "expects name=value"},
      {"cardiac_output=5", "unknown target 'cardiac_output'"},
      {"co_l_min=5,map_mmhg=1OO", "map_mmhg='1OO' is not a number"},
      {"co_l_min=", "co_l_min='' is not a number"},
      {"co_l_min=5 ", "co_l_min='5 ' is not a number"},
      {"co_l_min=nan", "co_l_min='nan' is not a number"},
      {"map_mmhg=100,map_mmhg=90", "gives map_mmhg twice"},
      {"co_l_min=5,", "'' is not name=value"},
      {"map_mmhg", "'map_mmhg' is not name=value"},
      {"heart_rate_bpm=300", "heart_rate_bpm=300 is out of range (20..250)"},
      {"systolic_fraction=1", "out of range (between 0 and 1, exclusive)"},
      {"co_l_min=-1", "co_l_min=-1 is out of range (above 0, at most 20 L/min)"},
      {"co_l_min=20.5", "co_l_min=20.5 is out of range (above 0, at most 20 L/min)"},
      {"map_mmhg=301", "map_mmhg=301 is out of range (above 0, at most 300 mmHg)"},
      {"sbp_mmhg=80,dbp_mmhg=80", "sbp_mmhg must be above dbp_mmhg"},
      {"map_mmhg=130,sbp_mmhg=120", "map_mmhg must be below sbp_mmhg"},
  };
  for (const auto& [text, message] : cases) {
    try {
      hmcl::sim::parse_fit_targets(text);
      ADD_FAILURE() << "'" << text << "' was taken";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << text << ": " << e.what();
    }
  }
}

TEST(FitCli, BadArgumentsExitTwoAndWriteNothing) {
  const ScratchDir dir;
  const std::string out = dir.file("out.json");
  const std::pair<std::string, std::string> cases[] = {
      {"--fit spo2=98 --fit-output " + out, "unknown target 'spo2'"},
      {"--fit co_l_min=five --fit-output " + out, "co_l_min='five' is not a number"},
      {"--fit co_l_min=5,co_l_min=6 --fit-output " + out, "gives co_l_min twice"},
      {"--fit co_l_min=5", "--fit needs --fit-output"},
      {"--fit-output " + out, "give --fit TARGETS"},
      {"--fit co_l_min=5 --fit map_mmhg=100 --fit-output " + out, "--fit is given twice"},
      {"--fit co_l_min=5 --fit-output " + out + " --csv " + dir.file("out.csv"), "--csv does not go with --fit"},
      {"--scenario as --fit co_l_min=5 --fit-output " + out + " --set drive=open_loop", "closed-loop drive"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
  }
  EXPECT_TRUE(dir.empty_of_outputs());
}

// The fit on a short run length (10 s a trial) from the pv bench reaches the
// normotensive targets in a bounded number of runs, and the file it writes,
// run on its own, gives the same figures.
TEST(FitCli, ReachesNormotensiveFromPvAndItsFileReproducesIt) {
  const ScratchDir dir;
  const std::string out = dir.file("out.json");
  const auto fit = run(std::string("--scenario pv --duration 10 --fit ") + kNormotensive + " --fit-output " + out);
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const int runs = runs_reported(fit.output);
  EXPECT_GE(runs, 1);
  EXPECT_LE(runs, hmcl::sim::kMaxFitRuns);
  // One console line per trial run.
  const std::regex trial_line("fit run [0-9]+:");
  EXPECT_EQ(std::distance(std::sregex_iterator(fit.output.begin(), fit.output.end(), trial_line), std::sregex_iterator()),
            runs)
      << fit.output;

  const nlohmann::json file = read_json(out);
  EXPECT_EQ(file["name"], "out");
  EXPECT_EQ(file["heart_rate_bpm"], 70.0);
  EXPECT_EQ(file["duration_s"], 10.0);
  // 35 % of a 70 bpm beat: ejection_s_per_sqrt_s · √T = 0.35·T.
  EXPECT_NEAR(file["reference"]["ejection_s_per_sqrt_s"].get<double>(), 0.35 * std::sqrt(60.0 / 70.0), 1e-5);
  // What it was fitted for, and nothing else, in the file's targets.
  const nlohmann::json expected_targets = {
      {"heart_rate_bpm", 70.0}, {"co_l_min", 5.0}, {"map_mmhg", 100.0}, {"systolic_fraction", 0.35}};
  EXPECT_EQ(file["targets"], expected_targets);

  const auto rerun = run(out + " --summary " + dir.file("out-summary.json"));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("targets (this run in brackets): heart_rate_bpm 70 (70), co_l_min 5 (5"),
            std::string::npos)
      << "the console compares the run with the file's targets:\n" << rerun.output;
  const nlohmann::json s = read_json(dir.file("out-summary.json"));
  EXPECT_NEAR(s["p_ao_mean_mmhg"].get<double>(), 100.0, 2.0);
  EXPECT_NEAR(s["co_l_min"].get<double>(), 5.0, 0.02 * 5.0);
  EXPECT_EQ(s["hr_bpm"], 70.0);
  EXPECT_EQ(s["fault_code"], 0);
  // The last trial line is this run: the file holds exactly what it ran.
  const std::string last_line = fit.output.substr(fit.output.rfind("fit run "));
  char figures[96];
  std::snprintf(figures, sizeof figures, "CO %.3f L/min, MAP %.1f, %.1f/%.1f mmHg", s["co_l_min"].get<double>(),
                s["p_ao_mean_mmhg"].get<double>(), s["p_ao_max_mmhg"].get<double>(), s["p_ao_min_mmhg"].get<double>());
  EXPECT_NE(last_line.find(figures), std::string::npos) << figures << "\n" << last_line;
}

// 120/80 at CO 5 needs a pulse pressure of 40 mmHg: more compliance than the
// AO cushion holds even filled to P1 (docs/control.md §10).
TEST(FitCli, UnreachableTargetNamesTheLimitingSettingAndWritesNothing) {
  const ScratchDir dir;
  const std::string out = dir.file("out.json");
  const auto r = run("--scenario pv --duration 10 --fit heart_rate_bpm=70,co_l_min=5,sbp_mmhg=120,dbp_mmhg=80 "
                     "--fit-output " + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("target not reached"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("limiting setting initial.ao_gas_mmhg"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at its upper end 160 mmHg"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_TRUE(dir.empty_of_outputs());
}

TEST(FitCli, SystolicFractionBeyondTheReferenceIsNamedBeforeAnyRun) {
  const ScratchDir dir;
  const auto r = run("--fit heart_rate_bpm=40,systolic_fraction=0.7 --fit-output " + dir.file("out.json"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("reference.ejection_s_per_sqrt_s"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("fit run 1"), std::string::npos) << r.output;
  EXPECT_TRUE(dir.empty_of_outputs());
}

// The shipped presets, made by --fit (docs/control.md §10 gives the
// commands), still meet their targets within the fit's own tolerance.
TEST(FitPresets, MeetTheirTargets) {
  struct Preset {
    const char* name;
    double hr, co, map, sbp, dbp;  // NaN: not a target
  };
  const double none = std::nan("");
  for (const Preset& p : {Preset{"normotensive-70", 70, 5.0, 100, none, none},
                          Preset{"hypertensive-70", 70, 5.0, none, 150, 95}}) {
    const ScratchDir dir;
    const auto r = run(std::string("--scenario ") + p.name + " --quiet --summary " + dir.file("out.json"));
    ASSERT_EQ(r.exit_code, 0) << p.name << "\n" << r.output;
    const nlohmann::json s = read_json(dir.file("out.json"));
    EXPECT_EQ(s["hr_bpm"], p.hr) << p.name;
    EXPECT_NEAR(s["co_l_min"].get<double>(), p.co, hmcl::sim::kFitFlowToleranceRelative * p.co) << p.name;
    const double tolerance = hmcl::sim::kFitPressureToleranceMmhg;
    for (const auto& [key, target] : {std::pair{"p_ao_mean_mmhg", p.map}, std::pair{"p_ao_max_mmhg", p.sbp},
                                      std::pair{"p_ao_min_mmhg", p.dbp}}) {
      if (!std::isnan(target)) {
        EXPECT_NEAR(s[key].get<double>(), target, tolerance) << p.name << " " << key;
      }
    }
    EXPECT_EQ(s["fault_code"], 0) << p.name;
  }
}

// The cushion part of a preset applied by the controller itself: the
// hypertensive bench with its AO cushion at pv's 70 mmHg misses 150/95 by
// ≈ 6 mmHg; set_ao_cushion_mmhg to the preset's 96.91 mmHg at t = 1 s brings it
// back within 0.5 mmHg.
TEST(FitPresets, TheControllerChargesTheCushionItself) {
  const ScratchDir dir;
  const std::string start = "--scenario hypertensive-70 --quiet --set initial.ao_gas_mmhg=70 ";
  const auto without = run(start + "--summary " + dir.file("out-without.json"));
  const auto with = run(start + "--set 'events=[{\"t_s\": 1, \"command\": \"set_ao_cushion_mmhg\", \"value\": 96.91}]' "
                        "--summary " + dir.file("out-with.json"));
  ASSERT_EQ(without.exit_code, 0) << without.output;
  ASSERT_EQ(with.exit_code, 0) << with.output;
  const nlohmann::json a = read_json(dir.file("out-without.json")), b = read_json(dir.file("out-with.json"));
  EXPECT_GT(150.0 - a["p_ao_max_mmhg"].get<double>(), 5.0);
  EXPECT_GT(95.0 - a["p_ao_min_mmhg"].get<double>(), 5.0);
  EXPECT_NEAR(b["p_ao_max_mmhg"].get<double>(), 150.0, 0.5);
  EXPECT_NEAR(b["p_ao_min_mmhg"].get<double>(), 95.0, 0.5);
  EXPECT_EQ(b["fault_code"], 0);
}

}  // namespace
