// The application with the core controller on the host fakes, booted the
// way main.cpp boots the board: configuration from the slots or the default
// blob, uploads over the link (ConfigChunk / ConfigAck), and the lockout
// when no configuration is valid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "config_test_support.hpp"
#include "firmware/boot_configuration.hpp"
#include "firmware/core_controller.hpp"
#include "firmware_test_support.hpp"
#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/boards/stm32f746g_disco/default_config_blob.hpp"

namespace hmcl::firmware::testing {
namespace {

namespace board = boards::stm32f746g_disco;
namespace status = telemetry::status_bits;
using telemetry::CommandCode;
using telemetry::CommandResult;
using telemetry::ConfigResult;

// Counts of the pv scenario's initial pressures (gauge mmHg / 300 × 4095):
// a sample the estimator initialises on without faults.
constexpr hal::PressureCounts kRestingCounts{2184, 109, 169, 955, 1016, 246, 296};

ApplicationConfig board_application_config() {
  ApplicationConfig c = rig_config(10);
  c.board_constraints = board::kConfigConstraints;
  return c;
}

struct CoreRig : Fakes<CoreController<float>> {
  using App = Fakes<CoreController<float>>::App;
  App app;
  config::ConfigSelection boot;
  std::uint32_t host_sequence = 1;
  std::uint32_t periods_run = 0;
  hal::PressureCounts last_counts{};

  explicit CoreRig(std::span<const std::uint8_t> default_blob = board::kDefaultConfigBlob,
                   std::span<const std::uint8_t> slot_a = {}, std::span<const std::uint8_t> slot_b = {})
      : app(hardware(), control::ControlConfig<float>{}, board_application_config()) {
    boot = load_boot_configuration(app, slot_a, slot_b, default_blob, board::kConfigConstraints);
    app.begin();
  }

  // The counts flicker by one code every other period, as a converter with
  // noise does: a channel that repeats one code is frozen (sensor_missing).
  void period(const hal::PressureCounts& counts = kRestingCounts) {
    hal::PressureCounts flickering = counts;
    for (auto& c : flickering) c = static_cast<std::uint16_t>(c + (periods_run & 1u));
    ++periods_run;
    last_counts = flickering;
    adc.publish(flickering);
    tick.fire();
    ASSERT_TRUE(app.poll());
  }

  template <telemetry::WireMessage M>
  void send(const M& message) {
    std::array<std::uint8_t, telemetry::kMaxFrameSize> frame{};
    const auto encoded = telemetry::encode(message, host_sequence++, frame);
    ASSERT_TRUE(encoded.ok());
    link.inject(std::span<const std::uint8_t>{frame}.first(encoded.size));
  }

  void send_command(CommandCode code) { send(telemetry::Command{code, 0.0f}); }

  // Everything sent so far, decoded; clears the fake link's record.
  std::vector<telemetry::Message> take_sent() {
    auto messages = decode_all(link.sent_frames());
    link.clear_sent();
    return messages;
  }

  // Sends one chunk and returns its ack: the chunk is taken at the end of
  // one period, its ack leaves with the next period's frames.
  std::optional<telemetry::ConfigAck> send_chunk(const telemetry::ConfigChunk& chunk) {
    send(chunk);
    period();
    period();
    const auto acks = messages_of<telemetry::ConfigAck>(take_sent());
    if (acks.size() != 1) return std::nullopt;
    return acks.front();
  }

  // The whole blob, chunk after chunk, as a stop-and-wait host sends it.
  std::vector<telemetry::ConfigAck> upload(const Blob& blob) {
    std::vector<telemetry::ConfigAck> acks;
    for (std::size_t offset = 0; offset < blob.size(); offset += telemetry::kConfigChunkDataSize) {
      const auto ack = send_chunk(chunk_of(blob, offset));
      if (!ack) break;
      acks.push_back(*ack);
    }
    return acks;
  }

