// The control loop on the host fakes with a scripted controller.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "firmware/core_controller.hpp"
#include "firmware/safe_state_controller.hpp"
#include "firmware_test_support.hpp"

namespace hmcl::firmware::testing {
namespace {

using telemetry::CommandCode;
using telemetry::CommandResult;
namespace status = telemetry::status_bits;
constexpr auto kSafe = boards::stm32f746g_disco::kSafeValveCodes;

TEST(Application, ValvesStaySafeFromResetUntilStart) {
  Rig rig;
  EXPECT_EQ(rig.valves.applied(), kSafe);
  EXPECT_EQ(rig.valves.safe_state_entries(), 1) << "begin() enters the safe state";
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(rig.period());
  EXPECT_EQ(rig.script.steps, 50) << "the controller runs (estimator warms up) while outputs are held safe";
  for (const auto& written : rig.valves.history()) EXPECT_EQ(written, kSafe);
  EXPECT_FALSE(rig.app.running());
}

TEST(Application, NoTickNoIteration) {
  Rig rig;
  EXPECT_FALSE(rig.app.poll());
  rig.adc.publish({});
  EXPECT_FALSE(rig.app.poll()) << "a new scan alone does not run the loop; the tick does";
  EXPECT_EQ(rig.script.steps, 0);
}

TEST(Application, StartAndStopCommandsArriveAsFramesOverTheLink) {
  Rig rig;
  rig.period();
  rig.send(CommandCode::start);
  rig.period();  // the command is decoded at the end of this period
  EXPECT_TRUE(rig.app.running());
  EXPECT_EQ(rig.valves.applied(), kSafe) << "start takes effect from the next period";
  rig.period();
  EXPECT_EQ(rig.valves.applied(), rig.script.codes);

  rig.send(CommandCode::stop);
  rig.period();
  rig.period();
  EXPECT_FALSE(rig.app.running());
  EXPECT_EQ(rig.valves.applied(), kSafe);

  ASSERT_EQ(rig.script.commands.size(), 2u);
  EXPECT_EQ(rig.script.commands[0], CommandCode::start);
  EXPECT_EQ(rig.script.commands[1], CommandCode::stop);

  const auto acks = messages_of<telemetry::CommandAck>(rig.sent_messages());
  ASSERT_EQ(acks.size(), 2u);
  EXPECT_EQ(acks[0].command, CommandCode::start);
  EXPECT_EQ(acks[0].result, CommandResult::ok);
  EXPECT_EQ(acks[1].command, CommandCode::stop);
  EXPECT_EQ(acks[1].result, CommandResult::ok);
}

TEST(Application, RejectedStartKeepsTheSafeState) {
  Rig rig;
  rig.script.reject_start = true;
  rig.send(CommandCode::start);
  rig.period();
  rig.period();
  EXPECT_FALSE(rig.app.running());
  EXPECT_EQ(rig.valves.applied(), kSafe);
  const auto acks = messages_of<telemetry::CommandAck>(rig.sent_messages());
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].result, CommandResult::rejected_while_faulted);
}

TEST(Application, ControllerFaultEndsTheRun) {
  Rig rig;
  rig.send(CommandCode::start);
  rig.period();
  rig.period();
  ASSERT_EQ(rig.valves.applied(), rig.script.codes);
  rig.script.fault_code = 42;
  rig.period();
  EXPECT_EQ(rig.valves.applied(), kSafe);
  EXPECT_FALSE(rig.app.running());
  rig.script.fault_code = telemetry::kFaultCodeNone;
  rig.period();
  EXPECT_EQ(rig.valves.applied(), kSafe) << "a cleared fault does not restart the valves by itself";
}

