// hmcl-replay: a link log replays through the float core bit for bit, and
// every way a log can be damaged (a flipped bit with a valid CRC, a corrupted
// byte, a lost reply, a cut-off end, a missing start, a damaged
// configuration, garbage, the wrong core) is found, named by its byte offset
// or period, classified the same with or without --check, and never crashes
// or hangs the tool or leaves an output named as if complete.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "csv_table.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/sim/drive/link_log.hpp"
#include "hmcl/sim/replay/replay.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace {

namespace fs = std::filesystem;
using hmcl::sim::ReplayError;
using hmcl::sim::ReplayOptions;
using hmcl::sim::replay_log;

using Result = hmcl::test::CommandResult;
using hmcl::test::column;
using hmcl::test::read_csv;

Result run(const std::string& program, const std::string& args) { return hmcl::test::run_tool(program, args); }

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Which of an output's names (PATH, PATH.tmp, PATH.partial) exist.
std::string outputs_left(const std::string& path) {
  std::string left;
  for (const auto& name : {path, path + ".tmp", path + ".partial"}) {
    if (fs::exists(name)) left += name + " ";
  }
  return left;
}

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
}

constexpr int kPeriods = 3000;  // 3 s at 1 kHz

// One closed-loop pv run with the float core, its link log and its CSV; the
// damaged logs are made from it.
class Replay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("hmcl-replay-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const Result made = run("hmcl-sim", "--scenario pv --duration 3 --set summary_beats=2 --set core_scalar=float --log " +
                                            file("float.log") + " --csv " + file("float.csv") + " --quiet");
    ASSERT_EQ(made.exit_code, 0) << made.output;
    const Result double_core = run("hmcl-sim", "--scenario pv --duration 3 --set summary_beats=2 --log " +
                                                   file("double.log") + " --quiet");
    ASSERT_EQ(double_core.exit_code, 0) << double_core.output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string file(const std::string& name) { return (dir_ / name).string(); }

  // The log's frames, and a copy of it with frame `index` (counted among
  // ValveCommands, or among all frames) replaced by `replacement`.
  static std::vector<hmcl::sim::LoggedFrame> frames() { return hmcl::sim::read_link_log(file("float.log")); }

  static std::string write_frames(const std::string& name, const std::vector<hmcl::sim::LoggedFrame>& list) {
    std::vector<std::uint8_t> bytes;
    for (const auto& f : list) bytes.insert(bytes.end(), f.wire.begin(), f.wire.end());
    write_bytes(file(name), bytes);
    return file(name);
  }

  // The index (among all frames) of the n-th frame of a type.
  static std::size_t nth(const std::vector<hmcl::sim::LoggedFrame>& list, hmcl::telemetry::MessageType type,
                         int n) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (list[i].decoded.ok() && list[i].decoded.message.type == type && n-- == 0) return i;
    }
    ADD_FAILURE() << "no such frame";
    return 0;
  }

  static inline fs::path dir_;
};

// Positive control: a log the host's float core wrote replays through the
// same core without a difference. It is not the host ≡ target check; that is
// the qemu test qemu_lockstep_pv_60s_bit_exact, on a log the firmware wrote.
TEST_F(Replay, PositiveControlFloatHostLogReplaysThroughTheSameCore) {
  const auto report = replay_log(file("float.log"), {.check = true, .csv_path = file("replay.csv")});
  EXPECT_TRUE(report.ok());
  EXPECT_EQ(report.periods, std::uint64_t(kPeriods));
  EXPECT_EQ(report.compared, std::uint64_t(kPeriods));
  EXPECT_EQ(report.mismatches, 0u);
  EXPECT_EQ(report.bad_frames, 0u);
  EXPECT_EQ(report.config_uploads, 1u);
  EXPECT_EQ(report.board, "host-simulation");
  EXPECT_EQ(report.bytes, fs::file_size(file("float.log")));
  EXPECT_EQ(report.frames, frames().size());
}