  static telemetry::ConfigChunk chunk_of(const Blob& blob, std::size_t offset) {
    return telemetry::config_chunk_at(blob, offset);
  }
};

std::uint16_t crc_of(const Blob& blob) {
  config::Config scratch{};
  return config::decode(blob, scratch).crc;
}

TEST(ConfigBoot, DefaultBlobRunsWhenNoSlotIsValidAndHelloReportsItsCrc) {
  CoreRig rig;
  EXPECT_EQ(rig.boot.source, config::ConfigSource::built_in_defaults);
  EXPECT_TRUE(same_bits(rig.app.controller_config(), pv_config()));
  rig.period();
  const auto sent = rig.take_sent();
  const auto hellos = messages_of<telemetry::Hello>(sent);
  ASSERT_EQ(hellos.size(), 1u);
  EXPECT_EQ(hellos[0].config_crc, board::kDefaultConfigBlobCrc);
  const auto frames = messages_of<telemetry::ValveCommand>(sent);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_NE(frames[0].status & status::kConfigFallback, 0) << "no slot: the built-in defaults are in use";
  EXPECT_NE(frames[0].status & status::kSafeState, 0);
}

TEST(ConfigBoot, NewerSlotIsPreferredToTheDefaults) {
  const Blob slot_blob = encode_blob(pv_config({"heart_rate_bpm=75"}));
  Blob slot(config::kSlotSize);
  ASSERT_TRUE(config::encode_slot(3, slot_blob, slot));
  CoreRig rig(board::kDefaultConfigBlob, slot, {});
  EXPECT_EQ(rig.boot.source, config::ConfigSource::slot_a);
  EXPECT_EQ(rig.app.controller_config().reference.heart_rate_bpm, 75.0f);
  EXPECT_EQ(rig.app.config_crc(), crc_of(slot_blob));
  EXPECT_EQ(rig.app.config_status_bits() & status::kConfigFallback, 0);
}

TEST(ConfigBoot, WithoutAnyValidConfigurationTheBoardHoldsTheSafeStateForGood) {
  Blob broken(board::kDefaultConfigBlob.begin(), board::kDefaultConfigBlob.end());
  broken[300] ^= 0x20;
  CoreRig rig(broken);
  EXPECT_EQ(rig.boot.source, config::ConfigSource::none);
  EXPECT_EQ(rig.boot.defaults_error.error, config::BlobError::crc_mismatch);
  EXPECT_TRUE(rig.app.locked_in_safe_state());

  rig.period();
  rig.send_command(CommandCode::start);
  rig.period();
  rig.send(CoreRig::chunk_of(encode_blob(pv_config()), 0));
  rig.send_command(CommandCode::ping);
  for (int i = 0; i < 20; ++i) rig.period();

  EXPECT_FALSE(rig.app.running());
  EXPECT_EQ(rig.app.controller_state().step_index, 0u) << "the controller never runs without a configuration";
  for (const auto& codes : rig.valves.history()) EXPECT_EQ(codes, board::kSafeValveCodes);
  const auto sent = rig.take_sent();
  const auto acks = messages_of<telemetry::CommandAck>(sent);
  ASSERT_EQ(acks.size(), 2u);
  EXPECT_EQ(acks[0].result, CommandResult::rejected_while_faulted) << "start";
  EXPECT_EQ(acks[1].result, CommandResult::ok) << "ping still answers";
  const auto config_acks = messages_of<telemetry::ConfigAck>(sent);
  ASSERT_EQ(config_acks.size(), 1u);
  EXPECT_EQ(config_acks[0].result, ConfigResult::rejected_while_faulted);
  const auto frames = messages_of<telemetry::ValveCommand>(sent);
  ASSERT_EQ(frames.size(), 22u);
  for (const auto& frame : frames) {
    EXPECT_EQ(frame.fault_code, kNoValidConfigFaultCode);
    EXPECT_NE(frame.status & status::kFaultLatched, 0);
    EXPECT_NE(frame.status & status::kSafeState, 0);
    EXPECT_EQ(frame.status & status::kRunning, 0);
  }
  const auto telemetry_frames = messages_of<telemetry::Telemetry>(sent);
  ASSERT_FALSE(telemetry_frames.empty());
  EXPECT_EQ(telemetry_frames[0].fault_code, kNoValidConfigFaultCode);
  EXPECT_EQ(rig.watchdog.feeds(), 22) << "the loop itself is healthy: it keeps feeding the watchdog";
}

// The built-in default is a simulation's configuration: a board with no
// valid slot does not start or calibrate on it (the valves stay safe) until
// a configuration is uploaded; one booted on a saved slot runs.
TEST(ConfigBoot, TheBuiltInDefaultIsNotDrivenUntilAConfigurationIsUploadedOrSaved) {
  CoreRig rig;
  rig.period();
  for (CommandCode refused : {CommandCode::start, CommandCode::calibrate}) {
    (void)rig.take_sent();
    rig.send_command(refused);
    rig.period();
    rig.period();
    const auto acks = messages_of<telemetry::CommandAck>(rig.take_sent());
    ASSERT_EQ(acks.size(), 1u);
    EXPECT_EQ(acks[0].result, telemetry::CommandResult::rejected_no_configuration) << to_string(refused);
    EXPECT_FALSE(rig.app.running());
    EXPECT_EQ(rig.valves.applied(), board::kSafeValveCodes);
  }
  const auto acks = rig.upload(Blob(board::kDefaultConfigBlob.begin(), board::kDefaultConfigBlob.end()));
  ASSERT_EQ(acks.back().result, ConfigResult::applied);
  rig.send_command(CommandCode::start);
  rig.period();
  EXPECT_TRUE(rig.app.running()) << "the same configuration, uploaded";

  CoreRig saved{board::kDefaultConfigBlob, saved_slot(board::kDefaultConfigBlob)};
  ASSERT_EQ(saved.boot.source, config::ConfigSource::slot_a);
  saved.period();  // the estimator initialises on the first sample
  saved.send_command(CommandCode::start);
  saved.period();
  ASSERT_TRUE(saved.app.running());
  saved.period();
  EXPECT_NE(saved.valves.applied(), board::kSafeValveCodes) << "the controller's codes reach the valves";
}

// At the pv scenario's initial pressures the AO is above the LA and the LA
// above the LV, every cushion above atmospheric, so the core's safe state
// holds the LA's and the LV's vents (docs/control.md §7): the valves get the
// board's safe codes with those two shut, and the ValveCommand the core's
// conductances, its codes being the ones written.
TEST(ConfigBoot, TheCoresHeldVentsReachTheValvesAndTheValveCommand) {
  CoreRig rig;
  // Gauge mmHg P1 160, LV gas 8, LV 12.3, AO gas 70, AO 74.4, LA gas 18, LA 21.7
  // on the board's line (−20 mmHg at code 0, 320 mmHg over 4095 codes).
  rig.period({2303, 358, 413, 1152, 1208, 486, 534});
  hal::ValveCodes expected = board::kSafeValveCodes;
  expected[layout::kLvVentValve] = 0;
  expected[layout::kLaVentValve] = 0;
  EXPECT_EQ(rig.valves.applied(), expected);
  const auto frames = messages_of<telemetry::ValveCommand>(rig.take_sent());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].dac_codes, expected);
  EXPECT_NE(frames[0].status & status::kSafeState, 0);
  EXPECT_EQ(frames[0].conductance[layout::kLvVentValve], 0.0f);
  EXPECT_EQ(frames[0].conductance[layout::kLaVentValve], 0.0f);
  EXPECT_GT(frames[0].conductance[layout::kAoVentValve], 0.0f) << "the core's, for the code it chose";
}