// The vents a controller's safe state holds are written shut (code 0, no
// current: these vents are normally closed); every other code is the
// board's, so no bit can open anything the board's safe state shuts, and
// the ValveCommand says what was written. Driving, or locked out, the bits
// count for nothing.
TEST(Application, HeldVentsAreWrittenShutAndNothingElseDiffersFromTheSafeCodes) {
  Rig rig;
  const auto safe_with_shut = [](std::initializer_list<int> shut) {
    hal::ValveCodes codes = kSafe;
    for (int v : shut) codes[static_cast<std::size_t>(v)] = 0;
    return codes;
  };
  rig.script.held_vents = 1u << layout::kLaVentValve;
  rig.period();
  EXPECT_EQ(rig.valves.applied(), safe_with_shut({layout::kLaVentValve}));
  rig.script.held_vents = 0xFF;  // every bit: the inlets' and the supply's count for nothing
  rig.period();
  const auto all_vents_shut = safe_with_shut({layout::kLvVentValve, layout::kLaVentValve, layout::kAoVentValve});
  EXPECT_EQ(rig.valves.applied(), all_vents_shut);
  const int entries = rig.valves.safe_state_entries();
  rig.script.held_vents = 0;
  rig.period();
  EXPECT_EQ(rig.valves.applied(), kSafe);
  EXPECT_EQ(rig.valves.safe_state_entries(), entries + 1) << "nothing held: the board's own safe state";
  auto frames = messages_of<telemetry::ValveCommand>(rig.sent_messages());
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].dac_codes, safe_with_shut({layout::kLaVentValve}));
  EXPECT_EQ(frames[1].dac_codes, all_vents_shut);
  EXPECT_EQ(frames[2].dac_codes, kSafe);
  for (const auto& frame : frames) {
    EXPECT_NE(frame.status & status::kSafeState, 0);
    EXPECT_EQ(frame.conductance, (std::array<float, layout::kGasValveCount>{})) << "not the controller's codes";
  }

  rig.script.held_vents = 0xFF;
  rig.send(CommandCode::start);
  rig.period();
  rig.period();
  EXPECT_EQ(rig.valves.applied(), rig.script.codes) << "driving, the controller's codes";
  rig.script.fault_code = 42;
  rig.period();
  EXPECT_EQ(rig.valves.applied(), all_vents_shut) << "a fault's safe state holds them too";
  rig.app.lock_in_safe_state(kNoValidConfigFaultCode);
  rig.period();
  EXPECT_EQ(rig.valves.applied(), kSafe) << "locked out: the board's fixed safe state";
  frames = messages_of<telemetry::ValveCommand>(rig.sent_messages());
  EXPECT_EQ(frames.back().dac_codes, kSafe);
}

// A controller that reports no held vents (the bring-up one) gets the
// board's safe state as it is, started or not.
TEST(Application, AControllerWithoutHeldVentsGetsTheBoardsSafeState) {
  Fakes<SafeStateController> fakes;
  Fakes<SafeStateController>::App app{fakes.hardware(), SafeStateController::Config{kSafe}, rig_config(1000)};
  app.begin();
  fakes.link.inject(command_frame(CommandCode::start));
  for (int i = 0; i < 3; ++i) {
    fakes.adc.publish({1000, 1100, 1200, 1300, 1400, 1500, 1600});
    fakes.tick.fire();
    ASSERT_TRUE(app.poll());
  }
  EXPECT_TRUE(app.running());
  EXPECT_EQ(fakes.valves.safe_state_entries(), 4) << "begin() and every period";
  for (const auto& written : fakes.valves.history()) EXPECT_EQ(written, kSafe);
}

TEST(Application, WatchdogIsFedOncePerOnTimeIteration) {
  Rig rig;
  for (int i = 0; i < 10; ++i) rig.period();
  EXPECT_EQ(rig.watchdog.feeds(), 10);
  EXPECT_EQ(rig.app.counters().overruns, 0u);
}

