// Late steps (docs/control.md §7, "Late steps"): one or two late periods
// within eight are flagged, three latch the controller's `overrun` fault; on
// the tick loop a tick during the iteration, or one that passed with none, is
// late, in lockstep a step past its deadline. The deadline's test hook
// (test_step_load) exists only where a board gives it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "firmware_test_support.hpp"
#include "hmcl/safety/supervisor.hpp"

namespace hmcl::firmware::testing {
namespace {

using telemetry::CommandCode;
using telemetry::CommandResult;
namespace status = telemetry::status_bits;
constexpr std::uint16_t kOverrunFault = safety::faults::kOverrun;

static_assert(safety::kOverrunsToLatch == 3 && safety::kOverrunWindowPeriods == 8, "the tests below count three in eight");

// A tick loop whose next `late` iterations overrun (a tick fires during the step).
// (A late iteration leaves its tick pending: the next one runs at once.)
void run_periods(Rig& rig, int periods, bool late) {
  for (int i = 0; i < periods; ++i) {
    rig.script.tick_to_fire_during_step = late ? &rig.tick : nullptr;
    if (!rig.app.poll()) {
      rig.tick.fire();
      ASSERT_TRUE(rig.app.poll());
    }
  }
  rig.script.tick_to_fire_during_step = nullptr;
}

TEST(Application, ThreeLatePeriodsWithinEightLatchTheOverrunFaultTwoDoNot) {
  Rig rig;
  rig.send(CommandCode::start);
  rig.period();
  ASSERT_TRUE(rig.app.running());

  // Two late, six on time, two late...: never three within eight.
  for (int round = 0; round < 3; ++round) {
    run_periods(rig, 2, true);
    run_periods(rig, 6, false);
  }
  EXPECT_EQ(rig.app.counters().overruns, 6u);
  EXPECT_EQ(rig.app.controller_state().latched, 0) << "two late periods within eight are only flagged";
  EXPECT_TRUE(rig.app.running());

  // Two late, five on time, one late: the third within eight.
  run_periods(rig, 2, true);
  run_periods(rig, 5, false);
  EXPECT_EQ(rig.app.controller_state().latched, 0);
  rig.link.clear_sent();
  run_periods(rig, 1, true);
  EXPECT_EQ(rig.app.controller_state().latched, kOverrunFault) << "the third late period within eight latches";
  // On the tick loop a period is known to be late only after its frames are
  // queued (the tick came during them): its own frame says nothing of it
  // (docs/safety.md, "Late steps: which frame says it").
  auto frames = messages_of<telemetry::ValveCommand>(rig.sent_messages());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].status & status::kOverrun, 0);
  EXPECT_EQ(frames[0].fault_code, 0);
  EXPECT_NE(frames[0].status & status::kRunning, 0) << "it drove the valves";
  rig.link.clear_sent();
  run_periods(rig, 1, false);
  EXPECT_FALSE(rig.app.running()) << "the latch ends the run";
  EXPECT_EQ(rig.valves.applied(), boards::stm32f746g_disco::kSafeValveCodes);
  // The next period's frame: the overrun bit of the late one, the fault, the safe state.
  frames = messages_of<telemetry::ValveCommand>(rig.sent_messages());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_NE(frames[0].status & status::kOverrun, 0);
  EXPECT_EQ(frames[0].fault_code & kOverrunFault, kOverrunFault);
  EXPECT_NE(frames[0].status & status::kSafeState, 0);

  // On time again, the latch stays until clear_faults.
  run_periods(rig, 8, false);
  EXPECT_EQ(rig.app.controller_state().latched, kOverrunFault);
  rig.send(CommandCode::clear_faults);
  run_periods(rig, 1, false);
  EXPECT_EQ(rig.app.controller_state().latched, 0);
}

// A loop that alternates a long iteration (the next tick comes during it,
// and the one after passes with no iteration) and a short one feeds the
// watchdog on every short one and is never late three times in a row; the
// missed ticks count, and it latches.
TEST(Application, MissedTicksAreLatePeriodsAndAnAlternatingLoopLatches) {
  Rig rig;
  rig.send(CommandCode::start);
  rig.period();
  ASSERT_TRUE(rig.app.running());
  for (int i = 0; i < 4 && rig.app.controller_state().latched == 0; ++i) {
    rig.tick.fire();
    rig.script.tick_to_fire_during_step = &rig.tick;  // long: a tick during it...
    ASSERT_TRUE(rig.app.poll());
    rig.script.tick_to_fire_during_step = nullptr;
    rig.tick.fire();  // ...and one more before the next iteration: missed
    ASSERT_TRUE(rig.app.poll());
  }
  EXPECT_GT(rig.app.counters().missed_ticks, 0u);
  EXPECT_GT(rig.watchdog.feeds(), 1) << "the short iterations fed the watchdog";
  EXPECT_EQ(rig.app.controller_state().latched, kOverrunFault);
}

TEST(Application, AClearedOverrunFaultLatchesAgainWhileTheLoopIsStillLate) {
  Rig rig;
  run_periods(rig, 3, true);
  ASSERT_EQ(rig.app.controller_state().latched, kOverrunFault);
  rig.send(CommandCode::clear_faults);
  run_periods(rig, 1, true);  // the clear is decoded in this late period, after its step
  ASSERT_EQ(rig.app.controller_state().latched, kOverrunFault) << "still late: latched again at once";
}