TEST(ConfigBoot, TelemetryCarriesTheCoreControllersEstimates) {
  CoreRig rig{board::kDefaultConfigBlob, saved_slot(board::kDefaultConfigBlob)};
  for (int i = 0; i < 10; ++i) rig.period();
  auto telemetry_frames = messages_of<telemetry::Telemetry>(rig.take_sent());
  ASSERT_EQ(telemetry_frames.size(), 1u);
  EXPECT_TRUE(std::isnan(telemetry_frames[0].v_ref_ml)) << "no reference before start";
  rig.send_command(CommandCode::start);
  for (int i = 0; i < 10; ++i) rig.period();
  telemetry_frames = messages_of<telemetry::Telemetry>(rig.take_sent());
  ASSERT_EQ(telemetry_frames.size(), 1u);
  const auto& t = telemetry_frames[0];
  EXPECT_EQ(t.heart_rate_bpm, 60.0f);
  EXPECT_NEAR(t.v_ref_ml, 118.56f, 1.0f) << "the reference starts a beat at V_max";
  // The Telemetry frame went out in the last period: it carries that step's estimates.
  const auto& report = rig.app.controller_state().report;
  EXPECT_EQ(t.v_lv_estimate_ml, units::m3_to_ml(report.estimate[model::kLvLiquidVolume]));
  EXPECT_EQ(t.v_ref_ml, units::m3_to_ml(report.v_ref_m3));
  EXPECT_FLOAT_EQ(t.collective_capacitance_mg_per_mmhg,
                  report.collective_capacitance_kg_per_pa * 1.0e6f * float(units::kPaPerMmHg));
  EXPECT_GT(t.collective_capacitance_mg_per_mmhg, 0.0f);
  EXPECT_EQ(t.fault_code, 0u);
  EXPECT_NEAR(t.p1_mmhg, float(rig.last_counts[0]) * 320.0f / 4095.0f - 20.0f, 0.01f)
      << "gauge pressures through the configuration's calibration (-20..300 mmHg)";
  // The estimator's path resistances, in dyn·s/cm⁵, as the controller used them.
  EXPECT_EQ(t.r_ao_estimate_dyn_s_cm5, units::pa_s_m3_to_dyn_s_cm5(report.aortic_resistance_estimate));
  EXPECT_EQ(t.r_sys_estimate_dyn_s_cm5, units::pa_s_m3_to_dyn_s_cm5(report.systemic_resistance_estimate));
  EXPECT_EQ(t.r_mitral_estimate_dyn_s_cm5, units::pa_s_m3_to_dyn_s_cm5(report.mitral_resistance_estimate));
  // The rig's still samples say that no liquid flows, so the estimates move
  // away from the pv prior, but only within the scales' bounds [0.05, 20].
  EXPECT_GE(t.r_sys_estimate_dyn_s_cm5, 1500.0f / 20.0f);
  EXPECT_LE(t.r_sys_estimate_dyn_s_cm5, 1500.0f / 0.05f);
  EXPECT_GE(t.r_ao_estimate_dyn_s_cm5, 34.0f / 20.0f);
  EXPECT_LE(t.r_ao_estimate_dyn_s_cm5, 34.0f / 0.05f);
}

