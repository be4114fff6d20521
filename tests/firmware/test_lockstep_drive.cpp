// The lockstep host side (sim_host: LockstepDrive, the link log, --target
// parsing) against the firmware's own Application in lockstep mode, on the
// host fakes, behind an in-process link: the same protocol exchange as with
// QEMU (tests/qemu), but fast and open to fault injection. Each failure a
// link can have (garbage, a CRC error, a truncated frame, a wrong sequence,
// silence, the target going away, a refused configuration) must end as a
// LinkError that names it, never as a hang.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "config_test_support.hpp"
#include "firmware/boot_configuration.hpp"
#include "firmware/core_controller.hpp"
#include "firmware_test_support.hpp"
#include "hmcl/boards/qemu_mps2_an500/board.hpp"
#include "hmcl/boards/stm32f746g_disco/default_config_blob.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/sim/drive/link_log.hpp"
#include "hmcl/sim/drive/lockstep_drive.hpp"
#include "hmcl/sim/drive/target_link.hpp"
#include "hmcl/sim/run/run.hpp"

namespace hmcl::firmware::testing {
namespace {

namespace qemu_board = boards::qemu_mps2_an500;
namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;
using std::chrono::milliseconds;

ApplicationConfig lockstep_config(config::BoardConstraints constraints = qemu_board::kConfigConstraints) {
  ApplicationConfig c = rig_config(qemu_board::kTelemetryDivider);
  c.board_id = qemu_board::kBoardId;
  c.board_constraints = constraints;
  c.lockstep = true;
  return c;
}

// The firmware Application (lockstep, CoreController<float>, booted on the
// default blob as firmware/mps2/main.cpp does) as the far end of a ByteLink.
// `tamper` may rewrite what the target sends; `silent_after` stops it
// answering after that many valve frames; `closed` makes the link report EOF.
class InProcessTarget final : public sim::ByteLink {
 public:
  using App = Fakes<CoreController<float>>::App;

  explicit InProcessTarget(config::BoardConstraints constraints = qemu_board::kConfigConstraints)
      : app_(fakes_.hardware(), control::ControlConfig<float>{}, lockstep_config(constraints)) {
    (void)load_boot_configuration(app_, {}, {}, boards::stm32f746g_disco::kDefaultConfigBlob, constraints);
    app_.begin();
  }

  void write(std::span<const std::uint8_t> bytes) override {
    if (closed) throw sim::LinkError("writing to the target failed: link closed");
    const Bytes sent = host_tamper ? host_tamper(Bytes(bytes.begin(), bytes.end())) : Bytes(bytes.begin(), bytes.end());
    fakes_.link.inject(sent);
  }

  std::size_t read(std::span<std::uint8_t> buffer, milliseconds wait) override {
    longest_wait = std::max(longest_wait, wait);
    ++reads;
    if (output_.empty()) pump();
    if (output_.empty()) {
      if (closed) throw sim::LinkError("the target closed the link");
      return 0;  // silent: the drive's deadline decides
    }
    std::size_t n = 0;
    while (n < buffer.size() && !output_.empty()) {
      buffer[n++] = output_.front();
      output_.pop_front();
    }
    return n;
  }

  std::string describe() const override { return "in-process Application"; }

  const App& app() const { return app_; }
  std::function<Bytes(Bytes)> tamper;       // on each batch the target sends
  std::function<Bytes(Bytes)> host_tamper;  // on each write of the host
  long silent_after = -1;
  bool closed = false;
  milliseconds longest_wait{0};  // the longest wait the drive asked a read for
  long reads = 0;

 private:
  void pump() {
    if (silent_after >= 0 && static_cast<long>(app_.counters().samples_received) >= silent_after) {
      fakes_.link.clear_sent();
      return;
    }
    (void)app_.poll();
    for (const auto& batch : fakes_.link.sent_frames()) {
      const Bytes out = tamper ? tamper(batch) : batch;
      output_.insert(output_.end(), out.begin(), out.end());
    }
    fakes_.link.clear_sent();
  }

