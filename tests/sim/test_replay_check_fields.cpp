// hmcl-replay --check against one planted difference in each field it
// compares, for every valve: a ValveCommand of a short float-core log is
// decoded with the core's codec, one field changed, re-encoded with a valid
// CRC, and the tool must exit 1 naming that field, that valve, the period
// and the SensorSample it answers — and nothing else. The fields are those
// replay.cpp compares: the frame's sequence, dac_codes[v], the bits of
// conductance[v], status (but the lockstep and overrun bits, which are the
// target's to set) and fault_code. step_cycles is the target's timing, not
// compared: changing it must not be a difference.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace {

namespace fs = std::filesystem;
namespace telemetry = hmcl::telemetry;

// The ValveCommand changed: that of period 100 (of 1050).
constexpr int kPeriod = 100;

struct Frame {
  std::size_t offset;
  std::vector<std::uint8_t> wire;  // delimiter included
  telemetry::DecodeResult decoded;
};

// The log cut at each 0x00 delimiter, each frame decoded by the core's codec.
std::vector<Frame> split_frames(const std::vector<std::uint8_t>& log) {
  std::vector<Frame> frames;
  std::size_t start = 0;
  for (std::size_t i = 0; i < log.size(); ++i) {
    if (log[i] != telemetry::kFrameDelimiter) continue;
    Frame f{start, {log.begin() + std::ptrdiff_t(start), log.begin() + std::ptrdiff_t(i) + 1}, {}};
    f.decoded = telemetry::decode(f.wire);
    frames.push_back(std::move(f));
    start = i + 1;
  }
  return frames;
}

std::string hex(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%X", v);
  return text;
}

using Edit = std::function<void(telemetry::ValveCommand&, std::uint32_t& sequence)>;

// One planted difference: what to change, and how --check must name it
// (`logged` is the frame as recorded, which the replay reproduces).
struct Plant {
  std::string name;
  Edit edit;
  std::function<std::string(const telemetry::ValveCommand& logged, std::uint32_t sequence)> named_as;
};

// gtest names a failing case by its plant, not its bytes.
void PrintTo(const Plant& plant, std::ostream* os) { *os << plant.name; }

std::vector<Plant> plants() {
  std::vector<Plant> list;
  for (int v = 0; v < hmcl::layout::kGasValveCount; ++v) {
    std::string valve = "g";  // (not "g" + to_string: GCC 12's -Wrestrict misfires on it)
    valve += std::to_string(v + 1);
    list.push_back({"dac_code_" + valve,
                    [v](telemetry::ValveCommand& c, std::uint32_t&) { c.dac_codes[v] ^= 1u; },
                    [v, valve](const telemetry::ValveCommand& c, std::uint32_t) {
                      return " " + valve + " code " + std::to_string(c.dac_codes[v] ^ 1u) + " (replayed " +
                             std::to_string(c.dac_codes[v]) + ");";
                    }});
    list.push_back({"conductance_" + valve,
                    [v](telemetry::ValveCommand& c, std::uint32_t&) {
                      c.conductance[v] = std::bit_cast<float>(std::bit_cast<std::uint32_t>(c.conductance[v]) ^ 1u);
                    },
                    [v, valve](const telemetry::ValveCommand& c, std::uint32_t) {
                      const auto bits = std::bit_cast<std::uint32_t>(c.conductance[v]);
                      return " " + valve + " conductance bits " + hex(bits ^ 1u) + " (replayed " + hex(bits) + ");";
                    }});
  }
  constexpr std::uint16_t kStatusBit = telemetry::status_bits::kSafeState;
  list.push_back({"status", [](telemetry::ValveCommand& c, std::uint32_t&) { c.status ^= kStatusBit; },
                  [](const telemetry::ValveCommand& c, std::uint32_t) {
                    return " status " + hex(c.status ^ kStatusBit) + " (replayed " + hex(c.status) + ");";
                  }});
  list.push_back({"fault_code", [](telemetry::ValveCommand& c, std::uint32_t&) { c.fault_code ^= 1u; },
                  [](const telemetry::ValveCommand& c, std::uint32_t) {
                    return " fault_code " + hex(c.fault_code ^ 1u) + " (replayed " + hex(c.fault_code) + ");";
                  }});
  list.push_back({"sequence", [](telemetry::ValveCommand&, std::uint32_t& s) { s += 1; },
                  [](const telemetry::ValveCommand&, std::uint32_t s) { return " sequence " + std::to_string(s + 1) + ";"; }});
  return list;
}