// A host log says lockstep, as the firmware's Application sends it; a host
// log written before the host ran the application does not. Both replay: the
// first ValveCommand says which the log is.
TEST_F(Replay, HostLogsWithAndWithoutTheLockstepBitReplay) {
  auto list = frames();
  const std::size_t first = nth(list, hmcl::telemetry::MessageType::valve_command, 0);
  EXPECT_NE(list[first].decoded.message.get_if<hmcl::telemetry::ValveCommand>()->status &
                hmcl::telemetry::status_bits::kLockstep,
            0u);
  for (auto& frame : list) {
    auto* command = frame.decoded.message.get_if<hmcl::telemetry::ValveCommand>();
    if (!frame.decoded.ok() || !command) continue;
    command->status = static_cast<std::uint16_t>(command->status & ~hmcl::telemetry::status_bits::kLockstep);
    std::array<std::uint8_t, hmcl::telemetry::kMaxFrameSize> wire{};
    const auto encoded = hmcl::telemetry::encode(*command, frame.decoded.message.sequence, wire);
    frame.wire.assign(wire.begin(), wire.begin() + std::ptrdiff_t(encoded.size));
  }
  const auto report = replay_log(write_frames("without-lockstep-bit.log", list), {.check = true, .csv_path = std::nullopt});
  EXPECT_TRUE(report.ok());
  EXPECT_EQ(report.compared, std::uint64_t(kPeriods));
  EXPECT_EQ(report.mismatches, 0u);
}

// Half a unit in the last digit of a number as printed ("12.674", "1.2e-05").
double half_last_digit(const std::string& printed) {
  const auto e = printed.find_first_of("eE");
  const std::string mantissa = printed.substr(0, e);
  const int exponent = e == std::string::npos ? 0 : std::stoi(printed.substr(e + 1));
  const auto point = mantissa.find('.');
  const auto decimals = point == std::string::npos ? 0 : mantissa.size() - point - 1;
  return 0.5 * std::pow(10.0, double(exponent) - double(decimals));
}

// The replay's estimates are the ones the run itself wrote (to the digits
// hmcl-sim prints), row for row.
TEST_F(Replay, CsvReproducesTheRunsEstimates) {
  replay_log(file("float.log"), {.check = true, .csv_path = file("estimates.csv")});
  const auto replayed = read_csv(file("estimates.csv"));
  const auto original = read_csv(file("float.csv"));
  ASSERT_EQ(replayed.size(), std::size_t(kPeriods + 1));
  ASSERT_EQ(original.size(), replayed.size());
  for (const std::string name : {"v_lv_estimate_ml", "p_lv_estimate_mmhg", "p_ao_estimate_mmhg", "p_la_estimate_mmhg",
                                 "p1_estimate_mmhg"}) {
    const std::size_t a = column(replayed[0], name), b = column(original[0], name);
    for (std::size_t row = 1; row < replayed.size(); ++row) {
      const double got = std::stod(replayed[row][a]), want = std::stod(original[row][b]);
      ASSERT_LE(std::abs(got - want), half_last_digit(original[row][b]) + 1e-12 * std::abs(want))
          << name << " row " << row << ": replayed " << replayed[row][a] << ", run " << original[row][b];
    }
  }
  EXPECT_EQ(replayed[1][column(replayed[0], "matches_log")], "1");
}