  Fakes<CoreController<float>> fakes_;
  App app_;
  std::deque<std::uint8_t> output_;
};

sim::LockstepTimeouts short_timeouts() { return {milliseconds(200), milliseconds(200)}; }

// Runs `periods` of the pv scenario's sensor frames through a LockstepDrive,
// from period `first`.
void drive_periods_from(sim::LockstepDrive& drive, long first, long periods) {
  for (long k = first; k < first + periods; ++k) {
    sim::AdcSample sample;
    sample.counts = {2184, 177, 259, 1092, 1133, 68, 123};
    sample.valid_mask = 0x7F;
    (void)drive.step(k, sample);
  }
}
void drive_periods(sim::LockstepDrive& drive, long periods) { drive_periods_from(drive, 0, periods); }

std::string link_error_of(const std::function<void()>& run) {
  try {
    run();
  } catch (const sim::LinkError& e) {
    return e.what();
  }
  return "(no LinkError)";
}

// Rewrites the ValveCommands in a batch with `edit` (CRC recomputed).
Bytes edit_valve_commands(const Bytes& batch, const std::function<void(telemetry::Message&)>& edit) {
  Bytes out;
  for (const auto& message : decode_all({batch})) {
    telemetry::Message copy = message;
    if (copy.type == telemetry::MessageType::valve_command) edit(copy);
    std::array<std::uint8_t, telemetry::kMaxFrameSize> wire{};
    const auto encoded = telemetry::encode(copy, wire);
    out.insert(out.end(), wire.begin(), wire.begin() + static_cast<std::ptrdiff_t>(encoded.size));
  }
  return out;
}

bool is_valve_batch(const Bytes& batch) {
  const auto messages = decode_all({batch});
  return !messages.empty() && messages.back().type == telemetry::MessageType::valve_command;
}

TEST(LockstepDrive, PvOnTheFirmwareApplicationGivesTheHostFloatRunBitForBit) {
  const sim::Scenario scenario = load_named_scenario("pv", {"duration_s=7"});
  auto target = std::make_unique<InProcessTarget>();
  const InProcessTarget& far_end = *target;
  sim::LockstepDrive drive(scenario, std::move(target), nullptr, short_timeouts());
  EXPECT_EQ(drive.target_report()->hello.board_id, telemetry::BoardId::qemu_mps2_an500);
  const sim::RunSummary lockstep = sim::run_scenario(scenario, {std::nullopt, true}, drive);
  const sim::RunSummary host = sim::run_scenario(load_named_scenario("pv", {"duration_s=7", "core_scalar=float"}),
                                                 {std::nullopt, true});
  EXPECT_EQ(drive.target_report()->periods, 7000);
  EXPECT_EQ(drive.target_report()->mirror_mismatches, 0) << drive.target_report()->first_mismatch_detail;
  EXPECT_EQ(far_end.app().counters().samples_received, 7000u);
  EXPECT_EQ(far_end.app().counters().configs_applied, 1u);
  EXPECT_TRUE(far_end.app().running());
  // The plant moved exactly as it does under the host's own float core.
  EXPECT_EQ(lockstep.p_lv_max_mmhg, host.p_lv_max_mmhg);
  EXPECT_EQ(lockstep.p_ao_min_mmhg, host.p_ao_min_mmhg);
  EXPECT_EQ(lockstep.v_lv_min_ml, host.v_lv_min_ml);
  EXPECT_EQ(lockstep.sv_ml, host.sv_ml);
  EXPECT_EQ(lockstep.v_lv_tracking_rmse_ml, host.v_lv_tracking_rmse_ml);
  EXPECT_EQ(lockstep.v_lv_estimate_rmse_ml, host.v_lv_estimate_rmse_ml);
  EXPECT_EQ(lockstep.fault_code, 0u);
}

TEST(LockstepDrive, GarbageBeforeTheHelloIsIgnored) {
  auto target = std::make_unique<InProcessTarget>();
  bool first = true;
  target->tamper = [&](Bytes batch) {
    if (first) batch.insert(batch.begin(), {0x42, 0x13, 0x00, 0x99});  // boot noise, then a delimiter
    first = false;
    return batch;
  };
  sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts());
  EXPECT_NO_THROW(drive_periods(drive, 3));
}

TEST(LockstepDrive, ACrcErrorOnTheLinkIsNamed) {
  auto target = std::make_unique<InProcessTarget>();
  target->tamper = [](Bytes batch) {
    if (is_valve_batch(batch)) batch[20] ^= 0x01;  // one flipped bit inside the ValveCommand
    return batch;
  };
  sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts());
  const std::string error = link_error_of([&] { drive_periods(drive, 1); });
  EXPECT_NE(error.find("bad frame from the target while waiting for the ValveCommand of period 0"), std::string::npos)
      << error;
  EXPECT_NE(error.find("crc_mismatch"), std::string::npos) << error;
}