TEST(ConfigUpload, ValidBlobIsAppliedWhileStoppedAndAckedWithItsCrc) {
  CoreRig rig;
  rig.period();
  (void)rig.take_sent();
  const Blob blob = encode_blob(pv_config({"heart_rate_bpm=80", "fbl.a_volume=0.85"}));
  const auto acks = rig.upload(blob);
  ASSERT_EQ(acks.size(), 18u) << "774 bytes in chunks of 45";
  for (std::size_t i = 0; i + 1 < acks.size(); ++i) {
    EXPECT_EQ(acks[i].result, ConfigResult::chunk_stored) << "chunk " << i;
    EXPECT_EQ(acks[i].next_offset, (i + 1) * telemetry::kConfigChunkDataSize);
    EXPECT_EQ(acks[i].config_crc, board::kDefaultConfigBlobCrc) << "the old configuration until the last chunk";
  }
  EXPECT_EQ(acks.back().result, ConfigResult::applied);
  EXPECT_EQ(acks.back().next_offset, 0u);
  EXPECT_EQ(acks.back().config_crc, crc_of(blob));
  EXPECT_NE(crc_of(blob), board::kDefaultConfigBlobCrc);

  EXPECT_EQ(rig.app.controller_config().reference.heart_rate_bpm, 80.0f);
  EXPECT_EQ(rig.app.controller_config().fbl.a_volume, 0.85f);
  EXPECT_EQ(rig.app.controller_state().step_index, 1u)
      << "controller reset with the new configuration (one step since: the period that sent the ack)";
  EXPECT_EQ(rig.app.config_crc(), crc_of(blob));
  EXPECT_EQ(rig.app.counters().configs_applied, 1u);

  rig.period();
  const auto frames = messages_of<telemetry::ValveCommand>(rig.take_sent());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].status & status::kConfigFallback, 0) << "no longer the built-in defaults";
  rig.send_command(CommandCode::start);
  rig.period();
  EXPECT_TRUE(rig.app.running()) << "the new configuration runs";
}

