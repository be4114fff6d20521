// Issue 21 on the emulated board: no configuration leaves a protection
// blind, and the pressure limits trip where the host says they do.
//
// EveryEnabledMask: the pv configuration with each sensors.enabled_mask
// 0..127, uploaded as ConfigChunks. Each refused one must be refused with the
// blob error, field and index worked out here from the protections' channels
// (not read from the validator), the host's validator must agree, and the
// configuration in effect must stay as it was (ConfigAck config_crc, and the
// status word's config_fallback, which the board's built-in default sets);
// 0x7F alone is applied.
//
// LimitsOnEveryChannel: with 0x7F applied, a run is started and each
// channel in turn reads the code just at or below its limit (nothing
// latches), then the first code above it, and later the top rail (both latch
// the channel's overpressure in that very period, and the run ends in the
// safe state); a tank channel's partner is left out of that one sample
// (RestingBench::next_with says why). clear_faults is refused while the reading has been good for
// fewer than max_missing_steps samples, taken once it has.
//
// usage: hmcl-board-protections IMAGE [semihosting|uart]   (gtest flags first)
//        hmcl-board-protections --in-process   (the firmware's Application on
//        the host, for comparison: the same assertions hold there)
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../firmware/config_test_support.hpp"
#include "frame_link.hpp"
#include "hmcl/config/blob_error.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/sim/plant/bench_plant.hpp"
#include "hmcl/sim/drive/lockstep_drive.hpp"
#include "hmcl/sim/plant/sensor_model.hpp"