TEST(LockstepDrive, ATruncatedFrameIsNamed) {
  auto target = std::make_unique<InProcessTarget>();
  target->tamper = [](Bytes batch) {
    if (!is_valve_batch(batch)) return batch;
    Bytes cut(batch.begin(), batch.begin() + 30);  // half a ValveCommand, then its delimiter
    cut.push_back(0x00);
    return cut;
  };
  sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts());
  const std::string error = link_error_of([&] { drive_periods(drive, 1); });
  EXPECT_NE(error.find("bad frame from the target"), std::string::npos) << error;
}

TEST(LockstepDrive, AReplyWithTheWrongSequenceIsNamed) {
  auto target = std::make_unique<InProcessTarget>();
  target->tamper = [](Bytes batch) {
    return edit_valve_commands(batch, [](telemetry::Message& m) { m.sequence += 1; });
  };
  sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts());
  const std::string error = link_error_of([&] { drive_periods(drive, 1); });
  EXPECT_NE(error.find("has the wrong sequence: expected 18 (the SensorSample's), got 19"), std::string::npos) << error;
}

// Not a hang: the drive gives up on the silent target with a LinkError that
// names the period and its timeout, and never asked the link for a longer
// wait than that timeout (+1 ms rounding). Nothing is timed here: a hang
// would show as the test's own ctest timeout, never as a speed assertion.
TEST(LockstepDrive, ASilentTargetTimesOutWithTheFrameItOwes) {
  auto target = std::make_unique<InProcessTarget>();
  const InProcessTarget& far_end = *target;
  target->silent_after = 5;
  sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts());
  long stepped = 0;
  const std::string error = link_error_of([&] {
    for (; stepped < 10; ++stepped) drive_periods_from(drive, stepped, 1);
  });
  EXPECT_EQ(stepped, 5) << "periods 0-4 answered, period 5 the one owed";
  EXPECT_EQ(far_end.app().counters().samples_received, 5u);
  EXPECT_NE(error.find("no the ValveCommand of period 5"), std::string::npos) << error;
  EXPECT_NE(error.find("within 200 ms"), std::string::npos) << error;
  EXPECT_GT(far_end.reads, 0);
  EXPECT_LE(far_end.longest_wait, milliseconds(201));
}

TEST(LockstepDrive, ATargetThatGoesAwayIsNamed) {
  auto target = std::make_unique<InProcessTarget>();
  InProcessTarget& far_end = *target;
  sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts());
  drive_periods(drive, 2);
  far_end.closed = true;
  far_end.silent_after = 2;
  const std::string error = link_error_of([&] { drive_periods(drive, 1); });
  EXPECT_NE(error.find("closed"), std::string::npos) << error;
}

TEST(LockstepDrive, NoHelloIsNamed) {
  auto target = std::make_unique<InProcessTarget>();
  target->tamper = [](Bytes) { return Bytes{}; };  // the target's frames never arrive
  const std::string error =
      link_error_of([&] { sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts()); });
  EXPECT_NE(error.find("no Hello from the target within 200 ms"), std::string::npos) << error;
}

TEST(LockstepDrive, AConfigurationTheTargetRefusesIsNamed) {
  config::BoardConstraints other_board = qemu_board::kConfigConstraints;
  other_board.control_period_s = 2.0e-3f;  // a board on another tick: the pv blob does not fit it
  auto target = std::make_unique<InProcessTarget>(other_board);
  const std::string error =
      link_error_of([&] { sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts()); });
  // The default blob does not fit that board either, so it boots locked.
  EXPECT_NE(error.find("the target refused the configuration (chunk at offset 0): rejected_while_faulted"),
            std::string::npos)
      << error;
}

