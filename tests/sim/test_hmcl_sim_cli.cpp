// hmcl-sim as a user runs it: every documented spelling works on every
// shipped scenario, and every bad input exits with 2, names what is wrong
// and leaves no output files behind.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_test_support.hpp"
#include "csv_table.hpp"

namespace {

namespace fs = std::filesystem;

using Result = hmcl::test::CommandResult;

Result run(const std::string& args) { return hmcl::test::run_tool("hmcl-sim", args); }

using hmcl::test::ScratchDir;

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// A run with a summary: what hmcl-sim printed, and the summary (null unless it exited 0).
struct SummaryRun {
  Result result;
  nlohmann::json summary;
};
SummaryRun run_with_summary(const std::string& args) {
  ScratchDir dir;
  SummaryRun r{run(args + " --summary " + dir.file("s.json")), {}};
  if (r.result.exit_code == 0) r.summary = read_json(dir.file("s.json"));
  return r;
}

// What a program printed from `start` to the end of that line; empty if it never printed `start`.
std::string line_from(const std::string& output, const std::string& start) {
  const auto at = output.find(start);
  return at == std::string::npos ? std::string() : output.substr(at, output.find('\n', at) - at);
}

// Short, open-loop runs: these tests are about the command line, not the physics.
// (duration_s by --set: a test may still give --duration, which comes after.)
const std::string kFast = " --set drive=open_loop --set summary_beats=2 --set duration_s=3 --quiet";

class EveryScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(EveryScenario, DocumentedSpellingsWork) {
  ScratchDir dir;
  const std::string name = GetParam();
  const std::string out = " --summary " + dir.file("s.json") + " --csv " + dir.file("c.csv");
  const std::string sweep = name == std::string("hr") ? " --set sweep.heart_rates_bpm=[60]" : "";
  const std::string spellings[] = {
      "--set heart_rate_bpm=75", "--set r_ao_dyn_s_cm5=144", "--set r_sys_dyn_s_cm5=2500", "--duration 20",
      "--seed 7",
  };
  for (const auto& spelling : spellings) {
    const Result r = run("--scenario " + name + kFast + " " + spelling + out + sweep);
    ASSERT_EQ(r.exit_code, 0) << spelling << "\n" << r.output;
    const auto s = read_json(dir.file("s.json"));
    EXPECT_TRUE(fs::exists(dir.file("c.csv")));
    if (spelling == "--set heart_rate_bpm=75") {
      EXPECT_EQ(s["hr_bpm"], 75.0);
    }
    if (spelling == "--set r_ao_dyn_s_cm5=144") {
      EXPECT_EQ(s["r_ao_dyn_s_cm5"], 144.0);
    }
    if (spelling == "--set r_sys_dyn_s_cm5=2500") {
      EXPECT_EQ(s["r_sys_dyn_s_cm5"], 2500.0);
    }
    if (spelling == "--duration 20") {
      EXPECT_NEAR(s["sim_time_s"].get<double>(), 20.0, 1e-9);
    }
    if (spelling == "--seed 7") {
      EXPECT_EQ(s["seed"], 7);
    }
  }