namespace {

using namespace hmcl;
using firmware::testing::Blob;
using telemetry::CommandCode;
using telemetry::CommandResult;
using telemetry::ConfigResult;
namespace faults = safety::faults;
namespace sb = telemetry::status_bits;

struct TargetChoice {
  std::string image;  // empty: in process
  std::string link;
};
TargetChoice target_choice;

constexpr std::uint8_t kAllChannels = layout::kAllChannelsMask;
// Far beyond any reply's time under QEMU: only a guard against a hang.
constexpr std::chrono::milliseconds kReplyTimeout{10'000};

// The board, one request and its reply at a time (lockstep: nothing comes
// that was not asked for, but for the Hello at boot).
class Board {
 public:
  Board() {
    if (target_choice.image.empty()) {
      link_ = sim::make_in_process_target(firmware::testing::load_named_scenario("pv"));
    } else {
      link_ = qemu_tests::start_board(target_choice.image, target_choice.link);
    }
    reader_ = std::make_unique<qemu_tests::FrameReader>(*link_);
    hello_ = await<telemetry::Hello>("the Hello").first;
    const auto expected_board =
        target_choice.image.empty() ? telemetry::BoardId::host_simulation : telemetry::BoardId::qemu_mps2_an500;
    EXPECT_EQ(hello_.board_id, expected_board) << "the Hello of " << link_->describe();
  }
  const telemetry::Hello& hello() const { return hello_; }

  // Every chunk of `blob` in order; each but the last must be stored, and
  // none may change the configuration in effect. Returns the last ack.
  telemetry::ConfigAck upload(const Blob& blob, std::uint16_t crc_in_effect) {
    for (std::size_t offset = 0;;) {
      const telemetry::ConfigChunk chunk = telemetry::config_chunk_at(blob, offset);
      send(chunk);
      const auto ack = await<telemetry::ConfigAck>("a ConfigAck").first;
      offset += chunk.length;
      if (offset == blob.size()) return ack;
      EXPECT_EQ(ack.result, ConfigResult::chunk_stored) << "chunk at " << chunk.offset;
      EXPECT_EQ(ack.next_offset, offset);
      EXPECT_EQ(ack.config_crc, crc_in_effect) << "chunk at " << chunk.offset;
    }
  }

  telemetry::CommandAck command(CommandCode code, float value = 0.0f) {
    telemetry::Command command{};
    command.command = code;
    command.value = value;
    send(command);
    const auto ack = await<telemetry::CommandAck>("a CommandAck").first;
    EXPECT_EQ(ack.command, code);
    return ack;
  }

  // One control period: the sample, and the ValveCommand that answers it.
  telemetry::ValveCommand period(const sim::AdcSample& sample) {
    telemetry::SensorSample frame{};
    frame.counts = sample.counts;
    frame.channel_valid_mask = sample.valid_mask;
    const std::uint32_t sequence = send(frame);
    const auto [valves, echoed] = await<telemetry::ValveCommand>("a ValveCommand");
    EXPECT_EQ(echoed, sequence) << "the ValveCommand must echo its sample's sequence";
    return valves;
  }

  std::uint32_t decode_errors() const { return reader_->decode_errors(); }

 private:
  template <telemetry::WireMessage M>
  std::uint32_t send(const M& message) {
    std::vector<std::uint8_t> bytes;
    qemu_tests::append_frame(bytes, message, next_sequence_);
    link_->write(bytes);
    return next_sequence_++;
  }

  // The next frame of type Reply and its sequence number; the link's
  // counters (a ping's) may come in between, anything else may not.
  template <class Reply>
  std::pair<Reply, std::uint32_t> await(const char* what) {
    for (;;) {
      const auto message = reader_->next(kReplyTimeout);
      if (!message) throw std::runtime_error(std::string("no ") + what + " from " + link_->describe());
      if (const auto* reply = message->get_if<Reply>()) return {*reply, message->sequence};
      if (message->get_if<telemetry::LinkStatus>() || message->get_if<telemetry::Telemetry>()) continue;
      throw std::runtime_error(std::string("waiting for ") + what + ", got another frame");
    }
  }

  std::unique_ptr<sim::ByteLink> link_;
  std::unique_ptr<qemu_tests::FrameReader> reader_;
  telemetry::Hello hello_{};
  std::uint32_t next_sequence_ = 1;
};

// What the board must answer to a configuration with `mask`, from the
// protections' channels as issue 21 states them: the tank overpressure
// check reads channels 1-6 and comes first, then P1's supply check; the
// others read no channel those two do not. 0 is outside the field's range.
config::DecodeError expected_refusal(std::uint8_t mask) {
  const auto refusal = [](config::BlobError error, int index) {
    return config::DecodeError{error, config::Field::sensors_enabled_mask, static_cast<std::uint8_t>(index)};
  };
  if (mask == 0) return refusal(config::BlobError::out_of_range, 0);
  for (int tank_channel = 1; tank_channel <= 6; ++tank_channel) {
    if (((mask >> tank_channel) & 1u) == 0) return refusal(config::BlobError::blinds_tank_overpressure, tank_channel);
  }
  if ((mask & 1u) == 0) return refusal(config::BlobError::blinds_supply_overpressure, 0);
  return {};
}

// The pv bench at rest, read by its transducers (their noise moves every
// code, so no channel looks frozen over the many samples below).
class RestingBench {
 public:
  RestingBench()
      : scenario_(firmware::testing::load_named_scenario("pv")),
        sensors_(scenario_.sensors, scenario_.bench.atmospheric_pressure_pa, scenario_.seed) {
    const sim::BenchPlant plant(scenario_.plant_bench(), scenario_.plant, scenario_.initial_state());
    pressures_ = plant.pressures();
  }
  sim::AdcSample next() { return sensors_.sample(pressures_, double(samples_++) * scenario_.control_period_s); }
  // Channel `channel` at `code`. A tank channel's partner (the same tank's
  // gas or bottom) is not converted in that sample: one tank channel at
  // 250 mmHg over a resting partner is a head of litres of liquid, which the
  // liquid balance latches (liquid_imbalance) in that same step; without
  // the head it has nothing to judge, and the pressure check stands alone.
  sim::AdcSample next_with(int channel, std::uint16_t code) {
    sim::AdcSample sample = next();
    sample.counts[static_cast<std::size_t>(channel)] = code;
    if (channel != layout::kBalancePressure) {
      const int partner = channel % 2 == 1 ? channel + 1 : channel - 1;  // (1,2) LV, (3,4) AO, (5,6) LA
      sample.valid_mask = static_cast<std::uint8_t>(sample.valid_mask & ~(1u << partner));
    }
    return sample;
  }

 private:
  sim::Scenario scenario_;
  sim::SensorModel sensors_;
  model::BenchPressures<double> pressures_;
  long samples_ = 0;
};

TEST(BoardProtections, EveryEnabledMask) {
  Board board;
  RestingBench bench;
  // The emulated board boots on its built-in default (pv's blob, so its CRC
  // is the one 0x7F gives): config_fallback in every status word until an
  // upload is applied. A refused one must leave that too.
  std::uint16_t crc_in_effect = board.hello().config_crc;
  std::uint16_t fallback_in_effect = board.period(bench.next()).status & sb::kConfigFallback;
  const bool emulated = !target_choice.image.empty();
  if (emulated) {
    EXPECT_EQ(fallback_in_effect, sb::kConfigFallback);
  }
  int refused = 0, applied = 0;
  for (unsigned m = 0; m <= kAllChannels; ++m) {
    SCOPED_TRACE("sensors.enabled_mask 0x" + std::to_string(m));
    const auto mask = static_cast<std::uint8_t>(m);
    config::Config c = firmware::testing::pv_config();
    c.sensors.enabled_mask = mask;
    const Blob blob = firmware::testing::encode_blob_unchecked(c);
    const config::DecodeError expected = expected_refusal(mask);
    EXPECT_EQ(firmware::testing::decode_error_of(blob), expected) << "the host's validator";

    const telemetry::ConfigAck ack = board.upload(blob, crc_in_effect);
    EXPECT_EQ(ack.next_offset, 0u);
    if (expected.ok()) {
      ++applied;
      EXPECT_EQ(ack.result, ConfigResult::applied);
      EXPECT_EQ(ack.blob_error, 0u);
      Blob reencoded(config::kBlobSize);
      crc_in_effect = config::encode(c, reencoded).crc;  // the CRC of the valid blob
      EXPECT_EQ(ack.config_crc, crc_in_effect);
      fallback_in_effect = 0;
    } else {
      ++refused;
      EXPECT_EQ(ack.result, ConfigResult::rejected_invalid_blob);
      EXPECT_EQ(ack.blob_error, static_cast<std::uint8_t>(expected.error))
          << "board: " << config::to_string(static_cast<config::BlobError>(ack.blob_error))
          << ", expected: " << config::to_string(expected.error);
      EXPECT_EQ(ack.field, static_cast<std::uint8_t>(expected.field));
      EXPECT_EQ(ack.index, expected.index);
      EXPECT_EQ(ack.config_crc, crc_in_effect) << "a refused configuration changed the one in effect";
    }
    EXPECT_EQ(board.period(bench.next()).status & sb::kConfigFallback, fallback_in_effect);
  }
  EXPECT_EQ(refused, 127);
  EXPECT_EQ(applied, 1);
  // A refusal after the valid one leaves the valid one in effect too.
  config::Config without_la = firmware::testing::pv_config();
  without_la.sensors.enabled_mask = 0x3F;
  const auto ack = board.upload(firmware::testing::encode_blob_unchecked(without_la), crc_in_effect);
  EXPECT_EQ(ack.result, ConfigResult::rejected_invalid_blob);
  EXPECT_EQ(ack.blob_error, static_cast<std::uint8_t>(config::BlobError::blinds_tank_overpressure));
  EXPECT_EQ(ack.index, 6u);
  EXPECT_EQ(ack.config_crc, crc_in_effect);
  EXPECT_EQ(board.decode_errors(), 0u);
}

// The board's line (boards/qemu-mps2-an500): code 0 reads -20 mmHg, each
// code 320/4095 mmHg more. The highest code at or below `limit_mmhg`.
constexpr double kLineOffsetMmhg = -20.0, kLineSpanMmhg = 320.0, kTopCode = 4095.0;
std::uint16_t highest_code_within(double limit_mmhg) {
  return static_cast<std::uint16_t>(std::floor((limit_mmhg - kLineOffsetMmhg) / kLineSpanMmhg * kTopCode));
}
double reading_mmhg(std::uint16_t code) { return kLineOffsetMmhg + kLineSpanMmhg * code / kTopCode; }

constexpr std::uint16_t kRunState = sb::kRunning | sb::kSafeState | sb::kFaultLatched;

// One channel's over-limit reading, from a run: it latches `fault` at once
// and stops the run; clear_faults keeps it until `clear_run` good samples.
void expect_trip_and_clear(Board& board, RestingBench& bench, int channel, std::uint16_t code, std::uint16_t fault,
                           unsigned clear_run) {
  SCOPED_TRACE("code " + std::to_string(code));
  ASSERT_EQ(board.command(CommandCode::start).result, CommandResult::ok);
  auto valves = board.period(bench.next());
  EXPECT_EQ(valves.fault_code, 0u);
  EXPECT_EQ(valves.status & kRunState, sb::kRunning);

  valves = board.period(bench.next_with(channel, code));
  EXPECT_EQ(valves.fault_code, fault) << "latched in the period of the reading";
  EXPECT_EQ(valves.status & kRunState, sb::kSafeState | sb::kFaultLatched);

  auto cleared = board.command(CommandCode::clear_faults);
  EXPECT_EQ(cleared.result, CommandResult::rejected_cause_persists);
  EXPECT_EQ(cleared.value, float(fault));
  for (unsigned k = 1; k < clear_run; ++k) {
    valves = board.period(bench.next());
    EXPECT_EQ(valves.fault_code, fault);
    EXPECT_EQ(valves.status & kRunState, sb::kSafeState | sb::kFaultLatched);
  }
  cleared = board.command(CommandCode::clear_faults);
  EXPECT_EQ(cleared.result, CommandResult::rejected_cause_persists) << "after " << clear_run - 1 << " good samples";
  (void)board.period(bench.next());
  cleared = board.command(CommandCode::clear_faults);
  EXPECT_EQ(cleared.result, CommandResult::ok) << "after " << clear_run << " good samples";
  EXPECT_EQ(cleared.value, 0.0f);
  valves = board.period(bench.next());
  EXPECT_EQ(valves.fault_code, 0u);
  EXPECT_EQ(valves.status & kRunState, sb::kSafeState) << "cleared, but not running until a start";
}

TEST(BoardProtections, LimitsOnEveryChannel) {
  const config::Config pv = firmware::testing::pv_config();
  ASSERT_EQ(pv.sensors.enabled_mask, kAllChannels);
  ASSERT_EQ(pv.safety.max_missing_steps, 20u);
  const double tank_limit_mmhg = 250.0, supply_limit_mmhg = 280.0;  // pv's defaults
  EXPECT_NEAR(pv.safety.max_tank_gauge_pa, tank_limit_mmhg * 133.322387, 0.01);
  EXPECT_NEAR(pv.safety.max_balance_gauge_pa, supply_limit_mmhg * 133.322387, 0.01);
  // The codes either side of each limit, from the line alone.
  const std::uint16_t tank_code = highest_code_within(tank_limit_mmhg);
  const std::uint16_t supply_code = highest_code_within(supply_limit_mmhg);
  ASSERT_EQ(tank_code, 3455u);  // 249.99 mmHg; 3456 reads 250.07
  ASSERT_EQ(supply_code, 3839u);  // 279.99 mmHg; 3840 reads 280.08
  ASSERT_LE(reading_mmhg(tank_code), tank_limit_mmhg);
  ASSERT_GT(reading_mmhg(tank_code + 1), tank_limit_mmhg);
  ASSERT_LE(reading_mmhg(supply_code), supply_limit_mmhg);
  ASSERT_GT(reading_mmhg(supply_code + 1), supply_limit_mmhg);

  Board board;
  const auto ack = board.upload(firmware::testing::encode_blob(pv), board.hello().config_crc);
  ASSERT_EQ(ack.result, ConfigResult::applied);
  RestingBench bench;
  // The first sample starts the estimator; a start is taken after it.
  auto valves = board.period(bench.next());
  ASSERT_EQ(valves.fault_code, 0u) << "the bench at rest must latch nothing";

  for (int channel = 0; channel < 7; ++channel) {
    SCOPED_TRACE("channel " + std::to_string(channel));
    const bool supply = channel == 0;
    const std::uint16_t within = supply ? supply_code : tank_code;
    const std::uint16_t fault = supply ? faults::kSupplyOverpressure : faults::kOverpressure;

    ASSERT_EQ(board.command(CommandCode::start).result, CommandResult::ok);
    valves = board.period(bench.next_with(channel, within));
    EXPECT_EQ(valves.fault_code, 0u) << "at the limit nothing latches";
    EXPECT_EQ(valves.status & kRunState, sb::kRunning);
    ASSERT_EQ(board.command(CommandCode::stop).result, CommandResult::ok);

    expect_trip_and_clear(board, bench, channel, static_cast<std::uint16_t>(within + 1), fault,
                          pv.safety.max_missing_steps);
    expect_trip_and_clear(board, bench, channel, 4095, fault, pv.safety.max_missing_steps);
  }
  EXPECT_EQ(board.decode_errors(), 0u);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  const std::string first = argc > 1 ? argv[1] : "";
  if (argc < 2 || argc > 3 || (first == "--in-process" && argc != 2)) {
    std::fprintf(stderr, "usage: hmcl-board-protections IMAGE [semihosting|uart] | --in-process\n");
    return 2;
  }
  if (first != "--in-process") target_choice = {first, argc == 3 ? argv[2] : ""};
  return RUN_ALL_TESTS();
}