class ReplayCheckFields : public ::testing::TestWithParam<Plant> {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("hmcl-replay-fields-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    // 1.05 s: the run's summary needs one whole beat at 60 bpm (summary_beats >= 1).
    const auto made = hmcl::test::run_tool("hmcl-sim", "--scenario pv --duration 1.05 --set summary_beats=1 "
                                                       "--set core_scalar=float --log " + file("float.log") + " --quiet");
    ASSERT_EQ(made.exit_code, 0) << made.output;
    std::ifstream in(file("float.log"), std::ios::binary);
    log_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string file(const std::string& name) { return (dir_ / name).string(); }

  // The log with the ValveCommand of period kPeriod edited; `answered` is
  // the SensorSample it answers, `logged` the command as recorded.
  struct Planted {
    std::string path;
    const Frame* answered = nullptr;
    telemetry::ValveCommand logged{};
    std::uint32_t sequence = 0;
  };
  Planted plant(const std::string& name, const Edit& edit) {
    frames_ = split_frames(log_);
    Planted p;
    int commands = 0;
    for (Frame& f : frames_) {
      EXPECT_TRUE(f.decoded.ok()) << "frame at byte " << f.offset;
      if (f.decoded.message.get_if<telemetry::SensorSample>()) p.answered = &f;
      auto* command = f.decoded.message.get_if<telemetry::ValveCommand>();
      if (!command || commands++ != kPeriod) continue;
      p.logged = *command;
      p.sequence = f.decoded.message.sequence;
      telemetry::ValveCommand changed = *command;
      std::uint32_t sequence = p.sequence;
      edit(changed, sequence);
      std::array<std::uint8_t, telemetry::kMaxFrameSize> wire{};
      const auto encoded = telemetry::encode(changed, sequence, wire);
      EXPECT_TRUE(encoded.ok());
      f.wire.assign(wire.begin(), wire.begin() + std::ptrdiff_t(encoded.size));
      break;
    }
    EXPECT_GT(commands, kPeriod) << "the log has too few periods";
    p.path = file(name + ".log");
    std::ofstream out(p.path, std::ios::binary);
    for (const Frame& f : frames_) out.write(reinterpret_cast<const char*>(f.wire.data()), std::streamsize(f.wire.size()));
    return p;
  }

  static inline fs::path dir_;
  static inline std::vector<std::uint8_t> log_;
  std::vector<Frame> frames_;
};

// Positive control: the log as recorded replays bit for bit, so any
// difference below is the one planted.
TEST_F(ReplayCheckFields, UnchangedLogPassesTheCheck) {
  const auto r = hmcl::test::run_tool("hmcl-replay", file("float.log") + " --check");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST_F(ReplayCheckFields, ChangedStepCyclesAreNotADifference) {
  const Planted p = plant("step-cycles", [](telemetry::ValveCommand& c, std::uint32_t&) { c.step_cycles += 12345; });
  const auto r = hmcl::test::run_tool("hmcl-replay", p.path + " --check");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST_P(ReplayCheckFields, NamesThePlantedFieldItsValveAndThePeriodAndNothingElse) {
  const Plant& planted = GetParam();
  const Planted p = plant(planted.name, planted.edit);
  ASSERT_NE(p.answered, nullptr);
  const auto r = hmcl::test::run_tool("hmcl-replay", p.path + " --check");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const std::string where = "period " + std::to_string(kPeriod) + " (SensorSample sequence " +
                            std::to_string(p.answered->decoded.message.sequence) + " at byte " +
                            std::to_string(p.answered->offset) + ") differs from the core's replay:";
  const auto at = r.output.find(where);
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string named = planted.named_as(p.logged, p.sequence);
  const std::string listed = r.output.substr(at + where.size());
  EXPECT_EQ(listed.substr(0, named.size()), named) << r.output;
  // Nothing listed after it: the text goes on with the host log's note or ends.
  const std::string after = listed.substr(std::min(named.size(), listed.size()));
  EXPECT_TRUE(after.empty() || after.rfind(" (", 0) == 0 || after[0] == '\n') << "also listed:" << after;
}

INSTANTIATE_TEST_SUITE_P(EveryComparedField, ReplayCheckFields, ::testing::ValuesIn(plants()),
                         [](const ::testing::TestParamInfo<Plant>& info) { return info.param.name; });

}  // namespace