TEST(ConfigUpload, InvalidBlobIsRejectedWithItsFieldAndTheOldConfigurationStays) {
  CoreRig rig;
  rig.period();
  config::Config bad = pv_config({"heart_rate_bpm=80"});
  bad.fbl.a_volume = 1.0f;  // |a| < 1 is required
  const auto acks = rig.upload(encode_blob_unchecked(bad));
  ASSERT_EQ(acks.size(), 18u);
  const auto& last = acks.back();
  EXPECT_EQ(last.result, ConfigResult::rejected_invalid_blob);
  EXPECT_EQ(last.blob_error, static_cast<std::uint8_t>(config::BlobError::out_of_range));
  EXPECT_EQ(last.field, static_cast<std::uint8_t>(config::Field::fbl_a_volume));
  EXPECT_EQ(last.config_crc, board::kDefaultConfigBlobCrc) << "the configuration in effect is the old one";
  EXPECT_TRUE(same_bits(rig.app.controller_config(), pv_config()));
  EXPECT_EQ(rig.app.counters().configs_rejected, 1u);
  EXPECT_GT(rig.app.controller_state().step_index, 0u) << "the controller was not reset";
}

TEST(ConfigUpload, BlobForAnotherBoardIsRejectedAsBoardMismatch) {
  CoreRig rig;
  rig.period();
  const auto acks = rig.upload(encode_blob(pv_config({"valves.full_scale_current_ma=200"})));
  ASSERT_FALSE(acks.empty());
  EXPECT_EQ(acks.back().result, ConfigResult::rejected_invalid_blob);
  EXPECT_EQ(acks.back().blob_error, static_cast<std::uint8_t>(config::BlobError::board_mismatch));
  EXPECT_EQ(acks.back().field, static_cast<std::uint8_t>(config::Field::valves_full_scale_current_ma));
  EXPECT_EQ(rig.app.config_crc(), board::kDefaultConfigBlobCrc);
}

TEST(ConfigUpload, CorruptedBlobIsRejectedAsCrcMismatch) {
  CoreRig rig;
  rig.period();
  Blob blob = encode_blob(pv_config({"heart_rate_bpm=80"}));
  blob[400] ^= 0x01;
  const auto acks = rig.upload(blob);
  EXPECT_EQ(acks.back().result, ConfigResult::rejected_invalid_blob);
  EXPECT_EQ(acks.back().blob_error, static_cast<std::uint8_t>(config::BlobError::crc_mismatch));
  EXPECT_EQ(rig.app.config_crc(), board::kDefaultConfigBlobCrc);
}

TEST(ConfigUpload, NotWhileRunning) {
  CoreRig rig{board::kDefaultConfigBlob, saved_slot(board::kDefaultConfigBlob)};
  rig.period();
  rig.send_command(CommandCode::start);
  rig.period();
  ASSERT_TRUE(rig.app.running());
  (void)rig.take_sent();
  const auto acks = rig.upload(encode_blob(pv_config({"heart_rate_bpm=80"})));
  ASSERT_EQ(acks.size(), 18u);
  for (const auto& ack : acks) EXPECT_EQ(ack.result, ConfigResult::rejected_while_running);
  EXPECT_EQ(rig.app.controller_config().reference.heart_rate_bpm, 60.0f);
  EXPECT_TRUE(rig.app.running());

  // Stopped, the same upload goes through.
  rig.send_command(CommandCode::stop);
  rig.period();
  (void)rig.take_sent();
  EXPECT_EQ(rig.upload(encode_blob(pv_config({"heart_rate_bpm=80"}))).back().result, ConfigResult::applied);
}