  // V_ref shapes only the closed loop's beat: there V_LV's extremes follow
  // it, away from the defaults (118.56 / 50.04 ml), on every bench.
  const struct {
    const char* spelling;
    const char* figure;
    double ml;
  } references[] = {{"--set v_ref_max_ml=110", "v_lv_max_ml", 110.0}, {"--set v_ref_min_ml=70", "v_lv_min_ml", 70.0}};
  for (const auto& reference : references) {
    const Result r =
        run("--scenario " + name + " --set summary_beats=2 --duration 6 --quiet " + reference.spelling + out + sweep);
    ASSERT_EQ(r.exit_code, 0) << reference.spelling << "\n" << r.output;
    EXPECT_NEAR(read_json(dir.file("s.json"))[reference.figure].get<double>(), reference.ml, 1.0) << reference.spelling;
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, EveryScenario, ::testing::Values("pv", "as", "svr", "hr"));

TEST(HmclSimCli, HrScenarioAddsASweep) {
  ScratchDir dir;
  const Result r = run("--scenario hr" + kFast + " --duration 6 --set sweep.heart_rates_bpm=[45,90] --summary " + dir.file("s.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = read_json(dir.file("s.json"));
  ASSERT_EQ(s["sweep"].size(), 2u);
  EXPECT_EQ(s["sweep"][0]["hr_bpm"], 45.0);
  EXPECT_EQ(s["sweep"][1]["hr_bpm"], 90.0);
}

TEST(HmclSimCli, CsvHeaderNamesEachColumnWithItsUnit) {
  ScratchDir dir;
  ASSERT_EQ(run("--scenario pv" + kFast + " --csv " + dir.file("c.csv")).exit_code, 0);
  std::ifstream in(dir.file("c.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_NE(header.find("t_s,"), std::string::npos);
  EXPECT_NE(header.find("p_lv_mmhg"), std::string::npos);
  EXPECT_NE(header.find("v_lv_ml"), std::string::npos);
  EXPECT_NE(header.find("g2_kg_per_pa_s"), std::string::npos);
  for (const char* resistance : {"r_ao_dyn_s_cm5", "r_sys_dyn_s_cm5", "r_mitral_dyn_s_cm5", "r_ao_estimate_dyn_s_cm5",
                                 "r_sys_estimate_dyn_s_cm5", "r_mitral_estimate_dyn_s_cm5", "model_disagreement"}) {
    EXPECT_NE(header.find(resistance), std::string::npos) << resistance;
  }
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 3000);  // one per 1 ms control period
  // The open loop has no estimator: its estimates are nan, the bench's values are not.
  for (const double r : hmcl::test::csv_column(dir.file("c.csv"), "r_sys_estimate_dyn_s_cm5")) ASSERT_TRUE(std::isnan(r));
  for (const double r : hmcl::test::csv_column(dir.file("c.csv"), "r_sys_dyn_s_cm5")) ASSERT_EQ(r, 1500.0);
}

// The summary gives the bench's true resistances (factor × configured), the
// estimator's means over the summary beats, and how long each authority
// limit held; the console says the same.
TEST(HmclSimCli, SummaryHasTheTrueAndEstimatedResistances) {
  const auto [r, s] = run_with_summary("--scenario pv --duration 8 --set summary_beats=3 --set plant.r_sys_factor=1.2 "
                                       "--set plant.r_mitral_factor=0.5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const struct {
    const char* bench;
    const char* estimate;
    double value;
  } resistances[] = {{"r_ao_dyn_s_cm5", "r_ao_estimate_mean_dyn_s_cm5", 34.0},
                     {"r_sys_dyn_s_cm5", "r_sys_estimate_mean_dyn_s_cm5", 1800.0},
                     {"r_mitral_dyn_s_cm5", "r_mitral_estimate_mean_dyn_s_cm5", 33.33}};
  for (const auto& resistance : resistances) {
    EXPECT_NEAR(s[resistance.bench].get<double>(), resistance.value, 1e-9) << resistance.bench;
    ASSERT_TRUE(s[resistance.estimate].is_number()) << resistance.estimate;
    EXPECT_NEAR(s[resistance.estimate].get<double>(), resistance.value, 0.05 * resistance.value) << resistance.estimate;
  }
  for (const char* fraction : {"fill_limited_fraction", "eject_limited_fraction", "supply_limited_fraction"}) {
    ASSERT_TRUE(s[fraction].is_number()) << fraction;
    EXPECT_GE(s[fraction].get<double>(), 0.0) << fraction;
    EXPECT_LE(s[fraction].get<double>(), 1.0) << fraction;
  }
  EXPECT_TRUE(s["model_disagreement_steps"].is_number_integer());
  EXPECT_NE(r.output.find("R estimated (mean) / bench: R_AO"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" / 1800   R_mitral "), std::string::npos) << r.output;
}

// A P1 target of 80 mmHg cannot push P_LV up to the aortic pressure the
// beat needs: the summary names the eject limit and the setting that lifts
// it, and so does the console. The PV bench at 160 mmHg has no limit.
TEST(HmclSimCli, AuthorityLimitIsNamedWithItsRemedy) {
  const std::string args = "--scenario pv --duration 8 --set summary_beats=3";
  const auto [limited, s] = run_with_summary(args + " --set p1_ref_mmhg=80");
  ASSERT_EQ(limited.exit_code, 0) << limited.output;
  EXPECT_EQ(s["authority_limit"], "eject_limited");
  EXPECT_GE(s["eject_limited_fraction"].get<double>(), 0.02);
  EXPECT_NE(s["authority_hint"].get<std::string>().find("p1_ref_mmhg"), std::string::npos) << s["authority_hint"];
  const std::string line = line_from(limited.output, "authority limit: eject_limited ");
  EXPECT_NE(line.find("% of the summary beats — raise p1_ref_mmhg"), std::string::npos) << limited.output;

  const auto [free, free_summary] = run_with_summary(args);
  ASSERT_EQ(free.exit_code, 0) << free.output;
  EXPECT_TRUE(free_summary["authority_limit"].is_null()) << free_summary["authority_limit"];
  EXPECT_TRUE(free_summary["authority_hint"].is_null()) << free_summary["authority_hint"];
  EXPECT_EQ(free.output.find("authority limit"), std::string::npos) << free.output;
}

// Each sweep rate has its own limits: 120 bpm cannot fill the LV in time.
TEST(HmclSimCli, SweepRunsNameTheirOwnAuthorityLimit) {
  const auto [r, s] =
      run_with_summary("--scenario hr --duration 8 --set summary_beats=3 --set 'sweep.heart_rates_bpm=[60,120]'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(s["sweep"].size(), 2u);
  EXPECT_TRUE(s["sweep"][0]["authority_limit"].is_null()) << s["sweep"][0]["authority_limit"];
  EXPECT_EQ(s["sweep"][1]["authority_limit"], "fill_limited");
  EXPECT_NE(s["sweep"][1]["authority_hint"].get<std::string>().find("initial.la_gas_mmhg"), std::string::npos);
  EXPECT_GT(s["sweep"][1]["fill_limited_fraction"].get<double>(), s["sweep"][1]["eject_limited_fraction"].get<double>());
  EXPECT_NE(line_from(r.output, "sweep   120 bpm:").find("fill_limited"), std::string::npos) << r.output;
}

// Figure 5: a clamp turned at 6 s; the summary beats are after it, with the
// bench's new resistance and the estimator's within 5 % of it.
TEST(HmclSimCli, StepScenariosEndAtTheSteppedResistance) {
  const struct {
    const char* name;
    const char* bench;
    const char* estimate;
    double after;
  } steps[] = {{"as-step", "r_ao_dyn_s_cm5", "r_ao_estimate_mean_dyn_s_cm5", 144.0},
               {"svr-step", "r_sys_dyn_s_cm5", "r_sys_estimate_mean_dyn_s_cm5", 2500.0}};
  for (const auto& step : steps) {
    const auto [r, s] = run_with_summary(std::string("--scenario ") + step.name + " --quiet");
    ASSERT_EQ(r.exit_code, 0) << step.name << "\n" << r.output;
    EXPECT_EQ(s["scenario"], step.name);
    EXPECT_EQ(s[step.bench], step.after) << step.name;
    EXPECT_NEAR(s[step.estimate].get<double>(), step.after, 0.05 * step.after) << step.name;
  }
  const Result help = run("--help");
  EXPECT_NE(help.output.find("as-step|svr-step"), std::string::npos) << help.output;
}

// With an estimator the plot gains a row: the resistances, bench and estimated.
TEST(HmclSimCli, PlotShowsResistancesWhenThereAreEstimates) {
  ScratchDir dir;
  // A PNG's height is the big-endian u32 at bytes 20..23 (IHDR).
  const auto png_height = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::array<unsigned char, 24> head{};
    in.read(reinterpret_cast<char*>(head.data()), head.size());
    return (unsigned(head[20]) << 24) | (unsigned(head[21]) << 16) | (unsigned(head[22]) << 8) | unsigned(head[23]);
  };
  const Result closed = run("--scenario pv --duration 3 --set summary_beats=2 --quiet --plot " + dir.file("c.png"));
  if (closed.exit_code == 4) {  // matplotlib missing: nothing to look at
    EXPECT_NE(closed.output.find("matplotlib"), std::string::npos) << closed.output;
    return;
  }
  ASSERT_EQ(closed.exit_code, 0) << closed.output;
  const Result open = run("--scenario pv" + kFast + " --plot " + dir.file("o.png"));
  ASSERT_EQ(open.exit_code, 0) << open.output;
  EXPECT_GT(png_height(dir.file("c.png")), png_height(dir.file("o.png")));
}

struct BadInput {
  const char* what;
  std::string args;
  const char* must_mention;
};

TEST(HmclSimCli, EveryBadInputExitsTwoNamesTheKeyAndWritesNothing) {
  ScratchDir dir;
  const std::string unknown_key = dir.write("unknown.json", R"({"heart_rate_bmp": 60})");
  const std::string wrong_type = dir.write("type.json", R"({"heart_rate_bpm": "sixty"})");
  const std::string nested_unknown = dir.write("nested.json", R"({"bench": {"lv_tank_volume_ml": 300}})");
  const std::string negative_volume = dir.write("neg.json", R"({"bench": {"ao_tank_volume_l": -1.1}})");
  const std::string malformed = dir.write("bad.json", R"({"heart_rate_bpm": 60,,})");
  const std::string not_object = dir.write("array.json", R"([1, 2, 3])");
  const std::string huge_number = dir.write("huge.json", R"({"heart_rate_bpm": 1e400})");
  const std::string sweep_of_objects = dir.write("sweep.json", R"({"sweep": {"heart_rates_bpm": [{}]}})");
  const std::string twice = dir.write("twice.json", R"({"heart_rate_bpm": 300, "heart_rate_bpm": 75})");
  const std::string nested_twice =
      dir.write("nested-twice.json", R"({"bench": {}, "bench": {"lv_tank_volume_l": 0.3}})");
  const std::string scenario = dir.write("scenario.json", "{}");
  fs::create_directory(dir.file("folder.json"));
  // Nesting the schema does not descend into (issue 12: 10⁶ levels overflowed the stack).
  const auto nested = [](std::size_t levels) { return std::string(levels, '[') + std::string(levels, ']'); };
  const std::string deep_events = dir.write("deep-events.json", R"({"events": )" + nested(1000000) + "}");
  const std::string deep_sweep =
      dir.write("deep-sweep.json", R"({"sweep": {"heart_rates_bpm": )" + nested(1000000) + "}}");
  const std::string deep_event_value = dir.write(
      "deep-value.json", R"({"events": [{"t_s": 1, "set": "r_sys_dyn_s_cm5", "value": )" + nested(1000000) + "}]}");
  const std::string deep_document = dir.write("deep-document.json", nested(1000000));
  const BadInput cases[] = {
      {"unknown key in file", unknown_key, "heart_rate_bmp"},
      {"wrong type in file", wrong_type, "heart_rate_bpm"},
      {"unknown nested key", nested_unknown, "bench.lv_tank_volume_ml"},
      {"negative volume", negative_volume, "bench.ao_tank_volume_l"},
      {"negative liquid", "--scenario pv --set initial.lv_liquid_ml=-5", "initial.lv_liquid_ml"},
      {"heart rate too low", "--scenario pv --set heart_rate_bpm=19", "heart_rate_bpm"},
      {"heart rate too high", "--scenario pv --set heart_rate_bpm=251", "heart_rate_bpm"},
      {"unknown --set key", "--scenario pv --set heart_rate=60", "heart_rate"},
      {"wrong --set type", "--scenario pv --set heart_rate_bpm=fast", "heart_rate_bpm"},
      {"bad choice", "--scenario pv --set controller=pid", "controller"},
      {"unknown plant integrator", "--scenario pv --set plant.integrator=euler", "plant.integrator"},
      {"plant substeps", "--scenario pv --set plant.substeps_per_period=0", "plant.substeps_per_period"},
      {"array length", "--scenario pv --set sensors.bias_mmhg=[1,2]", "sensors.bias_mmhg"},
      {"span error beyond its range", "--scenario pv --set sensors.span_error_percent=[0,0,0,0,0,0,21]",
       "sensors.span_error_percent"},
      {"drift beyond its range", "--scenario pv --set sensors.drift_mmhg_per_min=[61,0,0,0,0,0,0]",
       "sensors.drift_mmhg_per_min"},
      {"calibration in the open loop", "--scenario pv --set drive=open_loop --set calibration.run=true",
       "calibration.run"},
      {"hold pressure above the tank limit", "--scenario pv --set calibration.hold_mmhg=260",
       "calibration.hold_mmhg"},
      {"negative leak", "--scenario pv --set plant.valve_leak_kg_per_pa_s=[0,0,-1e-9,0,0,0,0]",
       "plant.valve_leak_kg_per_pa_s"},
      {"drift event channel", R"(--scenario pv --set 'events=[{"t_s":1,"set":"sensors.drift_mmhg_per_min[7]","value":1}]')",
       "events[0].set"},
      {"fault event name", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.sensor_melted[2]"}]')",
       "events[0].set"},
      {"fault sensor channel", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.sensor_open[7]"}]')",
       "events[0].set"},
      {"fault valve index", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.valve_stuck_open[g1]"}]')",
       "events[0].set"},
      {"fault tank index", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.gas_leak_kg_per_pa_s[3]","value":1e-8}]')",
       "events[0].set"},
      {"fault supply loss indexed", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.supply_loss[0]"}]')",
       "events[0].set"},
      {"fault without a value given one", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.sensor_short[1]","value":1}]')",
       "events[0].value"},
      {"fault noise missing value", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.sensor_noise_mmhg[2]"}]')",
       "events[0].value"},
      {"fault noise out of range", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.sensor_noise_mmhg[2]","value":0}]')",
       "events[0].value"},
      {"fault gas leak out of range", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.gas_leak_kg_per_pa_s[0]","value":1e-3}]')",
       "events[0].value"},
      {"fault liquid leak negative", R"(--scenario pv --set 'events=[{"t_s":1,"set":"fault.liquid_leak_ml_per_s[0]","value":-1}]')",
       "events[0].value"},
      {"v_ref order", "--scenario pv --set v_ref_min_ml=130", "v_ref_min_ml"},
      {"unreadable file", dir.file("does-not-exist.json"), "does-not-exist.json"},
      {"malformed JSON", malformed, "bad.json"},
      {"not an object", not_object, "array.json"},
      {"unknown scenario", "--scenario xyz", "xyz"},
      {"bad duration", "--scenario pv --duration -3", "--duration"},
      {"bad seed", "--scenario pv --seed 1.5", "--seed"},
      {"unknown option", "--scenario pv --frobnicate", "--frobnicate"},
      {"missing output folder", "--scenario pv --log /nonexistent-dir/x.log", "/nonexistent-dir"},
      {"too short for the summary", "--scenario pv --duration 2", "duration_s"},
      {"event field", R"(--scenario pv --set 'events=[{"t_s":1,"command":"start","valu":3}]')", "events[0].valu"},
      {"event command", R"(--scenario pv --set 'events=[{"t_s":1,"command":"jump"}]')", "events[0].command"},
      {"event resistance", R"(--scenario pv --set 'events=[{"t_s":1,"set":"r_foo","value":3}]')", "events[0].set"},
      {"event value", R"(--scenario pv --set 'events=[{"t_s":1,"command":"set_heart_rate_bpm","value":300}]')",
       "events[0].value"},
      {"event time order", R"(--scenario pv --set 'events=[{"t_s":5,"command":"stop"},{"t_s":2,"command":"start"}]')",
       "events[1].t_s"},
      {"event after the run", R"(--scenario pv --set 'events=[{"t_s":50,"command":"stop"}]')", "events[0].t_s"},
      {"event after the last period", R"(--scenario pv --duration 7 --set 'events=[{"t_s":6.9996,"command":"stop"}]')",
       "events[0].t_s"},
      {"events slow the summary's beats", "--scenario pv --duration 7 --log " + dir.file("out.log") +
       R"( --set 'events=[{"t_s":1,"command":"set_heart_rate_bpm","value":20}]')", "with its events"},
      {"number beyond a double", "--scenario pv --set heart_rate_bpm=1e400", "heart_rate_bpm"},
      {"negative number beyond a double", "--scenario pv --set heart_rate_bpm=-1e400", "heart_rate_bpm"},
      {"number beyond a double in a file", huge_number, "heart_rate_bpm"},
      {"sweep of strings", R"(--scenario pv --set 'sweep.heart_rates_bpm=["a"]')", "sweep.heart_rates_bpm[0]"},
      {"sweep of arrays", "--scenario pv --set 'sweep.heart_rates_bpm=[[60]]'", "sweep.heart_rates_bpm[0]"},
      {"sweep of objects", "--scenario pv --set 'sweep.heart_rates_bpm=[{}]'", "sweep.heart_rates_bpm[0]"},
      {"sweep of objects in a file", sweep_of_objects, "sweep.heart_rates_bpm[0]"},
      {"a folder as the scenario file", dir.file("folder.json"), "folder.json' is a folder"},
      {"a key twice in a file", twice, "key 'heart_rate_bpm' is given twice"},
      {"an object twice in a file", nested_twice, "key 'bench' is given twice"},
      {"a key twice in --set", "--scenario pv --set heart_rate_bpm=60 --set heart_rate_bpm=70",
       "heart_rate_bpm' twice"},
      {"value just above its range", "--scenario pv --set heart_rate_bpm=250.000001", "= 250.000001 is out of range"},
      {"duration just above its range", "--scenario pv --duration 86400.001",
       "--duration: key 'duration_s' = 86400.001"},
      {"infinite duration", "--scenario pv --duration inf", "--duration"},
      {"duration not a number", "--scenario pv --duration nan", "--duration"},
      {"key with an empty part", "--scenario pv --set bench.=1", "'bench.' is malformed"},
      {"empty value", "--scenario pv --set heart_rate_bpm=", "is empty"},
      {"an option as a value", "--scenario pv --log --quiet", "--log needs a value"},
      {"option twice", "--scenario pv --scenario as", "--scenario is given twice"},
      {"output option twice", "--scenario pv --log a.log --log b.log", "--log is given twice"},
      {"defaults is no scenario", "--scenario defaults", "defaults"},
      {"scenario name and file", "--scenario pv " + scenario, "not both"},
      {"image without qemu", "--scenario pv --image x.elf", "--image"},
      {"qemu link without qemu", "--scenario pv --qemu-link uart", "--qemu-link chooses the link for --target qemu"},
      {"unknown qemu link", "--scenario pv --target qemu --qemu-link pipe",
       "--qemu-link must be semihosting or uart, got 'pipe'"},
      {"sweep run too short", "--scenario hr --duration 7 --log " + dir.file("out.log"),
       "at 30 bpm in the sweep run sweep.heart_rates_bpm[0]; summary_beats = 5 needs 6"},
      {"too short, with a log", "--scenario pv --duration 2 --log " + dir.file("out.log"), "needs 6"},
      {"far too short", "--scenario pv --duration 1e-300 --log " + dir.file("out.log"), "begins 0 beats"},
      {"output is a folder", "--scenario pv --log " + dir.file("folder.json"), "is a folder"},
      {"empty output path", "--scenario pv --log ''", "the path is empty"},
      {"output folder takes no file", "--scenario pv --log /proc/out.log", "no file can be created in folder '/proc'"},
      {"two outputs, one file", "--scenario pv --log " + dir.file("out.csv"), "one file"},
      {"two outputs, one file by another name", "--scenario pv --log " + dir.file("folder.json/../out.json"),
       "one file"},
      {"output over the scenario file", scenario + " --log " + scenario, "the scenario file"},
      {"missing firmware image", "--scenario pv --target qemu --image /nonexistent.elf", "/nonexistent.elf"},
      {"missing serial port", "--scenario pv --target serial:/nonexistent-port", "/nonexistent-port"},
      // Just past each end of the ranges (the ends themselves: RunSummaryLimits.EveryNewKeyTakesBothEndsOfItsRange).
      {"R_AO factor too low", "--scenario pv --set plant.r_ao_factor=0.049", "plant.r_ao_factor' = 0.049"},
      {"R_AO factor too high", "--scenario pv --set plant.r_ao_factor=20.001", "plant.r_ao_factor' = 20.001"},
      {"R_sys factor too low", "--scenario pv --set plant.r_sys_factor=0.049", "plant.r_sys_factor' = 0.049"},
      {"R_sys factor too high", "--scenario pv --set plant.r_sys_factor=20.001", "plant.r_sys_factor' = 20.001"},
      {"R_mitral factor too low", "--scenario pv --set plant.r_mitral_factor=0.049", "plant.r_mitral_factor' = 0.049"},
      {"R_mitral factor too high", "--scenario pv --set plant.r_mitral_factor=20.001",
       "plant.r_mitral_factor' = 20.001"},
      {"valve map error too low", "--scenario pv --set plant.valve_map_error_percent=-50.001",
       "plant.valve_map_error_percent' = -50.001"},
      {"valve map error too high", "--scenario pv --set plant.valve_map_error_percent=100.001",
       "plant.valve_map_error_percent' = 100.001"},
      {"link garbage without a link",
       R"(--scenario pv --set 'events=[{"t_s": 1, "set": "fault.link_garbage_bytes", "value": 10}]')",
       "'fault.link_garbage_bytes' needs a link to write on: --log"},
      {"link garbage beyond its range",
       R"(--scenario pv --set 'events=[{"t_s": 1, "set": "fault.link_garbage_bytes", "value": 100001}]')",
       "events[0].value"},
      {"step load without an application",
       R"(--scenario pv --set 'events=[{"t_s": 1, "set": "fault.step_load_instructions", "value": 300000}]')",
       "'fault.step_load_instructions' needs a target with the step-load test hook"},
      {"step load on a real board",
       R"(--scenario pv --target serial:/dev/null --set 'events=[{"t_s": 1, "set": "fault.step_load_instructions", "value": 300000}]')",
       "a real board has none"},
      {"step load beyond its range",
       R"(--scenario pv --log /dev/null --set 'events=[{"t_s": 1, "set": "fault.step_load_instructions", "value": 1000001}]')",
       "events[0].value"},
      {"step load not a whole number",
       R"(--scenario pv --log /dev/null --set 'events=[{"t_s": 1, "set": "fault.step_load_instructions", "value": 0.5}]')",
       "events[0].value"},
      {"step load below zero",
       R"(--scenario pv --log /dev/null --set 'events=[{"t_s": 1, "set": "fault.step_load_instructions", "value": -1}]')",
       "events[0].value"},
      {"a target out of its range", "--scenario pv --set targets.co_l_min=-1",
       "key 'targets': co_l_min=-1 is out of range"},
      {"a target above its range", "--scenario pv --set targets.co_l_min=20.001",
       "key 'targets': co_l_min=20.001 is out of range (above 0, at most 20 L/min)"},
      {"a pressure target above the transducers", "--scenario pv --set targets.sbp_mmhg=1e300",
       "is out of range (above 0, at most 300 mmHg)"},
      {"targets that contradict each other", "--scenario pv --set targets.sbp_mmhg=80 --set targets.dbp_mmhg=90",
       "key 'targets': sbp_mmhg must be above dbp_mmhg"},
      {"a target the fit does not know", "--scenario pv --set targets.pulse_mmhg=40", "unknown key 'targets.pulse_mmhg'"},
      {"relief valve set negative", "--scenario pv --set plant.relief_valve_mmhg=-1", "plant.relief_valve_mmhg' = -1"},
      {"conductance prior negative", "--scenario pv --set ekf.path_conductance_prior_sigma=-0.001",
       "ekf.path_conductance_prior_sigma' = -0.001"},
      {"conductance prior too wide", "--scenario pv --set ekf.path_conductance_prior_sigma=10.001",
       "ekf.path_conductance_prior_sigma' = 10.001"},
      {"conductance walk negative", "--scenario pv --set ekf.path_conductance_walk_per_sqrt_s=-0.001",
       "ekf.path_conductance_walk_per_sqrt_s' = -0.001"},
      {"conductance walk too fast", "--scenario pv --set ekf.path_conductance_walk_per_sqrt_s=10.001",
       "ekf.path_conductance_walk_per_sqrt_s' = 10.001"},
      {"conductance floor too low", "--scenario pv --set ekf.path_conductance_min=0.000999",
       "ekf.path_conductance_min' = 0.000999"},
      {"conductance floor above 1", "--scenario pv --set ekf.path_conductance_min=1.001",
       "ekf.path_conductance_min' = 1.001"},
      {"conductance ceiling below 1", "--scenario pv --set ekf.path_conductance_max=0.999",
       "ekf.path_conductance_max' = 0.999"},
      {"conductance ceiling too high", "--scenario pv --set ekf.path_conductance_max=1000.001",
       "ekf.path_conductance_max' = 1000.001"},
      // The board's validator, applied to every closed-loop scenario (config/validate.hpp).
      {"every sensor disabled", "--scenario pv --set 'sensors.enabled=[false,false,false,false,false,false,false]'",
       "would be refused by the board: sensors.enabled_mask: out_of_range (derived: "},
      // A sensor left out leaves a protection blind (safety/protections.hpp).
      {"no P_LV,g", "--scenario pv --set 'sensors.enabled=[true,false,true,true,true,true,true]'",
       "would be refused by the board: sensors.enabled_mask: blinds_tank_overpressure: channel 1 not enabled"},
      {"no P_LA", "--scenario pv --set 'sensors.enabled=[true,true,true,true,true,true,false]'",
       "would be refused by the board: sensors.enabled_mask: blinds_tank_overpressure: channel 6 not enabled"},
      {"no P1", "--scenario pv --set 'sensors.enabled=[false,true,true,true,true,true,true]'",
       "would be refused by the board: sensors.enabled_mask: blinds_supply_overpressure: channel 0 not enabled"},
      {"a supply above the tanks' limit", "--scenario pv --set safety.max_tank_mmhg=150",
       "would be refused by the board: p1_ref_gauge_pa: out_of_range"},
      {"a fill allowance that hides a leak", "--scenario pv --set safety.max_fill_error_ml=21",
       "key 'safety.max_fill_error_ml' = 21 is out of range (0, 20]"},
      {"a missing run of 0.2 s", "--scenario pv --set safety.max_missing_steps=200",
       "would be refused by the board: safety.max_missing_steps: out_of_range"},
      {"a tank limit the sensors cannot see", "--scenario pv --set safety.max_tank_mmhg=300",
       "would be refused by the board: safety.max_tank_gauge_pa: out_of_range (key 'safety.max_tank_mmhg'"},
      {"a missing-sensor limit of zero", "--scenario pv --set safety.max_missing_steps=0",
       "key 'safety.max_missing_steps' = 0 is out of range [1, 65534]"},
      {"P1 target above the balance-tank limit", "--scenario pv --set p1_ref_mmhg=285",
       "would be refused by the board: p1_ref_gauge_pa: out_of_range (key 'p1_ref_mmhg'"},
      {"a valve that cannot open", "--scenario pv --set 'valves.g_max_kg_per_pa_s=[0,2e-7,6e-7,1e-7,1e-7,1e-7,1e-7]'",
       "valves.max_conductance_kg_per_pa_s[0]: out_of_range"},
      {"events nested 10⁶ deep", deep_events, "key 'events' nests arrays or objects more than 64 levels deep"},
      {"sweep nested 10⁶ deep", deep_sweep, "key 'sweep.heart_rates_bpm' nests arrays or objects more than 64"},
      {"event value nested 10⁶ deep", deep_event_value, "key 'events[0].value' nests arrays or objects more than 64"},
      {"a document nested 10⁶ deep", deep_document, "deep-document.json': the JSON nests arrays or objects"},
      {"--set sweep nested 65 deep", "--scenario pv --set 'sweep.heart_rates_bpm=" + nested(65) + "'",
       "key 'sweep.heart_rates_bpm' nests arrays or objects more than 64 levels deep"},
      {"--set event value nested 65 deep",
       R"(--scenario pv --set 'events=[{"t_s": 1, "set": "r_sys_dyn_s_cm5", "value": )" + nested(63) + "}]'",
       "key 'events[0].value' nests arrays or objects more than 64 levels deep"},
      // Bytes the shell passes that are not UTF-8: the summary (JSON) could not hold them after the run.
      {"--set string not UTF-8", R"sh(--scenario pv --set "name=$(printf '\377')")sh",
       "--set: the value of key 'name' is not valid UTF-8"},
      {"--set string cut inside a UTF-8 sequence", R"sh(--scenario pv --set "description=ab$(printf '\303')")sh",
       "--set: the value of key 'description' is not valid UTF-8"},
  };
  for (const auto& c : cases) {
    const std::string outputs = " --csv " + dir.file("out.csv") + " --summary " + dir.file("out.json") +
                                " --plot " + dir.file("out.png");
    const Result r = run(outputs + " " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.what << ": " << r.output;
    EXPECT_NE(r.output.find(c.must_mention), std::string::npos) << c.what << ": message does not name '"
                                                                   << c.must_mention << "': " << r.output;
    EXPECT_TRUE(dir.empty_of_outputs()) << c.what << " left output files behind";
  }
}

// The plot is drawn by a program started without a shell: a scenario name or
// a path is one argument, whatever it holds. (Run in the scratch folder: a
// shell would make INJECTED and X there.)
TEST(HmclSimCli, PlotRunsNoShell) {
  ScratchDir dir;
  const std::string plot = "p$(touch X).png";
  const Result r = hmcl::test::run_shell("cd " + dir.file("") + " && " + hmcl::test::tool_path("hmcl-sim") +
                                         " --scenario pv" + kFast + " --set 'name=x$(touch INJECTED)' --plot '" +
                                         plot + "' 2>&1");
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.output;  // 4: matplotlib missing
  EXPECT_FALSE(fs::exists(dir.file("INJECTED"))) << "the scenario name went through a shell";
  EXPECT_FALSE(fs::exists(dir.file("X"))) << "the plot path went through a shell";
  if (r.exit_code == 0) {
    EXPECT_TRUE(fs::exists(dir.file(plot)));
  }
}

// Without --csv the plot reads a scratch CSV: gone after a failed run too.
TEST(HmclSimCli, PlotScratchFileIsRemovedWhenTheRunFails) {
  ScratchDir dir;
  fs::create_directory(dir.file("tmp"));
  const Result r = hmcl::test::run_shell(
      "TMPDIR=" + dir.file("tmp") + " " + hmcl::test::tool_path("hmcl-sim") +
      R"( --scenario pv --quiet --set 'events=[{"t_s":1,"command":"set_v_ref_max_ml","value":5000}]' --plot )" +
      dir.file("p.png") + " 2>&1");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("refused"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_empty(dir.file("tmp"))) << "scratch files left in TMPDIR";
}

// A symlink is followed (the link stays, its file gets the CSV); a FIFO is
// written, not replaced by a regular file.
TEST(HmclSimCli, OutputsThroughLinksAndFifosLeaveThemInPlace) {
  ScratchDir dir;
  fs::create_directory(dir.file("real"));
  fs::create_symlink("real/target.csv", dir.file("link.csv"));
  ASSERT_EQ(::mkfifo(dir.file("fifo.json").c_str(), 0600), 0);
  std::string from_fifo;
  std::thread reader([&] {
    std::ifstream in(dir.file("fifo.json"));
    from_fifo.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  const Result r =
      run("--scenario pv" + kFast + " --csv " + dir.file("link.csv") + " --summary " + dir.file("fifo.json"));
  // Should hmcl-sim never have opened the FIFO, this releases the reader.
  if (const int fd = ::open(dir.file("fifo.json").c_str(), O_WRONLY | O_NONBLOCK); fd >= 0) ::close(fd);
  reader.join();
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::is_symlink(dir.file("link.csv")));
  EXPECT_EQ(fs::file_size(dir.file("real/target.csv")), fs::file_size(dir.file("link.csv")));
  std::ifstream csv(dir.file("real/target.csv"));
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t_s,", 0), 0u) << header;
  EXPECT_TRUE(fs::is_fifo(dir.file("fifo.json")));
  EXPECT_EQ(nlohmann::json::parse(from_fifo)["scenario"], "pv");
}

// A fault stops the heart: the window holds no beat, and its figures are
// null, not zeros that read as measurements.
TEST(HmclSimCli, FaultedRunWritesNullForWhatWasNotMeasured) {
  ScratchDir dir;
  const Result r = run("--scenario pv --set summary_beats=2 --duration 3 --quiet --set safety.max_tank_mmhg=100 --set calibration.hold_mmhg=50 --set p1_ref_mmhg=95 "
                       "--summary " + dir.file("s.json"));
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("the run at 60 bpm (overpressure)"), std::string::npos) << r.output;
  const auto s = read_json(dir.file("s.json"));
  EXPECT_EQ(s["beats"], 0);
  for (const char* figure : {"p_lv_max_mmhg", "p_ao_min_mmhg", "p_la_mean_mmhg", "v_lv_max_ml", "sv_ml", "co_l_min",
                             "fill_limited_fraction", "eject_limited_fraction", "supply_limited_fraction",
                             "r_ao_estimate_mean_dyn_s_cm5", "r_sys_estimate_mean_dyn_s_cm5",
                             "r_mitral_estimate_mean_dyn_s_cm5", "authority_limit", "authority_hint"}) {
    EXPECT_TRUE(s[figure].is_null()) << figure << " = " << s[figure];
  }
  EXPECT_EQ(s["r_mitral_dyn_s_cm5"], 66.66);  // the bench was there, measured or not
  EXPECT_TRUE(s["first_fault_s"].is_number());
}

TEST(HmclSimCli, AFailedCalibrationExitsSixNamesTheChannelAndWritesNothing) {
  ScratchDir dir;
  const Result r = run("--scenario pv --quiet --set calibration.run=true "
                       "--set 'sensors.span_error_percent=[0,-100,0,0,0,0,0]' --summary " + dir.file("s.json") +
                       " --csv " + dir.file("r.csv"));
  EXPECT_EQ(r.exit_code, 6) << r.output;
  EXPECT_NE(r.output.find("the transducer calibration failed: stuck on p_lv_gas"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the controller keeps its configuration"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("s.json")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("r.csv")));
}

TEST(HmclSimCli, ACalibratedRunReportsWhatItFound) {
  ScratchDir dir;
  const Result r = run("--scenario pv --set calibration.run=true --set 'sensors.bias_mmhg=[0,-2,0,0,0,0,0]' "
                       "--summary " + dir.file("s.json"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("calibration (13.5 s, hold"), std::string::npos) << r.output;
  const auto s = read_json(dir.file("s.json"));
  EXPECT_EQ(s["calibration"]["succeeded"], true);
  EXPECT_NEAR(s["calibration"]["offset_mmhg"]["p_lv_gas"].get<double>(), -2.0, 0.1);
  EXPECT_TRUE(s["calibration"]["channel"].is_null());
  EXPECT_GE(s["v_lv_min_under_control_ml"].get<double>(), 45.0);
}

TEST(HmclSimCli, FaultedSweepRunIsNamed) {
  const Result r = run("--scenario hr --set summary_beats=2 --duration 3 --quiet --set safety.max_tank_mmhg=100 --set calibration.hold_mmhg=50 --set p1_ref_mmhg=95 "
                       "--set sweep.heart_rates_bpm=[45]");
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("the sweep run at 45 bpm (overpressure)"), std::string::npos) << r.output;
}

// Where max_tank_mmhg = 140 stops the bench, Tank 1 charged to 200 mmHg at
// the start, above its 139 mmHg target (P1_ref stays below the tanks' limit;
// Tank 1 has no vent, so it comes down only as the LV uses its gas): the
// 60 bpm runs stay below it, 120 bpm overshoots it after a beat (t ≈ 0.6 s),
// 250 bpm before any (t ≈ 0.1 s).
const std::string kSweepOverpressure =
    "--scenario hr --set summary_beats=2 --duration 4 --set safety.max_tank_mmhg=140 --set p1_ref_mmhg=139 "
    "--set initial.p1_mmhg=200";

// A sweep rate the supervisor stopped is marked on its console line as a
// faulted run is, and the summary's top-level fault_code holds it (issue 12:
// normal figures, and fault_code 0 with exit code 5).
TEST(HmclSimCli, FaultedSweepRateIsMarkedAndInTheTopLevelFaultCode) {
  ScratchDir dir;
  const Result r = run(kSweepOverpressure + " --set 'sweep.heart_rates_bpm=[60,120,250]' --summary " +
                       dir.file("s.json"));
  EXPECT_EQ(r.exit_code, 5) << r.output;
  const auto s = read_json(dir.file("s.json"));
  ASSERT_EQ(s["sweep"].size(), 3u);
  EXPECT_EQ(s["sweep"][0]["fault_code"], 0);
  EXPECT_EQ(s["sweep"][1]["fault_code"], 1);  // overpressure
  EXPECT_EQ(s["sweep"][2]["fault_code"], 1);
  EXPECT_EQ(s["fault_code"], 1) << "the top-level fault_code is every run's";
  EXPECT_TRUE(s["first_fault_s"].is_null()) << "the main run's own: it did not fault";

  EXPECT_FALSE(r.output.rfind("FAULT", 0) == 0 || r.output.find("\nFAULT") != std::string::npos)
      << "the main run did not fault: " << r.output;
  EXPECT_EQ(line_from(r.output, "sweep    60 bpm: ").find("FAULT"), std::string::npos) << r.output;
  const std::string after_a_beat = line_from(r.output, "sweep   120 bpm: FAULT at t = 0.");
  EXPECT_NE(after_a_beat.find(" s: overpressure — SV "), std::string::npos) << r.output;
  const std::string before_any = line_from(r.output, "sweep   250 bpm: FAULT at t = 0.");
  EXPECT_NE(before_any.find(" s: overpressure — no complete beat"), std::string::npos) << r.output;
}

// A sweep run that fails after the main run is named by its rate, and the
// main run's CSV and log, whole as they are, stay .partial: the run as asked
// for failed (issue 12: they were committed, and the message named no run).
TEST(HmclSimCli, FailedSweepRunIsNamedAndLeavesNoOutputClaimingSuccess) {
  ScratchDir dir;
  // By t = 3 s the 250 bpm run has latched overpressure: it refuses the start that the 60 bpm runs take.
  const Result r = run(kSweepOverpressure + R"( --set 'sweep.heart_rates_bpm=[60,250]')" +
                       R"( --set 'events=[{"t_s": 3, "command": "start"}]' --csv )" + dir.file("out.csv") +
                       " --log " + dir.file("out.log") + " --summary " + dir.file("out.json"));
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("run failed in the sweep run at 250 bpm: events[0] (t = 3 s): the controller refused the "
                          "command: rejected_while_faulted"),
            std::string::npos)
      << r.output;
  for (const char* output : {"out.csv", "out.log"}) {
    const std::string path = dir.file(output);
    EXPECT_FALSE(fs::exists(path)) << output;
    EXPECT_FALSE(fs::exists(path + ".tmp")) << output;
    EXPECT_TRUE(fs::exists(path + ".partial")) << output;
    EXPECT_NE(r.output.find("kept in " + path + ".partial"), std::string::npos) << r.output;
  }
  EXPECT_EQ(hmcl::test::read_csv(dir.file("out.csv.partial")).size(), 4001u) << "the main run's rows, all of them";
  for (const char* name : {"out.json", "out.json.tmp", "out.json.partial"}) EXPECT_FALSE(fs::exists(dir.file(name)));
}

// A transducer that fails mid-run (P_AO,g 10 mmHg off from t = 6 s) latches
// sensor_implausible: the summary and the console name its channel and count
// each channel's rejected samples (issue 12: the channel was named nowhere).
TEST(HmclSimCli, ImplausibleSensorIsNamedWithEachChannelsRejections) {
  const std::string args = "--scenario pv --duration 8 --set summary_beats=2";
  ScratchDir dir;
  const Result r = run(args + R"( --set 'events=[{"t_s": 6, "set": "sensors.bias_mmhg[3]", "value": 10}]')" +
                       " --summary " + dir.file("s.json"));
  EXPECT_EQ(r.exit_code, 5) << r.output;
  const auto s = read_json(dir.file("s.json"));
  // sensor_implausible; the liquid balance sees the 10 mmHg too (the AO head moved 680 ml)
  EXPECT_EQ(s["fault_code"], 8 | 128);
  EXPECT_EQ(s["implausible_channels"], nlohmann::json::array({"p_ao_gas"}));
  const auto& rejected = s["rejected_samples_per_channel"];
  ASSERT_EQ(rejected.size(), 7u) << rejected;
  EXPECT_GT(rejected[3].get<int>(), 50) << "more than safety.max_rejected_steps in a row: " << rejected;
  for (int ch : {0, 1, 2, 4, 5, 6}) EXPECT_LT(rejected[ch].get<int>(), rejected[3].get<int>()) << rejected;
  EXPECT_NE(r.output.find("s: sensor_implausible on p_ao_gas, liquid_imbalance — the valves went to the safe state"),
            std::string::npos)
      << r.output;
  EXPECT_NE(line_from(r.output, "samples the innovation gate rejected: ").find("p_ao_gas " + rejected[3].dump()),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("the run at 60 bpm (sensor_implausible on p_ao_gas, liquid_imbalance)"), std::string::npos)
      << r.output;

  // Without a fault: the counts, and no channel; the open loop has no supervisor to count.
  const auto [good, good_summary] = run_with_summary(args + " --quiet");
  ASSERT_EQ(good.exit_code, 0) << good.output;
  EXPECT_EQ(good_summary["rejected_samples_per_channel"].size(), 7u);
  EXPECT_EQ(good_summary["implausible_channels"], nlohmann::json::array());
  const auto [open, open_summary] = run_with_summary("--scenario pv" + kFast);
  ASSERT_EQ(open.exit_code, 0) << open.output;
  EXPECT_TRUE(open_summary["rejected_samples_per_channel"].is_null());
  EXPECT_EQ(open_summary["implausible_channels"], nlohmann::json::array());
}

// A stop event ends the beats on purpose: the run is good, and the console
// says that its summary covers fewer beats than asked for.
TEST(HmclSimCli, SummaryCutShortByAStopIsReported) {
  const Result r = run(R"(--scenario pv --quiet --duration 8 --set 'events=[{"t_s":4,"command":"stop"}]')");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("covers 3 complete beats, fewer than summary_beats = 5"), std::string::npos) << r.output;
}

TEST(HmclSimCli, UnwritableStandardOutputIsAnError) {
  const Result r = hmcl::test::run_tool_with_full_stdout("hmcl-sim", "--scenario pv --set drive=open_loop "
                                                                     "--set summary_beats=2 --duration 3");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("standard output"), std::string::npos) << r.output;
}

}  // namespace
