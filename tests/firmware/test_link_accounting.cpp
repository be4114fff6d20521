// The link never loses a reply silently (docs/formats.md, "Flow control and
// accounting"): the application stops decoding while a reply could not be
// queued, every frame it drops is counted in LinkStatus, and the sequence
// numbers count frames, so a gap is exactly the frames dropped.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "firmware_test_support.hpp"

namespace hmcl::firmware::testing {
namespace {

using telemetry::CommandCode;

// Own-numbered frames: every frame but a ValveCommand echoing a sample.
std::uint32_t sequence_gaps(const std::vector<telemetry::Message>& messages, bool skip_valve_commands) {
  std::uint32_t gaps = 0;
  bool first = true;
  std::uint32_t previous = 0;
  for (const auto& message : messages) {
    if (skip_valve_commands && message.get_if<telemetry::ValveCommand>() != nullptr) continue;
    if (!first) {
      EXPECT_NE(message.sequence, previous) << "a number is never used twice";
      gaps += message.sequence - previous - 1;
    }
    previous = message.sequence;
    first = false;
  }
  return gaps;
}

std::vector<std::uint8_t> chunk_frame(std::uint16_t offset) {
  std::array<std::uint8_t, telemetry::kMaxFrameSize> buffer{};
  telemetry::ConfigChunk chunk{};
  chunk.total_length = static_cast<std::uint16_t>(config::kBlobSize);
  chunk.offset = offset;
  chunk.length = 45;
  const auto result = telemetry::encode(chunk, 7, buffer);
  return {buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(result.size)};
}

TEST(LinkAccounting, AFullAckQueuePausesDecodingInsteadOfDroppingAnAck) {
  // Four commands fit the ack queue: all four are decoded in one period.
  Rig four;
  for (int i = 0; i < 4; ++i) four.send(CommandCode::ping, static_cast<float>(i));
  four.period();
  EXPECT_EQ(four.app.counters().commands_received, 4u);
  // A fifth waits (its delimiter is not decoded) until the queue has room.
  Rig five;
  for (int i = 0; i < 5; ++i) five.send(CommandCode::ping, static_cast<float>(i));
  five.period();
  EXPECT_EQ(five.app.counters().commands_received, 4u);
  five.period();
  EXPECT_EQ(five.app.counters().commands_received, 5u);
  EXPECT_EQ(five.app.counters().acks_dropped, 0u);
}

TEST(LinkAccounting, AFloodOfCommandsGetsEveryAckInOrder) {
  Rig rig;
  constexpr int kCommands = 300;
  for (int i = 0; i < kCommands; ++i) rig.send(CommandCode::ping, static_cast<float>(i));
  for (int period = 0; period < 200 && rig.app.counters().commands_received < kCommands; ++period) rig.period();
  rig.period();
  rig.period();
  const auto messages = rig.sent_messages();
  const auto acks = messages_of<telemetry::CommandAck>(messages);
  ASSERT_EQ(acks.size(), static_cast<std::size_t>(kCommands));
  for (int i = 0; i < kCommands; ++i) EXPECT_EQ(acks[static_cast<std::size_t>(i)].value, static_cast<float>(i));
  EXPECT_EQ(rig.app.counters().acks_dropped, 0u);
  EXPECT_EQ(sequence_gaps(messages, false), 0u);
  // Every ping's ack is followed by a LinkStatus.
  const auto statuses = messages_of<telemetry::LinkStatus>(messages);
  ASSERT_FALSE(statuses.empty());
  EXPECT_EQ(statuses.back().commands_received, static_cast<std::uint32_t>(kCommands));
  EXPECT_EQ(statuses.back().command_acks_dropped, 0u);
}

TEST(LinkAccounting, BackToBackChunksWaitForTheirAckInsteadOfReplacingIt) {
  Rig rig;
  for (std::uint16_t i = 0; i < 5; ++i) rig.link.inject(chunk_frame(static_cast<std::uint16_t>(45 * i)));
  for (int period = 0; period < 10; ++period) rig.period();
  EXPECT_EQ(rig.app.counters().config_chunks_received, 5u);
  EXPECT_EQ(rig.app.counters().config_acks_dropped, 0u);
  EXPECT_EQ(messages_of<telemetry::ConfigAck>(rig.sent_messages()).size(), 5u);
}

TEST(LinkAccounting, DroppedFramesAreCountedAndEqualTheSequenceGaps) {
  Rig rig{5};
  for (int i = 0; i < 3; ++i) rig.period();
  rig.link.set_transmitter_busy(true);
  rig.send(CommandCode::ping, 7.0f);  // its ack (and LinkStatus) must wait, not vanish
  for (int i = 0; i < 12; ++i) rig.period();
  rig.link.set_transmitter_busy(false);
  for (int i = 0; i < 8; ++i) rig.period();
  const auto& counters = rig.app.counters();
  EXPECT_EQ(counters.valve_commands_dropped, 12u);
  EXPECT_EQ(counters.telemetry_dropped, 3u) << "periods 5, 10 and 15 fell in the busy stretch (4..15)";
  EXPECT_EQ(counters.frames_dropped, 15u);
  const auto messages = rig.sent_messages();
  EXPECT_EQ(sequence_gaps(messages, false), counters.valve_commands_dropped + counters.telemetry_dropped)
      << "a gap in the numbers is exactly the frames dropped (the ack took its number when sent)";
  ASSERT_EQ(messages_of<telemetry::CommandAck>(messages).size(), 1u);
  const auto statuses = messages_of<telemetry::LinkStatus>(messages);
  ASSERT_FALSE(statuses.empty());
  EXPECT_EQ(statuses.back().valve_commands_dropped, 12u);
  EXPECT_EQ(statuses.back().telemetry_dropped, 3u);
}

TEST(LinkAccounting, ALinkStatusGoesWithEveryTelemetry) {
  Rig rig{10};
  for (int i = 0; i < 30; ++i) rig.period();
  const auto messages = rig.sent_messages();
  EXPECT_EQ(messages_of<telemetry::Telemetry>(messages).size(), 3u);
  EXPECT_EQ(messages_of<telemetry::LinkStatus>(messages).size(), 3u);
}

TEST(LinkAccounting, LinkStatusReportsReceiveErrorsAndLostBytes) {
  Rig rig;
  rig.link.inject_overrun(3);
  const std::vector<std::uint8_t> broken{0x05, 0x01, 0x02, 0x00};  // a frame cut short
  rig.link.inject(broken);
  rig.send(CommandCode::ping, 1.0f);
  rig.period();
  rig.period();
  const auto statuses = messages_of<telemetry::LinkStatus>(rig.sent_messages());
  ASSERT_EQ(statuses.size(), 1u);
  EXPECT_EQ(statuses[0].receive_bytes_lost, 3u);
  EXPECT_EQ(statuses[0].frame_errors, 1u);
  EXPECT_EQ(statuses[0].frames_received, 1u);
}

// A link with a transmit buffer of `capacity` bytes that the test drains,
// as the QEMU board's UART ring is drained by its interrupt.
class RoomLimitedLink {
 public:
  explicit RoomLimitedLink(std::size_t capacity) : capacity_(capacity) {}
  bool try_send(std::span<const std::uint8_t> frame) {
    if (frame.size() > transmit_room()) return false;
    queued_ += frame.size();
    return inner_.try_send(frame);
  }
  std::size_t receive(std::span<std::uint8_t> buffer) { return inner_.receive(buffer); }
  std::uint32_t receive_overruns() const { return inner_.receive_overruns(); }
  std::size_t transmit_room() const { return capacity_ - queued_; }