// fault.link_garbage_bytes (docs/safety.md): 20 000 bytes of noise written
// on the link at 2 s reach the firmware's Application, which drops them as
// frame errors and acts on none: the run is the one without them, bit for
// bit, and every period's ValveCommand came back.
TEST(LockstepDrive, LinkGarbageFromAScenarioEventIsDroppedAndChangesNothing) {
  const std::vector<std::string> base{"duration_s=7"};
  std::vector<std::string> with_garbage = base;
  with_garbage.push_back(R"(events=[{"t_s": 2, "set": "fault.link_garbage_bytes", "value": 20000}])");
  sim::RunSummary runs[2];
  std::uint64_t frame_errors[2] = {};
  for (int i = 0; i < 2; ++i) {
    const sim::Scenario scenario = load_named_scenario("pv", i == 0 ? base : with_garbage);
    auto target = std::make_unique<InProcessTarget>();
    const InProcessTarget& far_end = *target;
    sim::LockstepDrive drive(scenario, std::move(target), nullptr, short_timeouts());
    runs[i] = sim::run_scenario(scenario, {std::nullopt, true}, drive);
    EXPECT_EQ(drive.target_report()->periods, 7000) << i;
    EXPECT_EQ(drive.target_report()->mirror_mismatches, 0) << drive.target_report()->first_mismatch_detail;
    EXPECT_EQ(drive.target_report()->garbage_bytes_sent, i == 0 ? 0 : 20000);
    EXPECT_EQ(far_end.app().counters().samples_received, 7000u) << i;
    EXPECT_EQ(far_end.app().counters().commands_received, 1u) << "only the run's start: no command out of noise";
    frame_errors[i] = far_end.app().receive_counters().total_errors();
  }
  EXPECT_EQ(frame_errors[0], 0u);
  EXPECT_GT(frame_errors[1], 50u) << "20 000 random bytes hold ≈ 78 zero bytes: as many bad frames";
  EXPECT_EQ(runs[1].fault_code, 0u);
  EXPECT_EQ(runs[1].p_lv_max_mmhg, runs[0].p_lv_max_mmhg);
  EXPECT_EQ(runs[1].v_lv_tracking_rmse_ml, runs[0].v_lv_tracking_rmse_ml);
  EXPECT_EQ(runs[1].sv_ml, runs[0].sv_ml);
}

// fault.step_load_instructions (docs/safety.md): from 1 s the in-process
// target's test hook makes every step cost the load, against its 216 000-cycle
// deadline. Past it, each frame says overrun and the third in a row latches
// `overrun` on the target; the host's mirror follows from the frames, so
// every frame still equals it. Under it nothing is late.
TEST(LockstepDrive, LateStepsLatchTheOverrunFaultOnTheTargetAndTheMirrorAlike) {
  for (const std::uint32_t load : {150'000u, 250'000u}) {
    SCOPED_TRACE(load);
    const sim::Scenario scenario = load_named_scenario(
        "pv", {"duration_s=2", "summary_beats=1", "core_scalar=float",
               R"(events=[{"t_s": 1, "set": "fault.step_load_instructions", "value": )" + std::to_string(load) + "}]"});
    sim::LockstepDrive drive(scenario, sim::make_in_process_target(scenario), nullptr, short_timeouts());
    const sim::RunSummary run = sim::run_scenario(scenario, {std::nullopt, true}, drive);
    const sim::LockstepReport& report = *drive.target_report();
    EXPECT_EQ(report.mirror_mismatches, 0) << report.first_mismatch_detail;
    ASSERT_EQ(report.step_cycles.size(), 2000u);
    EXPECT_EQ(report.step_cycles[999], 0u);
    EXPECT_EQ(report.step_cycles[1000], load) << "the load from the event's period on";
    EXPECT_EQ(run.fault_code, load > qemu_board::kStepDeadlineInstructions ? safety::faults::kOverrun : 0u)
        << "the in-process target has the emulated board's deadline";
  }
}