TEST(ConfigUpload, ChunksOutOfOrderAreRefusedAndTheUploadCanResume) {
  CoreRig rig;
  rig.period();
  const Blob blob = encode_blob(pv_config({"heart_rate_bpm=90"}));
  ASSERT_EQ(rig.send_chunk(CoreRig::chunk_of(blob, 0))->result, ConfigResult::chunk_stored);
  const auto skipped = rig.send_chunk(CoreRig::chunk_of(blob, 90));
  ASSERT_TRUE(skipped);
  EXPECT_EQ(skipped->result, ConfigResult::rejected_out_of_order);
  EXPECT_EQ(skipped->next_offset, 45u) << "tells the host where to go on";
  for (std::size_t offset = 45; offset < blob.size(); offset += 45) {
    const auto ack = rig.send_chunk(CoreRig::chunk_of(blob, offset));
    ASSERT_TRUE(ack);
    EXPECT_EQ(ack->result, offset + 45 < blob.size() ? ConfigResult::chunk_stored : ConfigResult::applied);
  }
  EXPECT_EQ(rig.app.controller_config().reference.heart_rate_bpm, 90.0f);
}

TEST(ConfigUpload, OffsetZeroStartsOver) {
  CoreRig rig;
  rig.period();
  const Blob first = encode_blob(pv_config({"heart_rate_bpm=70"}));
  const Blob second = encode_blob(pv_config({"heart_rate_bpm=95"}));
  for (std::size_t offset = 0; offset < 300; offset += 45) (void)rig.send_chunk(CoreRig::chunk_of(first, offset));
  EXPECT_EQ(rig.upload(second).back().result, ConfigResult::applied);
  EXPECT_EQ(rig.app.controller_config().reference.heart_rate_bpm, 95.0f);
}

TEST(ConfigUpload, ChunksOfTheWrongSizeAreRefused) {
  CoreRig rig;
  rig.period();
  const Blob blob = encode_blob(pv_config());
  telemetry::ConfigChunk wrong_total = CoreRig::chunk_of(blob, 0);
  wrong_total.total_length = static_cast<std::uint16_t>(blob.size() - 1);
  EXPECT_EQ(rig.send_chunk(wrong_total)->result, ConfigResult::rejected_bad_length);
  telemetry::ConfigChunk empty = CoreRig::chunk_of(blob, 0);
  empty.length = 0;
  EXPECT_EQ(rig.send_chunk(empty)->result, ConfigResult::rejected_bad_length);
  telemetry::ConfigChunk too_long = CoreRig::chunk_of(blob, 0);
  too_long.length = telemetry::kConfigChunkDataSize + 1;
  EXPECT_EQ(rig.send_chunk(too_long)->result, ConfigResult::rejected_bad_length);
  telemetry::ConfigChunk overrun = CoreRig::chunk_of(blob, 765);
  overrun.offset = 765;
  overrun.length = 10;  // 765 + 10 > 774
  EXPECT_EQ(rig.send_chunk(overrun)->result, ConfigResult::rejected_bad_length);
  EXPECT_EQ(rig.app.counters().config_chunks_received, 4u);
}

TEST(ConfigUpload, ControllerWithoutBlobConfigurationSaysNotSupported) {
  Rig rig;  // the scripted controller: no config blob
  rig.period();
  telemetry::ConfigChunk chunk{};
  chunk.total_length = static_cast<std::uint16_t>(config::kBlobSize);
  chunk.length = 1;
  std::array<std::uint8_t, telemetry::kMaxFrameSize> frame{};
  const auto encoded = telemetry::encode(chunk, 1, frame);
  rig.link.inject(std::span<const std::uint8_t>{frame}.first(encoded.size));
  rig.period();
  rig.period();
  const auto acks = messages_of<telemetry::ConfigAck>(rig.sent_messages());
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].result, ConfigResult::not_supported);
  EXPECT_EQ(rig.app.counters().unexpected_messages, 0u);
}