// ------------------------------------------------------------------ lockstep

constexpr std::uint32_t kDeadline = 1000;

// The application in lockstep on the fakes, with the test hook the emulated
// board has (or not): its load advances the fake cycle counter, whose reads
// cost nothing, so a step's cycles are its load exactly.
struct LockstepLoadRig : Fakes<ScriptedController> {
  ControllerScript script;
  HostApplication app;
  std::uint32_t next_sequence = 1;

  static ApplicationConfig config(hal::host::FakeCycleCounter& counter, bool with_hook) {
    counter.set_cycles_per_read(0);  // a step's cycles are its load alone
    ApplicationConfig c = rig_config(0);
    c.lockstep = true;
    c.step_deadline_cycles = kDeadline;
    if (with_hook) {
      c.step_load = {[](void* context, std::uint32_t instructions) {
                       auto& fake = *static_cast<hal::host::FakeCycleCounter*>(context);
                       fake.set(fake.now() + instructions);
                     },
                     &counter};
    }
    return c;
  }
  explicit LockstepLoadRig(bool with_hook = true)
      : app(hardware(), ScriptedController::Config{&script}, config(cycles, with_hook)) {
    app.begin();
  }

  telemetry::CommandAck command(CommandCode code, float value) {
    link.inject(command_frame(code, value, next_sequence++));
    app.poll();
    const auto acks = messages_of<telemetry::CommandAck>(decode_all(link.sent_frames()));
    EXPECT_FALSE(acks.empty());
    return acks.empty() ? telemetry::CommandAck{} : acks.back();
  }
  telemetry::ValveCommand period() {
    link.inject(sample_frame(next_sequence++));
    app.poll();
    const auto frames = messages_of<telemetry::ValveCommand>(decode_all(link.sent_frames()));
    EXPECT_FALSE(frames.empty());
    return frames.empty() ? telemetry::ValveCommand{} : frames.back();
  }
};

TEST(Application, ALockstepStepPastItsDeadlineIsLateAndThreeInARowLatch) {
  LockstepLoadRig rig;
  ASSERT_EQ(rig.command(CommandCode::test_step_load, float(kDeadline)).result, CommandResult::ok);
  for (int i = 0; i < 5; ++i) {
    const auto frame = rig.period();
    EXPECT_EQ(frame.step_cycles, kDeadline);
    EXPECT_EQ(frame.status & status::kOverrun, 0) << "a step of exactly the deadline is on time";
  }
  EXPECT_EQ(rig.app.counters().overruns, 0u);

  const auto ack = rig.command(CommandCode::test_step_load, float(kDeadline + 1));
  ASSERT_EQ(ack.result, CommandResult::ok);
  EXPECT_EQ(ack.value, float(kDeadline + 1)) << "the load in effect";
  const auto first = rig.period();
  EXPECT_EQ(first.step_cycles, kDeadline + 1);
  EXPECT_NE(first.status & status::kOverrun, 0) << "the late step's own frame says so";
  EXPECT_EQ(first.fault_code, 0);
  const auto second = rig.period();
  EXPECT_EQ(second.fault_code, 0);
  EXPECT_EQ(rig.app.controller_state().latched, 0) << "two late steps are only flagged";
  // The third late step's own frame says it was late, and what it drove;
  // the latch acts from the next step, whose frame is the first safe one.
  const auto third = rig.period();
  EXPECT_NE(third.status & status::kOverrun, 0);
  EXPECT_EQ(third.fault_code, 0);
  EXPECT_EQ(rig.app.controller_state().latched, kOverrunFault) << "latched after the third";
  const auto after = rig.period();
  EXPECT_EQ(after.fault_code & kOverrunFault, kOverrunFault);
  EXPECT_NE(after.status & status::kSafeState, 0);
  EXPECT_EQ(rig.app.counters().overruns, 4u);
  EXPECT_EQ(rig.watchdog.feeds(), 5) << "a late step does not feed the watchdog";
}

TEST(Application, TheStepLoadTakesItsRangeAndOnlyWhereTheBoardHasTheHook) {
  LockstepLoadRig rig;
  EXPECT_EQ(rig.command(CommandCode::test_step_load, 1.0e6f).result, CommandResult::ok);
  const float refused[] = {-1.0f, std::nextafter(1.0e6f, 2.0e6f), std::numeric_limits<float>::quiet_NaN(),
                           std::numeric_limits<float>::infinity(), 0.5f, 1000.25f};
  for (float value : refused) {
    const auto ack = rig.command(CommandCode::test_step_load, value);
    EXPECT_EQ(ack.result, CommandResult::rejected_out_of_range) << value;
    EXPECT_EQ(ack.value, 1.0e6f) << "the load in effect stays";
  }
  EXPECT_EQ(rig.command(CommandCode::test_step_load, 0.0f).result, CommandResult::ok);
  EXPECT_EQ(rig.period().step_cycles, 0u) << "0 ends the load";

  LockstepLoadRig without_hook{false};
  EXPECT_EQ(without_hook.command(CommandCode::test_step_load, 5000.0f).result, CommandResult::unknown_command);
  EXPECT_EQ(without_hook.period().step_cycles, 0u);
  EXPECT_TRUE(without_hook.script.commands.empty()) << "the hook's command never reaches the controller";
}

}  // namespace
}  // namespace hmcl::firmware::testing