TEST(LockstepDrive, TheTargetResynchronisesAfterGarbageFromTheHost) {
  auto target = std::make_unique<InProcessTarget>();
  const InProcessTarget& far_end = *target;
  int writes = 0;
  target->host_tamper = [&](Bytes bytes) {
    if (++writes == 20) bytes.insert(bytes.begin(), {0x55, 0x00, 0x07, 0x07, 0x07, 0x00});  // noise, delimited
    return bytes;
  };
  sim::LockstepDrive drive(load_named_scenario("pv"), std::move(target), nullptr, short_timeouts());
  EXPECT_NO_THROW(drive_periods(drive, 5));
  EXPECT_EQ(far_end.app().counters().samples_received, 5u);
  EXPECT_EQ(far_end.app().receive_counters().total_errors(), 2u);  // the two noise frames, each counted once
}

TEST(LockstepApplication, ValveCommandEchoesTheSampleSequenceAndAnswersAtOnce) {
  Fakes<CoreController<float>> fakes;
  Fakes<CoreController<float>>::App app(fakes.hardware(), control::ControlConfig<float>{}, lockstep_config());
  const auto slot = saved_slot(boards::stm32f746g_disco::kDefaultConfigBlob);
  (void)load_boot_configuration(app, slot, {}, boards::stm32f746g_disco::kDefaultConfigBlob,
                                qemu_board::kConfigConstraints);
  app.begin();
  EXPECT_FALSE(app.poll());  // nothing received: no period, but the Hello goes out
  int errors = 0;
  auto sent = decode_all(fakes.link.sent_frames(), &errors);
  EXPECT_EQ(errors, 1) << "the boot delimiter, counted as an empty frame by a receiver";
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].type, telemetry::MessageType::hello);
  fakes.link.clear_sent();

  telemetry::SensorSample sample{};
  sample.counts = {2184, 177, 259, 1092, 1133, 68, 123};
  sample.channel_valid_mask = 0x7F;
  std::array<std::uint8_t, telemetry::kMaxFrameSize> wire{};
  const auto encoded = telemetry::encode(sample, 1234, wire);
  fakes.link.inject(std::span<const std::uint8_t>{wire}.first(encoded.size));
  EXPECT_TRUE(app.poll());
  sent = decode_all(fakes.link.sent_frames());
  ASSERT_EQ(sent.size(), 1u);
  ASSERT_EQ(sent[0].type, telemetry::MessageType::valve_command);
  EXPECT_EQ(sent[0].sequence, 1234u);
  EXPECT_NE(sent[0].get_if<telemetry::ValveCommand>()->status & telemetry::status_bits::kLockstep, 0u);
  fakes.link.clear_sent();

  fakes.link.inject(command_frame(telemetry::CommandCode::start, 0.0f, 1235));
  EXPECT_FALSE(app.poll());  // not a period, but the ack is sent now, not with the next batch
  sent = decode_all(fakes.link.sent_frames());
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].type, telemetry::MessageType::command_ack);
  EXPECT_EQ(sent[0].sequence, 1u) << "the target's own count goes on past the echoed ValveCommand";
  EXPECT_TRUE(app.running());
}

TEST(TargetSpec, ParsesEveryFormAndNamesWhatIsWrong) {
  EXPECT_EQ(sim::parse_target("host").kind, sim::TargetSpec::Kind::host);
  EXPECT_EQ(sim::parse_target("qemu").kind, sim::TargetSpec::Kind::qemu);
  const auto board = sim::parse_target("serial:/dev/ttyACM0");
  EXPECT_EQ(board.kind, sim::TargetSpec::Kind::serial);
  EXPECT_EQ(board.serial_device, "/dev/ttyACM0");
  EXPECT_EQ(board.serial_baud, 921600u);
  EXPECT_EQ(sim::parse_target("serial:/dev/ttyUSB1@115200").serial_baud, 115200u);
  EXPECT_THROW(sim::parse_target("board"), std::invalid_argument);
  EXPECT_THROW(sim::parse_target("serial:"), std::invalid_argument);
  EXPECT_THROW(sim::parse_target("serial:/dev/x@fast"), std::invalid_argument);
  EXPECT_THROW(sim::open_serial_port("/dev/null", 123), sim::LinkError);  // not a termios rate
  EXPECT_THROW(sim::open_serial_port("/dev/null", 921600), sim::LinkError);  // not a serial port
}

