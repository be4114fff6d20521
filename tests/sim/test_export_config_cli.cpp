// hmcl-export-config as a user runs it: bad input is exit 2 with a message
// that names the key, option or file, and nothing is written; what it does
// write is a header that is C++ line for line, whatever text the scenario
// or the command line puts into its comments.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using Result = hmcl::test::CommandResult;

Result run(const std::string& args) { return hmcl::test::run_tool("hmcl-export-config", args); }

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class ExportConfig : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hmcl-export-config-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

// What the scenario reader refuses reaches the user as its ConfigError:
// naming the key or the file, never a JSON library's bare message.
TEST_F(ExportConfig, BadScenarioValueNamesTheKeyOrFile) {
  const struct {
    std::string args, says;
  } cases[] = {
      {"--scenario pv --set heart_rate_bpm=1e400", "'heart_rate_bpm'"},
      {"--scenario pv --set 'sweep.heart_rates_bpm=[\"a\"]'", "sweep.heart_rates_bpm"},
      {"--scenario pv --set heart_rate_bpm=300", "key 'heart_rate_bpm' = 300 is out of range"},
      {dir_.string(), dir_.string()},  // a folder as the scenario file
  };
  for (const auto& c : cases) {
    const Result r = run(c.args + " --output " + file("out.hpp"));
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_TRUE(contains(r.output, c.says)) << c.args << ": " << r.output;
    EXPECT_FALSE(contains(r.output, "json.exception")) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(file("out.hpp")) || fs::exists(file("out.hpp.tmp"))) << c.args;
  }
}

// A board runs the closed-loop controller only.
TEST_F(ExportConfig, OpenLoopDriveIsRefused) {
  const Result r = run("--scenario pv --set drive=open_loop --output " + file("out.hpp"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "key 'drive' is open_loop")) << r.output;
  EXPECT_FALSE(fs::exists(file("out.hpp")));
}

TEST(ExportConfigCommandLine, NameThatIsNotACppNameIsRefused) {
  for (const std::string args : {"--name int", "--name 1abc", "--name a-b", "--name ''", "--namespace class",
                                 "--namespace 1abc", "--namespace a-b", "--namespace ::x", "--namespace a::",
                                 "--namespace a::::b", "--namespace a::int", "--namespace and"}) {
    const Result r = run("--scenario pv " + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_TRUE(contains(r.output, "is not a C++")) << args << ": " << r.output;
    EXPECT_FALSE(contains(r.output, "#pragma once")) << args << ": no header written";
  }
  const Result valid = run("--scenario pv --namespace a::b_2::_c --name kBlob_1");
  EXPECT_EQ(valid.exit_code, 0) << valid.output;
  EXPECT_TRUE(contains(valid.output, "namespace a::b_2::_c {")) << valid.output;
  EXPECT_TRUE(contains(valid.output, "std::array<std::uint8_t, 774> kBlob_1{{")) << valid.output;
}

// A newline in a name or description ends the line comment it is printed in;
// what follows must not become code ("#error injected").
TEST(ExportConfigCommandLine, TextInCommentsCannotEscapeThem) {
  const Result r = run("--scenario pv --set \"$(printf 'name=x\\n#error injected')\" "
                       "--set \"$(printf 'description=*/\\r\\n#error also')\"");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  bool in_preamble = true;
  for (std::string line; std::getline(lines, line);) {
    if (line == "#pragma once") in_preamble = false;
    if (in_preamble) {
      EXPECT_EQ(line.rfind("//", 0), 0u) << "not a comment: " << line;
    }
    EXPECT_FALSE(contains(line, "\r")) << line;
    EXPECT_NE(line.rfind("#error", 0), 0u) << line;
  }
  EXPECT_TRUE(contains(r.output, "scenario \"x?#error injected\"")) << r.output;
}

// An output path that can only fail, or that is the scenario file itself,
// is a usage error before anything is written (as in hmcl-sim).
TEST_F(ExportConfig, OutputThatCannotBeWrittenIsRefusedFirst) {
  const std::string scenario = file("mine.json");
  std::ofstream(scenario) << "{\"heart_rate_bpm\": 70}\n";
  ASSERT_FALSE(fs::exists(".tmp"));
  const struct {
    std::string args, says;
  } cases[] = {
      {"--scenario pv --output " + dir_.string(), "--output '" + dir_.string() + "' is a folder"},
      {"--scenario pv --output ''", "--output '': the path is empty"},
      {"--scenario pv --output /nonexistent/x.hpp", "folder '/nonexistent' does not exist"},
      {scenario + " --output " + scenario, "--output '" + scenario + "' and the scenario file '" + scenario +
                                               "' are one file"},
      {"--scenario pv --output --name", "--output needs a value, got the option '--name'"},
      {"--scenario pv --name a --name b", "--name is given twice"},
      {"--scenario pv --scenario as", "--scenario is given twice"},
  };
  for (const auto& c : cases) {
    const Result r = run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_TRUE(contains(r.output, c.says)) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir_.string() + ".tmp")) << c.args;
    EXPECT_FALSE(fs::exists(".tmp")) << c.args;
  }
  EXPECT_EQ(read_text(scenario), "{\"heart_rate_bpm\": 70}\n");
  EXPECT_FALSE(fs::exists("--name"));

  // --set may be repeated, and a scenario file exports.
  const Result ok = run(scenario + " --set heart_rate_bpm=75 --set v_ref_min_ml=55 --output " + file("out.hpp"));
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_TRUE(contains(read_text(file("out.hpp")), "75 bpm")) << read_text(file("out.hpp"));
  EXPECT_FALSE(fs::exists(file("out.hpp.tmp")));
}

TEST(ExportConfigCommandLine, HeaderThatCannotBeWrittenIsAnError) {
  const Result full = hmcl::test::run_tool_with_full_stdout("hmcl-export-config", "--scenario pv");
  EXPECT_EQ(full.exit_code, 4) << full.output;
  EXPECT_TRUE(contains(full.output, "cannot write the header to standard output")) << full.output;
  const Result device = run("--scenario pv --output /dev/full");
  EXPECT_EQ(device.exit_code, 4) << device.output;
  EXPECT_TRUE(contains(device.output, "cannot write '/dev/full'")) << device.output;
}

}  // namespace