TEST_F(Replay, FlippedConductanceBitIsNamedByPeriodSequenceAndOffset) {
  auto list = frames();
  const std::size_t k = nth(list, hmcl::telemetry::MessageType::valve_command, 1234);
  auto command = *list[k].decoded.message.get_if<hmcl::telemetry::ValveCommand>();
  command.conductance[1] = std::bit_cast<float>(std::bit_cast<std::uint32_t>(command.conductance[1]) ^ 1u);
  std::array<std::uint8_t, hmcl::telemetry::kMaxFrameSize> wire{};
  const auto encoded = hmcl::telemetry::encode(command, list[k].decoded.message.sequence, wire);
  list[k].wire.assign(wire.begin(), wire.begin() + std::ptrdiff_t(encoded.size));
  const std::string log = write_frames("flipped.log", list);
  const std::size_t sample_offset = list[k - 1].offset;
  const std::uint32_t sequence = list[k - 1].decoded.message.sequence;
  const std::string expected = "period 1234 (SensorSample sequence " + std::to_string(sequence) + " at byte " +
                               std::to_string(sample_offset) + ") differs from the core's replay: g2 conductance bits";

  try {
    replay_log(log, {.check = true, .csv_path = std::nullopt});
    ADD_FAILURE() << "no difference found";
  } catch (const ReplayError& e) {
    EXPECT_EQ(e.kind(), ReplayError::Kind::difference);
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
  // Without --check the replay goes on: one period differs, all are replayed.
  const auto report = replay_log(log, {});
  EXPECT_EQ(report.mismatches, 1u);
  EXPECT_EQ(report.periods, std::uint64_t(kPeriods));
  EXPECT_NE(report.first_mismatch.find(expected), std::string::npos) << report.first_mismatch;

  const Result cli = run("hmcl-replay", log + " --check");
  EXPECT_EQ(cli.exit_code, 1) << cli.output;
  EXPECT_NE(cli.output.find(expected), std::string::npos) << cli.output;
}

TEST_F(Replay, CorruptedByteIsABadFrameAtItsOffset) {
  auto list = frames();
  const std::size_t k = nth(list, hmcl::telemetry::MessageType::valve_command, 500);
  std::uint8_t& victim = list[k].wire[10];
  victim = victim == 0x40 ? 0x41 : static_cast<std::uint8_t>(victim ^ 0x40);  // never 0x00: the frame stays one frame
  const std::string log = write_frames("corrupted.log", list);
  const std::string expected = "frame at byte " + std::to_string(list[k].offset) + " does not decode: ";

  const auto report = replay_log(log, {});
  EXPECT_EQ(report.bad_frames, 1u);
  EXPECT_EQ(report.first_bad_frame.rfind(expected, 0), 0u) << report.first_bad_frame;
  // The lost frame was a reply: every other period still replays and matches.
  EXPECT_EQ(report.periods, std::uint64_t(kPeriods));
  EXPECT_EQ(report.compared, std::uint64_t(kPeriods - 1));
  EXPECT_EQ(report.mismatches, 0u);

  const Result lenient = run("hmcl-replay", log);
  EXPECT_EQ(lenient.exit_code, 1) << lenient.output;
  const Result strict = run("hmcl-replay", log + " --check");
  EXPECT_EQ(strict.exit_code, 1) << strict.output;
  EXPECT_NE(strict.output.find(expected), std::string::npos) << strict.output;
}

// A log cut off replays to a CSV cut off: kept as .partial, with --check or
// without, and exit 1 either way.
TEST_F(Replay, TruncatedLogIsNamedAndTheRowsReplayedAreKept) {
  auto bytes = read_bytes(file("float.log"));
  const auto list = frames();
  const std::size_t last_sample = list[nth(list, hmcl::telemetry::MessageType::sensor_sample, 2000)].offset;
  bytes.resize(last_sample + 7);
  write_bytes(file("truncated.log"), bytes);

  const auto report = replay_log(file("truncated.log"), {.check = false, .csv_path = file("truncated.csv")});
  EXPECT_EQ(report.periods, 2000u);
  EXPECT_TRUE(report.truncated);
  EXPECT_NE(report.first_bad_frame.find("truncated"), std::string::npos) << report.first_bad_frame;
  EXPECT_FALSE(fs::exists(file("truncated.csv")));
  EXPECT_EQ(read_csv(file("truncated.csv.partial")).size(), 2001u);

  const std::string says = "ends inside a frame (bytes " + std::to_string(last_sample);
  for (const std::string check : {"", " --check"}) {
    const std::string csv = file(check.empty() ? "truncated-cli.csv" : "truncated-cli-check.csv");
    const Result cli = run("hmcl-replay", file("truncated.log") + check + " --csv " + csv);
    EXPECT_EQ(cli.exit_code, 1) << check << ": " << cli.output;
    EXPECT_TRUE(contains(cli.output, says)) << check << ": " << cli.output;
    EXPECT_TRUE(contains(cli.output, csv + ".partial")) << check << ": " << cli.output;
    EXPECT_EQ(outputs_left(csv), csv + ".partial ") << check;
    const auto rows = read_csv(csv + ".partial");
    ASSERT_EQ(rows.size(), 2001u) << check;
    EXPECT_EQ(rows.back()[0], "1999") << check << ": whole rows, the last one the last period replayed";
  }

  // Without --check the replay reaches the end, so its summary is whole and says the log is cut off.
  const Result summarised = run("hmcl-replay", file("truncated.log") + " --quiet --summary " + file("truncated.json"));
  EXPECT_EQ(summarised.exit_code, 1) << summarised.output;
  std::ifstream in(file("truncated.json"));
  const auto j = nlohmann::json::parse(in);
  EXPECT_TRUE(j.at("truncated").get<bool>());
  EXPECT_EQ(j.at("periods").get<int>(), 2000);
}

// Decoding on a second thread (the default) or on the caller's gives the
// same report and the same errors: an intact log, one with a corrupted
// frame, one cut off, and --check stopping at the corrupted frame.
TEST_F(Replay, OneThreadAndPipelinedReplaysAgree) {
  auto list = frames();
  const std::size_t k = nth(list, hmcl::telemetry::MessageType::valve_command, 700);
  std::uint8_t& victim = list[k].wire[10];
  victim = victim == 0x40 ? 0x41 : static_cast<std::uint8_t>(victim ^ 0x40);
  const std::string corrupted = write_frames("agree-corrupted.log", list);
  auto bytes = read_bytes(file("float.log"));
  bytes.resize(list[nth(list, hmcl::telemetry::MessageType::sensor_sample, 1500)].offset + 5);
  write_bytes(file("agree-truncated.log"), bytes);
  for (const std::string& log : {file("float.log"), corrupted, file("agree-truncated.log")}) {
    auto one = replay_log(log, {.check = false, .csv_path = std::nullopt, .pipelined = false});
    auto two = replay_log(log, {.check = false, .csv_path = std::nullopt, .pipelined = true});
    one.wall_time_s = two.wall_time_s = 0.0;
    EXPECT_EQ(one.to_json(), two.to_json()) << log;
  }
  std::string messages[2];
  for (int pipelined = 0; pipelined < 2; ++pipelined) {
    try {
      replay_log(corrupted, {.check = true, .csv_path = std::nullopt, .pipelined = pipelined == 1});
      ADD_FAILURE() << "--check went past the corrupted frame";
    } catch (const hmcl::sim::ReplayError& e) {
      EXPECT_EQ(e.kind(), hmcl::sim::ReplayError::Kind::bad_frame);
      messages[pipelined] = e.what();
    }
  }
  EXPECT_EQ(messages[0], messages[1]);
}

// A reply lost without trace (the frame gone, not damaged) is a bad frame,
// found and named with --check or without.
TEST_F(Replay, MissingValveCommandIsABadFrameWithOrWithoutCheck) {
  auto list = frames();
  const std::size_t lost = nth(list, hmcl::telemetry::MessageType::valve_command, 700);
  list.erase(list.begin() + std::ptrdiff_t(lost));
  const std::string log = write_frames("lost-reply.log", list);
  std::size_t offset = 0;
  for (std::size_t i = 0; i < lost; ++i) offset += list[i].wire.size();
  const std::string says =
      "frame at byte " + std::to_string(offset) + ": a SensorSample before the ValveCommand of the previous one";

  const auto report = replay_log(log, {});
  EXPECT_EQ(report.bad_frames, 1u);
  EXPECT_EQ(report.first_bad_frame, says);
  EXPECT_EQ(report.compared, std::uint64_t(kPeriods - 1));
  EXPECT_EQ(report.mismatches, 0u);
  EXPECT_FALSE(report.truncated);
  for (const std::string check : {"", " --check"}) {
    const Result cli = run("hmcl-replay", log + check + " --quiet");
    EXPECT_EQ(cli.exit_code, 1) << check << ": " << cli.output;
    EXPECT_TRUE(contains(cli.output, says)) << check << ": " << cli.output;
  }

  // The last SensorSample without its reply: the log was cut between two frames.
  auto cut = frames();
  cut.pop_back();
  const std::string cut_log = write_frames("last-reply-lost.log", cut);
  for (const std::string check : {"", " --check"}) {
    const std::string csv = file(check.empty() ? "last-reply-lost.csv" : "last-reply-lost-check.csv");
    const Result cli = run("hmcl-replay", cut_log + check + " --quiet --csv " + csv);
    EXPECT_EQ(cli.exit_code, 1) << check << ": " << cli.output;
    EXPECT_TRUE(contains(cli.output, "the log ends after the SensorSample at byte " +
                                         std::to_string(cut.back().offset) + ", before its ValveCommand"))
        << check << ": " << cli.output;
    EXPECT_EQ(outputs_left(csv), csv + ".partial ") << check;
    EXPECT_EQ(read_csv(csv + ".partial").size(), std::size_t(kPeriods + 1)) << check;
  }
}

// A log that cannot be replayed exits 2 with --check or without, names why
// (the first bad frame first, as the likely cause) and leaves neither a
// CSV nor a summary: no output of a replay that was not done.
TEST_F(Replay, UnreplayableLogExitsTwoAndWritesNothing) {
  const auto list = frames();
  const std::size_t first_sample = nth(list, hmcl::telemetry::MessageType::sensor_sample, 0);
  const auto all = read_bytes(file("float.log"));

  std::vector<std::uint8_t> garbage(100000);
  std::uint32_t x = 12345;
  for (auto& b : garbage) {
    x = x * 1664525u + 1013904223u;
    b = static_cast<std::uint8_t>(x >> 24);
  }
  write_bytes(file("garbage.log"), garbage);
  write_bytes(file("empty.log"), {});
  write_frames("config-only.log", {list.begin(), list.begin() + std::ptrdiff_t(first_sample)});
  write_frames("headless.log", {list.begin() + std::ptrdiff_t(first_sample), list.end()});

  const std::size_t sixth_chunk = nth(list, hmcl::telemetry::MessageType::config_chunk, 6);
  const std::size_t seventh_chunk = nth(list, hmcl::telemetry::MessageType::config_chunk, 7);
  write_bytes(file("cut-in-config.log"), {all.begin(), all.begin() + std::ptrdiff_t(list[sixth_chunk].offset + 20)});
  auto flipped = list;
  std::uint8_t& victim = flipped[sixth_chunk].wire[20];
  victim = victim == 0x40 ? 0x41 : static_cast<std::uint8_t>(victim ^ 0x40);  // never 0x00: still one frame
  write_frames("config-flipped.log", flipped);

  const struct {
    const char* log;
    std::string says;
  } cases[] = {
      {"empty.log", "the log is empty"},
      {"config-only.log", "no SensorSample frames: nothing was replayed"},
      {"garbage.log", "frame at byte 0 does not decode"},
      {"garbage.log", "no SensorSample frames: nothing was replayed"},
      {"headless.log", "frame at byte 0: a SensorSample before any configuration"},
      {"cut-in-config.log", "the log ends inside a frame (bytes " + std::to_string(list[sixth_chunk].offset)},
      // The damaged chunk is the cause, the next one's offset only its consequence.
      {"config-flipped.log", ": frame at byte " + std::to_string(list[sixth_chunk].offset) + " does not decode: "},
      {"config-flipped.log", "after it the log cannot be replayed: frame at byte " +
                                 std::to_string(list[seventh_chunk].offset) + ": ConfigChunk at offset 315"},
  };
  for (const auto& c : cases) {
    for (const std::string check : {"", " --check"}) {
      const std::string csv = file("unreplayable.csv"), summary = file("unreplayable.json");
      const Result cli = run("hmcl-replay", file(c.log) + check + " --csv " + csv + " --summary " + summary);
      EXPECT_EQ(cli.exit_code, 2) << c.log << check << ": " << cli.output;
      EXPECT_TRUE(contains(cli.output, c.says)) << c.log << check << ": " << cli.output;
      EXPECT_EQ(outputs_left(csv) + outputs_left(summary), "") << c.log << check;
    }
  }
}

// A ConfigChunk whose length byte says more than its 45 data bytes, or more
// than is left of the configuration, is refused as the firmware refuses it
// (rejected_bad_length), never copied: named by its byte offset as the
// cause of the upload that then cannot be replayed (issue 12: lengths 46..60
// read the frame's neighbour unnoticed, 255 past it).
TEST_F(Replay, ConfigChunkLongerThanItsDataIsRefusedAndNamed) {
  const auto list = frames();
  const std::size_t sixth_chunk = nth(list, hmcl::telemetry::MessageType::config_chunk, 6);
  const std::size_t last_chunk = nth(list, hmcl::telemetry::MessageType::config_chunk, 17);
  const struct {
    std::size_t frame;
    std::uint8_t length;
  } cases[] = {{sixth_chunk, 46}, {sixth_chunk, 60}, {sixth_chunk, 255}, {sixth_chunk, 0},
               {last_chunk, hmcl::telemetry::kConfigChunkDataSize}};  // within a chunk, past the configuration's end
  for (const auto& c : cases) {
    auto damaged = list;
    auto chunk = *damaged[c.frame].decoded.message.get_if<hmcl::telemetry::ConfigChunk>();
    chunk.length = c.length;
    std::array<std::uint8_t, hmcl::telemetry::kMaxFrameSize> wire{};
    const auto encoded = hmcl::telemetry::encode(chunk, damaged[c.frame].decoded.message.sequence, wire);
    damaged[c.frame].wire.assign(wire.begin(), wire.begin() + std::ptrdiff_t(encoded.size));
    const std::string log = write_frames("long-chunk.log", damaged);
    const std::string says = "frame at byte " + std::to_string(list[c.frame].offset) + ": ConfigChunk at offset " +
                             std::to_string(chunk.offset) + " says it holds " + std::to_string(c.length) +
                             " bytes of a " + std::to_string(hmcl::config::kBlobSize) + "-byte configuration; a chunk holds 1 to 45";
    for (const std::string check : {"", " --check"}) {
      const std::string csv = file("long-chunk.csv");
      const Result cli = run("hmcl-replay", log + check + " --csv " + csv);
      EXPECT_EQ(cli.exit_code, 2) << int(c.length) << check << ": " << cli.output;
      EXPECT_TRUE(contains(cli.output, says)) << int(c.length) << check << ": " << cli.output;
      EXPECT_TRUE(contains(cli.output, "after it the log cannot be replayed")) << int(c.length) << check;
      EXPECT_EQ(outputs_left(csv), "") << int(c.length) << check;
    }
  }
}

TEST_F(Replay, DoubleCoreLogDiffersAndSaysWhy) {
  const Result cli = run("hmcl-replay", file("double.log") + " --check");
  EXPECT_EQ(cli.exit_code, 1) << cli.output;
  // The double core's conductances part from the float core's within the first periods.
  EXPECT_NE(cli.output.find(") differs from the core's replay: "), std::string::npos) << cli.output;
  EXPECT_TRUE(cli.output.find("period 0 ") != std::string::npos || cli.output.find("period 1 ") != std::string::npos)
      << cli.output;
  EXPECT_NE(cli.output.find("--set core_scalar=float"), std::string::npos) << cli.output;
}

TEST_F(Replay, SummaryIsWrittenAsJson) {
  const Result cli = run("hmcl-replay", file("float.log") + " --summary " + file("summary.json") + " --quiet");
  EXPECT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_TRUE(cli.output.empty()) << cli.output;
  std::ifstream in(file("summary.json"));
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("periods").get<int>(), kPeriods);
  EXPECT_EQ(j.at("mismatches").get<int>(), 0);
  EXPECT_EQ(j.at("board").get<std::string>(), "host-simulation");
}