class ScratchFolder {
 public:
  ScratchFolder() : path_(fs::temp_directory_path() / ("hmcl-lockstep-" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~ScratchFolder() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

TEST(LinkLog, KeepsWhatWasRecordedAsPartialWhenTheRunFails) {
  const ScratchFolder scratch;
  const std::string path = scratch.file("run.log");
  {
    sim::LinkLogWriter log(path);
    telemetry::Hello hello{};
    log.record(hello, 0);
  }  // destroyed without commit: the run failed
  EXPECT_FALSE(fs::exists(path));
  ASSERT_TRUE(fs::exists(path + ".partial"));
  const auto frames = sim::read_link_log(path + ".partial");
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_TRUE(frames[0].decoded.ok());
  {
    sim::LinkLogWriter log(path);
    log.commit();
  }
  EXPECT_TRUE(fs::exists(path));
}

// The frames of a logged host run with the core `core_scalar`, and its summary.
struct LoggedHostRun {
  std::vector<sim::LoggedFrame> frames;
  sim::RunSummary summary;
};
LoggedHostRun logged_host_run(const ScratchFolder& scratch, const std::string& core_scalar) {
  const std::string path = scratch.file("host-" + core_scalar + ".log");
  const sim::Scenario scenario = load_named_scenario("pv", {"duration_s=7", "core_scalar=" + core_scalar});
  LoggedHostRun run;
  {
    sim::LinkLogWriter log(path);
    auto drive = sim::make_logged_host_drive(scenario, log);
    run.summary = sim::run_scenario(scenario, {std::nullopt, true}, *drive);
    log.commit();
  }
  run.frames = sim::read_link_log(path);
  return run;
}

TEST(LinkLog, AHostRunRecordsTheFramesTheFirmwareApplicationSends) {
  const ScratchFolder scratch;
  const LoggedHostRun run = logged_host_run(scratch, "float");
  const auto& frames = run.frames;
  ASSERT_EQ(frames.size(), 1u + 2u * 18u + 2u * 7000u + 2u);
  for (const auto& frame : frames) ASSERT_TRUE(frame.decoded.ok()) << "byte " << frame.offset;
  auto type = [&](std::size_t i) { return frames[i].decoded.message.type; };
  using telemetry::MessageType;
  EXPECT_EQ(type(0), MessageType::hello);
  EXPECT_EQ(frames[0].decoded.message.get_if<telemetry::Hello>()->board_id, telemetry::BoardId::host_simulation);
  // The upload: one chunk and its ack per 45 bytes of the blob.
  const std::size_t chunks = (config::kBlobSize + telemetry::kConfigChunkDataSize - 1) / telemetry::kConfigChunkDataSize;
  const std::size_t last_ack = 2 * chunks;
  for (std::size_t i = 1; i < last_ack + 1; i += 2) {
    EXPECT_EQ(type(i), MessageType::config_chunk);
    EXPECT_EQ(type(i + 1), MessageType::config_ack);
  }
  std::uint16_t crc = 0;
  (void)sim::configuration_blob(load_named_scenario("pv"), &crc);
  EXPECT_EQ(frames[last_ack].decoded.message.get_if<telemetry::ConfigAck>()->result, telemetry::ConfigResult::applied);
  EXPECT_EQ(frames[last_ack].decoded.message.get_if<telemetry::ConfigAck>()->config_crc, crc);
  EXPECT_EQ(type(last_ack + 1), MessageType::sensor_sample);
  EXPECT_EQ(type(last_ack + 2), MessageType::valve_command);
  EXPECT_EQ(frames[last_ack + 2].decoded.message.sequence, frames[last_ack + 1].decoded.message.sequence);
  EXPECT_EQ(type(last_ack + 3), MessageType::command);
  EXPECT_EQ(type(last_ack + 4), MessageType::command_ack);
  EXPECT_EQ(frames[last_ack + 4].decoded.message.get_if<telemetry::CommandAck>()->result, telemetry::CommandResult::ok);
  EXPECT_EQ(type(last_ack + 5), MessageType::sensor_sample);
  EXPECT_EQ(type(frames.size() - 1), MessageType::valve_command);
  // Every ValveCommand is the application's: it says lockstep, as QEMU's do.
  for (const auto& frame : frames) {
    if (const auto* valve = frame.decoded.message.get_if<telemetry::ValveCommand>()) {
      ASSERT_NE(valve->status & telemetry::status_bits::kLockstep, 0u) << "byte " << frame.offset;
    }
  }
  // And the run is the one without --log.
  const sim::RunSummary unlogged =
      sim::run_scenario(load_named_scenario("pv", {"duration_s=7", "core_scalar=float"}), {std::nullopt, true});
  EXPECT_EQ(run.summary.v_lv_tracking_rmse_ml, unlogged.v_lv_tracking_rmse_ml);
  EXPECT_EQ(run.summary.sv_ml, unlogged.sv_ml);
}

// The double core runs in the application too: it confirms its own blob and
// keeps its double numbers, so the run is the double core's without --log.
TEST(LinkLog, AHostRunWithTheDoubleCoreIsTheDoubleCoresRun) {
  const ScratchFolder scratch;
  const LoggedHostRun run = logged_host_run(scratch, "double");
  const auto& frames = run.frames;
  ASSERT_EQ(frames.size(), 1u + 2u * 18u + 2u * 7000u + 2u);
  EXPECT_EQ(frames[36].decoded.message.get_if<telemetry::ConfigAck>()->result, telemetry::ConfigResult::applied);
  const sim::RunSummary unlogged = sim::run_scenario(load_named_scenario("pv", {"duration_s=7"}), {std::nullopt, true});
  EXPECT_EQ(run.summary.p_lv_max_mmhg, unlogged.p_lv_max_mmhg);
  EXPECT_EQ(run.summary.v_lv_tracking_rmse_ml, unlogged.v_lv_tracking_rmse_ml);
  EXPECT_EQ(run.summary.v_lv_estimate_rmse_ml, unlogged.v_lv_estimate_rmse_ml);
  EXPECT_EQ(run.summary.sv_ml, unlogged.sv_ml);
}

TEST(InProcessTarget, TheDoubleCoreTakesOnlyTheBlobOfItsOwnScenario) {
  const sim::Scenario own = load_named_scenario("pv");
  const sim::Scenario other = load_named_scenario("pv", {"heart_rate_bpm=72"});
  ASSERT_NE(sim::configuration_blob(own), sim::configuration_blob(other));
  EXPECT_NO_THROW(sim::LockstepDrive(own, sim::make_in_process_target(own), nullptr, short_timeouts()));
  const std::string error = link_error_of(
      [&] { sim::LockstepDrive drive(other, sim::make_in_process_target(own), nullptr, short_timeouts()); });
  EXPECT_NE(error.find("the target refused the configuration (chunk at offset 765): rejected_invalid_blob"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("board_mismatch"), std::string::npos) << error;
  EXPECT_NE(error.find("double core takes only the blob of its own scenario"), std::string::npos) << error;
}

TEST(InProcessTarget, TheFloatCoreTakesAnyBlobThatFitsAsOnTheBoard) {
  const sim::Scenario own = load_named_scenario("pv", {"core_scalar=float"});
  const sim::Scenario other = load_named_scenario("pv", {"heart_rate_bpm=72"});
  sim::LockstepDrive drive(other, sim::make_in_process_target(own), nullptr, short_timeouts());
  EXPECT_EQ(drive.target_report()->hello.board_id, telemetry::BoardId::host_simulation);
  drive_periods(drive, 3);
  EXPECT_EQ(drive.target_report()->mirror_mismatches, 0) << drive.target_report()->first_mismatch_detail;
}

}  // namespace
}  // namespace hmcl::firmware::testing
