#include "hmcl/telemetry/stream_decoder.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "telemetry_test_support.hpp"

namespace hmcl::telemetry {
namespace {

using test::Bytes;

// Feeds bytes and records what came out, checking on the way that the
// decoder's counters agree with the events it returned.
struct Receiver {
  StreamDecoder decoder;
  std::vector<Message> messages;
  std::vector<FrameError> errors;
  std::array<std::uint32_t, kFrameErrorCount> errors_by_kind{};

  void feed(std::span<const std::uint8_t> bytes) {
    for (const std::uint8_t byte : bytes) {
      const StreamEvent event = decoder.push(byte);
      switch (event.kind) {
        case StreamEventKind::nothing_yet:
          ASSERT_EQ(event.error, FrameError::none);
          break;
        case StreamEventKind::message:
          ASSERT_EQ(event.error, FrameError::none);
          messages.push_back(decoder.message());
          break;
        case StreamEventKind::error:
          ASSERT_NE(event.error, FrameError::none);
          errors.push_back(event.error);
          ++errors_by_kind[static_cast<std::size_t>(event.error)];
          break;
      }
    }
  }

  void expect_counters_match_events() const {
    const StreamCounters& c = decoder.counters();
    EXPECT_EQ(c.good_frames, messages.size());
    EXPECT_EQ(c.total_errors(), errors.size());
    for (std::size_t kind = 0; kind < kFrameErrorCount; ++kind) {
      EXPECT_EQ(c.errors[kind], errors_by_kind[kind]) << to_string(static_cast<FrameError>(kind));
    }
    EXPECT_EQ(c.error_count(FrameError::none), 0u);
  }
};

void append(Bytes& stream, const Bytes& more) { stream.insert(stream.end(), more.begin(), more.end()); }

TEST(StreamDecoder, DeliversAFrameOnlyAtItsDelimiter) {
  const Bytes frame = test::wire_frame(Command{CommandCode::start, 0.0f}, 5);
  StreamDecoder decoder;
  for (std::size_t i = 0; i + 1 < frame.size(); ++i) {
    ASSERT_EQ(decoder.push(frame[i]).kind, StreamEventKind::nothing_yet) << "byte " << i;
  }
  const StreamEvent last = decoder.push(frame.back());
  ASSERT_TRUE(last.has_message());
  EXPECT_EQ(decoder.message().type, MessageType::command);
  EXPECT_EQ(decoder.message().sequence, 5u);
  EXPECT_EQ(decoder.message().get_if<Command>()->command, CommandCode::start);
  EXPECT_EQ(decoder.counters().good_frames, 1u);
  EXPECT_EQ(decoder.counters().bytes_received, frame.size());
  EXPECT_EQ(decoder.counters().total_errors(), 0u);
}

TEST(StreamDecoder, BackToBackFramesOfEveryType) {
  test::TestRng rng{42};
  std::vector<Message> sent;
  Bytes stream;
  for (int i = 0; i < 500; ++i) {
    sent.push_back(test::random_any_message(rng));
    append(stream, test::wire_frame(sent.back()));
  }
  Receiver rx;
  rx.feed(stream);
  ASSERT_EQ(rx.messages.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) ASSERT_TRUE(test::identical(rx.messages[i], sent[i])) << i;
  EXPECT_TRUE(rx.errors.empty());
  rx.expect_counters_match_events();
}

TEST(StreamDecoder, EmptyFramesAreReportedAndHarmless) {
  Receiver rx;
  rx.feed(Bytes{0x00, 0x00, 0x00});
  EXPECT_EQ(rx.errors, std::vector<FrameError>(3, FrameError::empty_frame));
  rx.feed(test::wire_frame(Hello{}, 1));
  EXPECT_EQ(rx.messages.size(), 1u);
  rx.expect_counters_match_events();
}

TEST(StreamDecoder, OversizeFrameIsReportedOnceThenResynchronises) {
  Receiver rx;
  const Bytes long_run(1000, 0x11);  // no delimiter for far longer than any frame
  rx.feed(std::span(long_run).first(kMaxStuffedFrameSize));
  EXPECT_TRUE(rx.errors.empty()) << "a run as long as the largest frame is still a candidate";
  rx.feed(std::span(long_run).subspan(kMaxStuffedFrameSize, 1));
  EXPECT_EQ(rx.errors, (std::vector<FrameError>{FrameError::frame_too_long})) << "reported at the first byte too many";
  rx.feed(std::span(long_run).subspan(kMaxStuffedFrameSize + 1));
  EXPECT_EQ(rx.errors.size(), 1u) << "reported once, not once per byte";

  const Bytes good = test::wire_frame(Command{CommandCode::ping, 3.0f}, 8);
  rx.feed(good);  // its bytes are still dropped: no delimiter has ended the run yet
  EXPECT_TRUE(rx.messages.empty());
  rx.feed(good);  // after the delimiter the receiver is back in step
  ASSERT_EQ(rx.messages.size(), 1u);
  EXPECT_EQ(rx.messages[0].get_if<Command>()->value, 3.0f);
  EXPECT_EQ(rx.errors.size(), 1u);
  rx.expect_counters_match_events();
}

TEST(StreamDecoder, RejectedIntactFramesDoNotDisturbTheNext) {
  Receiver rx;
  Bytes stream;
  const auto next_version = static_cast<std::uint8_t>(kProtocolVersion + 1);
  append(stream, test::seal(test::header(next_version, 0x04, 1)));  // wrong version (with any payload)
  Bytes v_next = test::header(next_version, 0x04, 1);
  v_next.insert(v_next.end(), 5, 0x01);
  append(stream, test::seal(v_next));
  Bytes unknown = test::header(kProtocolVersion, 0x0C, 2);
  unknown.insert(unknown.end(), 5, 0x01);
  append(stream, test::seal(unknown));
  Bytes short_command = test::header(kProtocolVersion, 0x04, 3);
  short_command.insert(short_command.end(), 4, 0x01);
  append(stream, test::seal(short_command));
  append(stream, test::wire_frame(Command{CommandCode::stop, 0.0f}, 4));
  rx.feed(stream);
  EXPECT_EQ(rx.errors, (std::vector<FrameError>{FrameError::unsupported_version, FrameError::unsupported_version,
                                                FrameError::unknown_type, FrameError::bad_length_for_type}));
  ASSERT_EQ(rx.messages.size(), 1u);
  EXPECT_EQ(rx.messages[0].sequence, 4u);
  rx.expect_counters_match_events();
}

TEST(StreamDecoder, ErrorsDoNotOverwriteTheLastMessage) {
  StreamDecoder decoder;
  for (const std::uint8_t b : test::wire_frame(Command{CommandCode::ping, 9.0f}, 77)) (void)decoder.push(b);
  for (const std::uint8_t b : Bytes{0x05, 0x11, 0x00}) (void)decoder.push(b);
  EXPECT_EQ(decoder.counters().total_errors(), 1u);
  EXPECT_EQ(decoder.message().sequence, 77u);
}

TEST(StreamDecoder, ResetDropsAPartialFrame) {
  const Bytes frame = test::wire_frame(Hello{}, 3);
  Receiver rx;
  rx.feed(std::span(frame).first(5));
  rx.decoder.reset();
  rx.feed(frame);
  EXPECT_EQ(rx.messages.size(), 1u);
  EXPECT_TRUE(rx.errors.empty());
}

// Every single-bit flip of a frame in a stream is rejected, no wrong message
// is ever delivered, and the next frame arrives unless the flip hit the
// delimiter (which merges the two frames; that pair is lost).
TEST(StreamDecoder, BitFlipsInAStreamNeverDeliverAWrongMessage) {
  test::TestRng rng{2024};
  for (int trial = 0; trial < 30; ++trial) {
    const Message damaged_message = test::random_any_message(rng);
    const Message next = test::random_any_message(rng);
    const Bytes frame = test::wire_frame(damaged_message);
    const Bytes next_frame = test::wire_frame(next);
    for (std::size_t bit = 0; bit < frame.size() * 8; ++bit) {
      Bytes stream = frame;
      stream[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
      append(stream, next_frame);
      Receiver rx;
      rx.feed(stream);
      const bool delimiter_hit = bit / 8 == frame.size() - 1;
      ASSERT_GE(rx.errors.size(), 1u) << "bit " << bit;
      if (delimiter_hit) {
        ASSERT_TRUE(rx.messages.empty()) << "bit " << bit;
      } else {
        ASSERT_EQ(rx.messages.size(), 1u) << "bit " << bit;
        ASSERT_TRUE(test::identical(rx.messages[0], next)) << "bit " << bit;
      }
      rx.expect_counters_match_events();
    }
  }
}

// Megabytes of random bytes (zeros included) in bursts between valid frames.
// A frame survives exactly when a 0x00 precedes it (stream start, the
// previous frame's delimiter, or a garbage burst that happens to end in 0x00);
// a frame glued to the end of a burst is lost with it. Nothing else is lost,
// nothing false is accepted, and every delimiter is accounted for once.
void run_garbage_test(bool delimiter_before_each_frame, std::uint32_t seed) {
  test::TestRng rng{seed};
  Bytes stream;
  std::vector<Message> sent;
  std::vector<bool> should_survive;
  constexpr std::size_t kGarbageBytes = 3u << 20;
  std::size_t garbage_written = 0;
  while (garbage_written < kGarbageBytes) {
    const std::uint32_t burst = rng.below(3) == 0 ? 0 : rng.below(4096);  // some frames follow frames
    for (std::uint32_t i = 0; i < burst; ++i) stream.push_back(rng.u8());
    garbage_written += burst;
    if (delimiter_before_each_frame) stream.push_back(0x00);
    const std::uint32_t frames = 1 + rng.below(3);
    for (std::uint32_t f = 0; f < frames; ++f) {
      should_survive.push_back(stream.empty() || stream.back() == 0x00);
      sent.push_back(test::random_any_message(rng));
      append(stream, test::wire_frame(sent.back()));
    }
  }

  Receiver rx;
  rx.feed(stream);

  std::vector<const Message*> expected;
  for (std::size_t i = 0; i < sent.size(); ++i) if (should_survive[i]) expected.push_back(&sent[i]);
  ASSERT_EQ(rx.messages.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_TRUE(test::identical(rx.messages[i], *expected[i])) << "recovered frame " << i;
  }
  if (delimiter_before_each_frame) {
    EXPECT_EQ(rx.messages.size(), sent.size());
  } else {
    EXPECT_LT(rx.messages.size(), sent.size()) << "some frames were glued to garbage";
  }
  EXPECT_GT(rx.errors.size(), 1000u) << "the garbage was noticed";

  const StreamCounters& c = rx.decoder.counters();
  EXPECT_EQ(c.bytes_received, stream.size());
  EXPECT_GT(c.error_count(FrameError::frame_too_long), 0u);
  EXPECT_GT(c.error_count(FrameError::cobs_error), 0u);
  EXPECT_GT(c.error_count(FrameError::empty_frame), 0u);
  const auto delimiters = static_cast<std::uint32_t>(std::count(stream.begin(), stream.end(), 0x00));
  EXPECT_EQ(c.good_frames + c.total_errors(), delimiters) << "each 0x00 closes exactly one good or bad frame";
  rx.expect_counters_match_events();
}

TEST(StreamDecoder, RecoversEveryFrameAfterGarbageWhenADelimiterPrecedesIt) {
  run_garbage_test(/*delimiter_before_each_frame=*/true, 0xBADC0DEu);
}

TEST(StreamDecoder, LosesOnlyTheFrameGluedToGarbage) {
  run_garbage_test(/*delimiter_before_each_frame=*/false, 0xDEADBEEu);
}

TEST(StreamDecoder, AllZeroAndZeroFreeNoise) {
  Receiver rx;
  rx.feed(Bytes(10000, 0x00));
  EXPECT_EQ(rx.decoder.counters().error_count(FrameError::empty_frame), 10000u);
  rx.feed(Bytes(100000, 0xFF));
  EXPECT_EQ(rx.decoder.counters().error_count(FrameError::frame_too_long), 1u);
  rx.feed(Bytes{0x00});
  rx.feed(test::wire_frame(ValveCommand{}, 1));
  EXPECT_EQ(rx.messages.size(), 1u);
  rx.expect_counters_match_events();
}

}  // namespace
}  // namespace hmcl::telemetry