// No output may be the log or another output, under any name: refused
// before anything is written, and the log is left as it was.
TEST_F(Replay, OutputThatIsTheLogOrAnotherOutputIsRefused) {
  const std::string log = file("mine.log");
  fs::copy_file(file("float.log"), log, fs::copy_options::overwrite_existing);
  fs::create_symlink(log, file("mine-link.log"));
  const auto before = read_bytes(log);
  const struct {
    std::string args, says;
  } cases[] = {
      {" --csv " + log, "--csv '" + log + "' and the log '" + log + "' are one file"},
      {" --summary " + log, "--summary '" + log + "' and the log '" + log + "' are one file"},
      {" --summary " + file("mine-link.log"), "are one file"},
      {" --summary " + dir_.string() + "/../" + dir_.filename().string() + "/mine.log", "are one file"},
      {" --csv " + file("out") + " --summary " + file("out"), "--summary '" + file("out") + "' and --csv"},
      {" --csv " + file("out") + " --summary " + file("out.partial"), "(as '" + file("out.partial") + "')"},
  };
  for (const auto& c : cases) {
    const Result cli = run("hmcl-replay", log + c.args);
    EXPECT_EQ(cli.exit_code, 2) << c.args << ": " << cli.output;
    EXPECT_TRUE(contains(cli.output, c.says)) << c.args << ": " << cli.output;
    EXPECT_EQ(read_bytes(log), before) << c.args;
    EXPECT_EQ(outputs_left(file("out")), "") << c.args;
  }
}