// docs/control.md §7: a latched fault stays latched until clear_faults; an
// upload starts the controller over with the new configuration, but does not
// clear the fault (it once did: the reset took the latch with it).
TEST(ConfigUpload, LatchedFaultStaysLatchedThroughAnUpload) {
  CoreRig rig{board::kDefaultConfigBlob, saved_slot(board::kDefaultConfigBlob)};
  rig.period();
  rig.send_command(CommandCode::start);
  rig.period();
  ASSERT_TRUE(rig.app.running());
  for (int k = 0; k < 30; ++k) {  // no new scan: every channel missing, beyond max_missing_steps (20)
    rig.tick.fire();
    ASSERT_TRUE(rig.app.poll());
  }
  const std::uint16_t latched = rig.app.controller_state().supervisor.latched;
  ASSERT_NE(latched, 0u) << "sensor_missing latched";
  rig.send_command(CommandCode::stop);
  rig.period();
  (void)rig.take_sent();

  const auto acks = rig.upload(encode_blob(pv_config({"heart_rate_bpm=80"})));
  ASSERT_FALSE(acks.empty());
  EXPECT_EQ(acks.back().result, ConfigResult::applied) << "a stopped board takes the upload";
  EXPECT_EQ(rig.app.controller_config().reference.heart_rate_bpm, 80.0f);
  EXPECT_EQ(rig.app.controller_state().supervisor.latched, latched) << "the fault is still latched";
  rig.period();
  const auto frames = messages_of<telemetry::ValveCommand>(rig.take_sent());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].fault_code, latched) << "and reported";
  EXPECT_NE(frames[0].status & status::kFaultLatched, 0);

  rig.send_command(CommandCode::start);
  rig.period();
  EXPECT_FALSE(rig.app.running()) << "start is refused while faulted";
  rig.send_command(CommandCode::clear_faults);
  rig.period();
  rig.send_command(CommandCode::start);
  rig.period();
  EXPECT_TRUE(rig.app.running()) << "after clear_faults, with the condition gone, the new configuration runs";
}

// A reset (watchdog, CPU fault) lost the latches of the run before it: the
// board comes up with unexpected_reset latched, refusing start until a
// clear_faults, which clears it.
TEST(ConfigBoot, AResetFromAFaultOrTheWatchdogNeedsClearFaultsBeforeARun) {
  for (const bool watchdog : {false, true}) {
    CoreRig rig{board::kDefaultConfigBlob, saved_slot(board::kDefaultConfigBlob)};
    if (watchdog) {
      rig.app.note_watchdog_reset();
    } else {
      rig.app.report_fault(telemetry::FaultRecord{});
    }
    rig.period();
    const auto command = [&](CommandCode code) {
      (void)rig.take_sent();
      rig.send_command(code);
      rig.period();
      rig.period();
      const auto acks = messages_of<telemetry::CommandAck>(rig.take_sent());
      EXPECT_EQ(acks.size(), 1u);
      return acks.empty() ? telemetry::CommandResult::ok : acks.back().result;
    };
    EXPECT_EQ(rig.app.controller_state().supervisor.latched, safety::faults::kUnexpectedReset);
    EXPECT_EQ(command(CommandCode::start), telemetry::CommandResult::rejected_while_faulted) << watchdog;
    EXPECT_FALSE(rig.app.running());
    EXPECT_EQ(command(CommandCode::clear_faults), telemetry::CommandResult::ok);
    EXPECT_EQ(command(CommandCode::start), telemetry::CommandResult::ok);
    EXPECT_TRUE(rig.app.running());
  }
}

}  // namespace
}  // namespace hmcl::firmware::testing