TEST(Application, OverrunIsCountedFlaggedAndStarvesTheWatchdog) {
  Rig rig;
  rig.period();
  ASSERT_EQ(rig.watchdog.feeds(), 1);

  rig.script.tick_to_fire_during_step = &rig.tick;  // the next tick fires while the step runs
  rig.period();
  rig.script.tick_to_fire_during_step = nullptr;
  EXPECT_EQ(rig.watchdog.feeds(), 1) << "an overrun iteration must not feed the watchdog";
  EXPECT_EQ(rig.app.counters().overruns, 1u);

  // The tick that fired during the overrun is still pending: the loop runs it
  // at once, on time, and reports the overrun in its frame.
  ASSERT_TRUE(rig.app.poll());
  EXPECT_EQ(rig.watchdog.feeds(), 2);
  const auto frames = messages_of<telemetry::ValveCommand>(rig.sent_messages());
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].status & status::kOverrun, 0);
  EXPECT_NE(frames[2].status & status::kOverrun, 0) << "overrun flagged in the status word";

  rig.period();
  const auto later = messages_of<telemetry::ValveCommand>(rig.sent_messages());
  EXPECT_EQ(later.back().status & status::kOverrun, 0) << "the flag clears once it was reported";
}

TEST(Application, PersistentOverrunNeverFeedsTheWatchdog) {
  Rig rig;
  rig.script.tick_to_fire_during_step = &rig.tick;
  for (int i = 0; i < 20; ++i) rig.app.poll();
  EXPECT_EQ(rig.watchdog.feeds(), 0) << "a loop that always overruns lets the watchdog reset the MCU";
  EXPECT_EQ(rig.app.counters().overruns, 0u) << "no tick fired yet, so nothing ran";
  rig.tick.fire();
  for (int i = 0; i < 20; ++i) rig.app.poll();
  EXPECT_EQ(rig.watchdog.feeds(), 0);
  EXPECT_EQ(rig.app.counters().overruns, 20u);
}

TEST(Application, MissedTicksAreCounted) {
  Rig rig;
  rig.adc.publish({});
  rig.tick.fire(3);
  ASSERT_TRUE(rig.app.poll());
  EXPECT_EQ(rig.app.counters().missed_ticks, 2u);
  EXPECT_EQ(rig.script.steps, 1);
}