// An output that can only fail (a folder, no name) is refused before the run,
// not found at its end with a .tmp left behind.
TEST_F(Replay, OutputThatCannotBeAFileIsRefusedBeforeTheRun) {
  const std::string folder = file("a-folder");
  fs::create_directories(folder);
  ASSERT_FALSE(fs::exists(".tmp"));
  const struct {
    std::string args, says;
  } cases[] = {
      {" --csv " + folder, "--csv '" + folder + "' is a folder"},
      {" --summary " + folder + "/", "--summary '" + folder + "/' is a folder"},
      {" --csv ''", "--csv '': the path is empty"},
      {" --summary ''", "--summary '': the path is empty"},
  };
  for (const auto& c : cases) {
    const Result cli = run("hmcl-replay", file("float.log") + c.args);
    EXPECT_EQ(cli.exit_code, 2) << c.args << ": " << cli.output;
    EXPECT_TRUE(contains(cli.output, c.says)) << c.args << ": " << cli.output;
    EXPECT_FALSE(fs::exists(folder + ".tmp") || fs::exists(folder + ".partial")) << c.args;
    EXPECT_FALSE(fs::exists(".tmp")) << c.args;
  }
}

TEST_F(Replay, ReportThatCannotBeWrittenIsAnError) {
  const Result full = hmcl::test::run_tool_with_full_stdout("hmcl-replay", file("float.log"));
  EXPECT_EQ(full.exit_code, 4) << full.output;
  EXPECT_TRUE(contains(full.output, "cannot write the report to standard output")) << full.output;
  // --quiet prints nothing, so there is nothing to lose.
  EXPECT_EQ(hmcl::test::run_tool_with_full_stdout("hmcl-replay", file("float.log") + " --quiet").exit_code, 0);
}

TEST(ReplayCommandLine, BadUsageExitsWithTwoAndSaysWhat) {
  const struct {
    const char* args;
    const char* says;
  } cases[] = {
      {"x.log --fast", "unknown option '--fast'"},
      {"", "no log given"},
      {"a.log b.log", "more than one log given ('a.log', 'b.log')"},
      {"x.log --csv", "--csv needs a value"},
      {"/nonexistent/run.log", "cannot open log '/nonexistent/run.log'"},
      {"x.log --csv /nonexistent/out.csv", "folder '/nonexistent' does not exist"},
      {"x.log --csv --quiet", "--csv needs a value, got the option '--quiet'"},
      {"x.log --summary -s.json", "--summary needs a value, got the option '-s.json'"},
      {"x.log --csv a.csv --csv b.csv", "--csv is given twice"},
      {"x.log --check --check", "--check is given twice"},
  };
  for (const auto& c : cases) {
    const Result r = run("hmcl-replay", c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << c.args << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists("--quiet")) << "an option taken as a file name";
  const Result help = run("hmcl-replay", "--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("usage: hmcl-replay LOG"), std::string::npos);
}

}  // namespace