  void drain() { queued_ = 0; }
  hal::host::FakeSerialLink& inner() { return inner_; }

 private:
  std::size_t capacity_;
  std::size_t queued_ = 0;
  hal::host::FakeSerialLink inner_;
};
static_assert(hal::ReportsTransmitRoom<RoomLimitedLink>);

using LockstepApp = Application<hal::host::FakePressureAdc, hal::host::FakeValveDriver, hal::host::FakeControlTick,
                                RoomLimitedLink, hal::host::FakeWatchdog, hal::host::FakeCycleCounter,
                                ScriptedController>;

struct LockstepRig {
  hal::host::FakePressureAdc adc;
  hal::host::FakeValveDriver valves{boards::stm32f746g_disco::kSafeValveCodes};
  hal::host::FakeControlTick tick;
  RoomLimitedLink link;
  hal::host::FakeWatchdog watchdog;
  hal::host::FakeCycleCounter cycles{1234};
  ControllerScript script;
  LockstepApp app;

  static ApplicationConfig lockstep_config() {
    ApplicationConfig c = rig_config(0);
    c.lockstep = true;
    return c;
  }
  explicit LockstepRig(std::size_t capacity)
      : link(capacity),
        app(LockstepApp::Hardware{adc, valves, tick, link, watchdog, cycles}, ScriptedController::Config{&script},
            lockstep_config()) {
    app.begin();
  }
};

TEST(LinkAccounting, LockstepStopsReadingWhileTheLinkCannotTakeAReply) {
  // Room for exactly one worst-case batch: one sample is answered, then the
  // application waits for the link to drain before it decodes the next.
  LockstepRig rig{LockstepApp::kMaxBatchSize + 60 + 19};  // + the Hello and the delimiter at begin()
  constexpr std::uint32_t kSamples = 200;
  for (std::uint32_t i = 0; i < kSamples; ++i) rig.link.inner().inject(sample_frame(1000 + i));
  for (std::uint32_t i = 0; i < kSamples; ++i) rig.link.inner().inject(command_frame(CommandCode::ping, 1.0f));
  int rounds = 0;
  while ((rig.app.counters().samples_received < kSamples || rig.app.counters().commands_received < kSamples) &&
         rounds < 10'000) {
    rig.app.poll();
    rig.link.drain();
    ++rounds;
  }
  rig.app.poll();
  const auto messages = decode_all(rig.link.inner().sent_frames());
  std::vector<std::uint32_t> answered;
  for (const auto& message : messages)
    if (message.get_if<telemetry::ValveCommand>() != nullptr) answered.push_back(message.sequence);
  ASSERT_EQ(answered.size(), kSamples) << "every sample answered: no step lost";
  for (std::uint32_t i = 0; i < kSamples; ++i) EXPECT_EQ(answered[i], 1000 + i);
  EXPECT_EQ(messages_of<telemetry::CommandAck>(messages).size(), kSamples);
  EXPECT_EQ(rig.app.counters().valve_commands_dropped, 0u);
  EXPECT_EQ(rig.app.counters().acks_dropped, 0u);
  EXPECT_EQ(sequence_gaps(messages, true), 0u);
  EXPECT_GT(rounds, 100) << "the replies were paced by the link, not pushed past it";
}

TEST(LinkAccounting, LockstepDecodesARequestOnlyWithRoomForAWholeBatch) {
  // Room for one batch exactly: after the Hello (and the boot delimiter)
  // there is less, and the sample waits; once drained there is exactly
  // enough, and it runs.
  LockstepRig rig{LockstepApp::kMaxBatchSize};
  rig.app.poll();  // sends the Hello
  rig.link.inner().inject(sample_frame(5));
  rig.app.poll();
  EXPECT_LT(rig.link.transmit_room(), LockstepApp::kMaxBatchSize);
  EXPECT_EQ(rig.app.counters().samples_received, 0u) << "paused: no room for the reply";
  rig.link.drain();
  EXPECT_EQ(rig.link.transmit_room(), LockstepApp::kMaxBatchSize);
  rig.app.poll();
  EXPECT_EQ(rig.app.counters().samples_received, 1u);
  EXPECT_EQ(rig.app.counters().valve_commands_dropped, 0u);
  const auto valve_commands = messages_of<telemetry::ValveCommand>(decode_all(rig.link.inner().sent_frames()));
  EXPECT_EQ(valve_commands.size(), 1u);
}

}  // namespace
}  // namespace hmcl::firmware::testing