TEST(Application, StaleSampleIsHandedOverAsInvalid) {
  Rig rig;
  rig.period({1, 2, 3, 4, 5, 6, 7});
  EXPECT_EQ(rig.script.last_sample.valid_mask, layout::kAllChannelsMask);
  rig.tick.fire();  // no new scan this period
  rig.app.poll();
  EXPECT_EQ(rig.script.last_sample.valid_mask, 0);
  EXPECT_EQ(rig.app.counters().stale_samples, 1u);
  rig.adc.publish({1, 2, 3, 4, 5, 6, 7}, 0b0111'1011);  // channel 2 not converted
  rig.tick.fire();
  rig.app.poll();
  EXPECT_EQ(rig.script.last_sample.valid_mask, 0b0111'1011);
  EXPECT_EQ(rig.script.last_sample.counts[6], 7);
}

TEST(Application, EveryPeriodQueuesAValveCommandWithItsCycleCount) {
  Rig rig;
  rig.cycles.set_cycles_per_read(777);
  for (int i = 0; i < 5; ++i) rig.period();
  const auto messages = rig.sent_messages();
  const auto valves = messages_of<telemetry::ValveCommand>(messages);
  ASSERT_EQ(valves.size(), 5u);
  for (const auto& frame : valves) {
    EXPECT_EQ(frame.step_cycles, 777u) << "one read before and one after the step";
    EXPECT_EQ(frame.dac_codes, kSafe);
    EXPECT_NE(frame.status & status::kSafeState, 0);
    EXPECT_EQ(frame.status & status::kRunning, 0);
  }
  // Sequence numbers count every frame the target encoded.
  for (std::size_t i = 1; i < messages.size(); ++i) EXPECT_EQ(messages[i].sequence, messages[i - 1].sequence + 1);
  EXPECT_EQ(rig.app.counters().step_cycles_max, 777u);
}

TEST(Application, HelloFirstThenTelemetryEveryDividerTicks) {
  Rig rig{10};
  for (int i = 0; i < 30; ++i) rig.period();
  const auto messages = rig.sent_messages();
  ASSERT_FALSE(messages.empty());
  ASSERT_NE(messages.front().get_if<telemetry::Hello>(), nullptr);
  EXPECT_EQ(messages.front().get_if<telemetry::Hello>()->board_id, telemetry::BoardId::stm32f746g_disco);
  EXPECT_EQ(messages_of<telemetry::Hello>(messages).size(), 1u) << "Hello is sent once";
  const auto telemetry_frames = messages_of<telemetry::Telemetry>(messages);
  ASSERT_EQ(telemetry_frames.size(), 3u);
  // Pressure conversion with the board's default calibration: 1000 counts of
  // -20..300 mmHg over 4095.
  EXPECT_NEAR(telemetry_frames[0].p1_mmhg, 1000.0f * 320.0f / 4095.0f - 20.0f, 1e-3f);
  EXPECT_NEAR(telemetry_frames[0].p_la_mmhg, 1600.0f * 320.0f / 4095.0f - 20.0f, 1e-3f);
  EXPECT_NEAR(telemetry_frames[1].time_s - telemetry_frames[0].time_s, 10 * 1.0e-3f, 1e-6f);
}

TEST(Application, BusyLinkDropsAndCountsButNeverBlocks) {
  Rig rig{5};
  rig.period();
  const auto sent_before = rig.link.sent_frames().size();
  rig.link.set_transmitter_busy(true);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(rig.period());
  EXPECT_EQ(rig.link.sent_frames().size(), sent_before);
  // 10 ValveCommand frames + 2 Telemetry frames (ticks 5 and 10) were dropped.
  EXPECT_EQ(rig.app.counters().frames_dropped, 12u);
  EXPECT_EQ(rig.watchdog.feeds(), 11) << "a busy link is not an overrun";
  rig.link.set_transmitter_busy(false);
  rig.period();
  EXPECT_EQ(rig.link.sent_frames().size(), sent_before + 1);
  EXPECT_EQ(rig.app.counters().frames_dropped, 12u);
}

TEST(Application, AcksSurviveABusyLink) {
  Rig rig;
  rig.link.set_transmitter_busy(true);
  rig.send(CommandCode::ping, 1.5f);
  rig.period();
  rig.period();
  rig.link.set_transmitter_busy(false);
  rig.period();
  const auto acks = messages_of<telemetry::CommandAck>(rig.sent_messages());
  ASSERT_EQ(acks.size(), 1u) << "the ack waits for the link instead of being dropped";
  EXPECT_EQ(acks[0].command, CommandCode::ping);
  EXPECT_EQ(acks[0].value, 1.5f);
}

TEST(Application, FaultRecordIsReportedOnceAfterBoot) {
  Rig rig;
  telemetry::FaultRecord record{};
  record.fault_kind = telemetry::FaultKind::busfault;
  record.pc = 0x0800'1234;
  record.cfsr = 0x0000'8200;
  record.boot_count = 3;
  rig.app.report_fault(record);
  EXPECT_TRUE(rig.app.fault_report_pending());
  rig.link.set_transmitter_busy(true);
  rig.period();
  EXPECT_TRUE(rig.app.fault_report_pending()) << "kept until the link takes it";
  rig.link.set_transmitter_busy(false);
  rig.period();
  rig.period();
  EXPECT_FALSE(rig.app.fault_report_pending());
  const auto faults = messages_of<telemetry::FaultRecord>(rig.sent_messages());
  ASSERT_EQ(faults.size(), 1u);
  EXPECT_EQ(faults[0].fault_kind, telemetry::FaultKind::busfault);
  EXPECT_EQ(faults[0].pc, 0x0800'1234u);
  EXPECT_EQ(faults[0].cfsr, 0x0000'8200u);
  EXPECT_EQ(faults[0].boot_count, 3u);
}

TEST(Application, WatchdogResetIsShownInEveryStatusWord) {
  Rig rig;
  rig.app.note_watchdog_reset();
  rig.period();
  rig.period();
  for (const auto& frame : messages_of<telemetry::ValveCommand>(rig.sent_messages()))
    EXPECT_NE(frame.status & status::kWatchdogResetSeen, 0);
}

TEST(Application, GarbageOnTheLinkIsCountedAndNeverCrashes) {
  Rig rig;
  std::mt19937 random{12345};
  std::uniform_int_distribution<int> byte{0, 255};
  std::vector<std::uint8_t> noise(20'000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(byte(random));
  noise.push_back(0x00);  // a sender that starts mid-stream resynchronises with one delimiter
  rig.link.inject(noise);
  int periods = 0;
  while (rig.link.pending_rx() > 0 && periods < 1000) {
    rig.period();
    ++periods;
  }
  EXPECT_EQ(rig.link.pending_rx(), 0u);
  EXPECT_GE(periods, static_cast<int>(noise.size() / HostApplication::kMaxReceiveBytesPerTick))
      << "received bytes are taken in bounded slices per period";
  EXPECT_GT(rig.app.receive_counters().total_errors(), 0u);
  EXPECT_EQ(rig.app.receive_counters().bytes_received, noise.size());
  EXPECT_FALSE(rig.app.running()) << "noise never starts the valves";
  for (const auto& written : rig.valves.history()) EXPECT_EQ(written, kSafe);

  // After the noise, a well-formed command still gets through.
  rig.send(CommandCode::start);
  rig.period();
  EXPECT_TRUE(rig.app.running());
}

TEST(Application, IntactFramesOfOtherTypesAreCountedNotObeyed) {
  Rig rig;
  std::array<std::uint8_t, telemetry::kMaxFrameSize> buffer{};
  telemetry::Hello hello{};
  const auto result = telemetry::encode(hello, 9, buffer);
  rig.link.inject(std::span<const std::uint8_t>{buffer}.first(result.size));
  rig.period();
  EXPECT_EQ(rig.app.counters().unexpected_messages, 1u);
  EXPECT_EQ(rig.app.counters().commands_received, 0u);
}

TEST(Application, ReceiveOverrunsOfTheLinkAreReported) {
  Rig rig;
  rig.link.inject_overrun(5);
  rig.period();
  EXPECT_EQ(rig.app.counters().receive_overruns, 5u);
}

// main.cpp locks a board whose watchdog did not take its timeout; with no
// valid configuration as well, both reasons show in the fault code.
TEST(Application, LockoutReasonsAddUpInTheFaultCode) {
  Rig rig;
  rig.app.lock_in_safe_state(kWatchdogStartFailedFaultCode);
  rig.send(CommandCode::start);
  rig.period();
  EXPECT_FALSE(rig.app.running());
  auto frames = messages_of<telemetry::ValveCommand>(rig.sent_messages());
  ASSERT_FALSE(frames.empty());
  EXPECT_EQ(frames.back().fault_code, 0x4000u);
  EXPECT_EQ(frames.back().dac_codes, kSafe);
  rig.app.lock_in_safe_state(kNoValidConfigFaultCode);
  rig.period();
  frames = messages_of<telemetry::ValveCommand>(rig.sent_messages());
  EXPECT_EQ(frames.back().fault_code, 0xC000u);
  const auto acks = messages_of<telemetry::CommandAck>(rig.sent_messages());
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].result, telemetry::CommandResult::rejected_while_faulted);
}

TEST(Application, BatchFitsTheBoardTransmitBuffer) {
  // board.hpp sizes the USART DMA buffer; main.cpp asserts the same for the
  // real types (and the core controller, which adds ConfigAck frames).
  EXPECT_LE(HostApplication::kMaxBatchSize, boards::stm32f746g_disco::kLinkTxCapacity);
  EXPECT_LE(Fakes<CoreController<float>>::App::kMaxBatchSize, boards::stm32f746g_disco::kLinkTxCapacity);
}

}  // namespace
}  // namespace hmcl::firmware::testing
