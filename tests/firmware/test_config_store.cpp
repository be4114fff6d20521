// Persisting the configuration (firmware/config_store.hpp): a flash model
// that loses power after any byte of an erase or a program, then a boot
// (select_config, as main.cpp boots). Whatever the point of the cut, the
// board boots with the previous configuration or the new one, never a
// corrupt one, and the built-in default only when no slot held one before.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "config_test_support.hpp"
#include "firmware/boot_configuration.hpp"
#include "firmware/config_store.hpp"
#include "firmware/core_controller.hpp"
#include "firmware_test_support.hpp"
#include "hmcl/config/control_config_blob.hpp"

namespace hmcl::firmware::testing {
namespace {

const config::BoardConstraints kBoard{1.0e-3f, 4095, 4095, 165.0f};

// Two slots of NOR flash: erase sets bytes to 0xFF, programming only clears
// bits and only into an erased word. With a power budget it stops after
// that many bytes erased or programmed; the operation under way then
// fails, and with `scramble` the byte being written at the cut (and, for
// an erase, every byte not yet erased) is left with random bits, as an
// interrupted cell may be.
class FlashModel {
 public:
  static constexpr std::size_t kSlotBytes = kSlotWords * kSlotWordBytes + 64;  // a sector is larger than a slot

  FlashModel() {
    for (auto& slot : slots_) slot.assign(kSlotBytes, 0xFF);
  }

  std::span<const std::uint8_t> slot_bytes(std::size_t slot) const { return slots_[slot]; }

  bool erase_slot(std::size_t slot) {
    ++erases_;
    for (std::size_t k = 0; k < kSlotBytes; ++k) {
      if (!spend()) {
        if (scramble_) {
          for (std::size_t rest = k; rest < kSlotBytes; ++rest) slots_[slot][rest] &= random_byte();
        }
        return false;
      }
      slots_[slot][k] = 0xFF;
    }
    return true;
  }

  bool program_word(std::size_t slot, std::size_t word_index, std::uint32_t word) {
    const std::size_t at = word_index * kSlotWordBytes;
    if (!powered()) return false;
    for (std::size_t b = 0; b < kSlotWordBytes; ++b) {
      if (slots_[slot][at + b] != 0xFF) return false;  // the F7 refuses to program a word not erased
    }
    for (std::size_t b = 0; b < kSlotWordBytes; ++b) {
      const auto byte = static_cast<std::uint8_t>(word >> (8 * b));
      if (!spend()) {
        if (scramble_) slots_[slot][at + b] &= static_cast<std::uint8_t>(byte | random_byte());
        return false;
      }
      slots_[slot][at + b] &= byte;
    }
    return true;
  }

  void cut_power_after(std::size_t bytes, bool scramble) {
    budget_ = bytes;
    scramble_ = scramble;
  }
  void restore_power() { budget_.reset(); }
  bool powered() const { return !budget_ || *budget_ > 0; }
  std::size_t bytes_written() const { return written_; }
  int erases() const { return erases_; }

 private:
  bool spend() {
    if (budget_) {
      if (*budget_ == 0) return false;
      --*budget_;
    }
    ++written_;
    return true;
  }
  std::uint8_t random_byte() { return static_cast<std::uint8_t>(random_()); }

  std::array<std::vector<std::uint8_t>, 2> slots_;
  std::optional<std::size_t> budget_;
  bool scramble_ = false;
  std::size_t written_ = 0;
  int erases_ = 0;
  std::mt19937 random_{2026};
};
static_assert(ConfigSlotFlash<FlashModel>);

struct Configurations {
  Blob defaults = encode_blob(pv_config());
  Blob first = encode_blob(pv_config({"heart_rate_bpm=70"}));
  Blob second = encode_blob(pv_config({"heart_rate_bpm=80"}));
  Blob third = encode_blob(pv_config({"heart_rate_bpm=90"}));
};
const Configurations& configurations() {
  static const Configurations c;
  return c;
}

std::uint16_t crc_of(const Blob& blob) {
  config::Config scratch{};
  return config::decode(blob, scratch).crc;
}

// What main.cpp would boot with.
config::ConfigSelection boot(const FlashModel& flash) {
  config::Config chosen{};
  return config::select_config(flash.slot_bytes(0), flash.slot_bytes(1), configurations().defaults, kBoard, chosen);
}

TEST(ConfigStore, AWriteGoesToTheSlotNotInEffectWithTheNextSequence) {
  FlashModel flash;
  const auto& c = configurations();
  const SlotWriteReport first = write_config_slot(flash, c.first, kBoard);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first.slot, 0u) << "both erased: slot A";
  EXPECT_EQ(first.sequence, 1u);
  EXPECT_EQ(boot(flash).config_crc, crc_of(c.first));
  const SlotWriteReport second = write_config_slot(flash, c.second, kBoard);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second.slot, 1u) << "A is in effect: B";
  EXPECT_EQ(second.sequence, 2u);
  const SlotWriteReport third = write_config_slot(flash, c.third, kBoard);
  ASSERT_TRUE(third.ok());
  EXPECT_EQ(third.slot, 0u) << "B is in effect: A, the older";
  EXPECT_EQ(third.sequence, 3u);
  const auto selection = boot(flash);
  EXPECT_EQ(selection.source, config::ConfigSource::slot_a);
  EXPECT_EQ(selection.config_crc, crc_of(c.third));
  EXPECT_EQ(selection.status_bits, 0u) << "no config_fallback once a slot holds one";
}

TEST(ConfigStore, AnInvalidSlotIsOverwrittenEvenWithTheHigherSequence) {
  // Slot A valid (sequence 5); slot B a half-written slot with sequence 9:
  // B is overwritten, A (in effect) never touched, and the new one is 6.
  FlashModel flash;
  const auto& c = configurations();
  ASSERT_TRUE(write_config_slot(flash, c.first, kBoard).ok());  // A, 1
  ASSERT_TRUE(write_config_slot(flash, c.second, kBoard).ok());  // B, 2
  ASSERT_TRUE(write_config_slot(flash, c.third, kBoard).ok());   // A, 3
  flash.cut_power_after(100, false);
  EXPECT_FALSE(write_config_slot(flash, c.first, kBoard).ok());  // B, cut during its erase
  flash.restore_power();
  const SlotWriteReport next = write_config_slot(flash, c.second, kBoard);
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(next.slot, 1u);
  EXPECT_EQ(next.sequence, 4u);
  EXPECT_EQ(boot(flash).config_crc, crc_of(c.second));
}

TEST(ConfigStore, RefusesABlobOfTheWrongSize) {
  FlashModel flash;
  Blob short_blob = configurations().first;
  short_blob.pop_back();
  EXPECT_EQ(write_config_slot(flash, short_blob, kBoard).result, SlotWriteResult::not_a_blob);
  EXPECT_EQ(flash.erases(), 0) << "nothing touched";
}

// The cut after every byte of a whole write (erase and program), from a
// given flash state; each time the boot finds `before` or `after`.
void cut_everywhere(const FlashModel& initial, const Blob& blob, std::uint16_t before, std::uint16_t after,
                    config::ConfigSource before_source) {
  FlashModel probe = initial;
  ASSERT_TRUE(write_config_slot(probe, blob, kBoard).ok());
  const std::size_t total = probe.bytes_written() - initial.bytes_written();
  ASSERT_EQ(total, FlashModel::kSlotBytes + kSlotWords * kSlotWordBytes) << "one erase and every word";
  for (const bool scramble : {false, true}) {
    std::size_t booted_before = 0, booted_after = 0;
    for (std::size_t cut = 0; cut <= total; ++cut) {
      FlashModel flash = initial;
      flash.cut_power_after(cut, scramble);
      const SlotWriteReport report = write_config_slot(flash, blob, kBoard);
      EXPECT_EQ(report.ok(), cut == total) << "cut after " << cut << " bytes";
      flash.restore_power();
      const config::ConfigSelection selection = boot(flash);
      ASSERT_TRUE(selection.ok());
      if (selection.config_crc == before && selection.source == before_source) {
        ++booted_before;
      } else if (selection.config_crc == after) {
        ++booted_after;
        EXPECT_NE(selection.source, config::ConfigSource::built_in_defaults);
      } else {
        ADD_FAILURE() << "cut after " << cut << " bytes (scramble " << scramble << "): booted CRC 0x" << std::hex
                      << selection.config_crc << " from source " << static_cast<int>(selection.source);
      }
      // Only the very last byte, the magic's, makes the new slot count.
      if (cut + 1 < total) {
        EXPECT_EQ(selection.config_crc, before) << "cut after " << cut;
      }
    }
    if (!scramble) {
      EXPECT_EQ(booted_after, 1u) << "the new configuration only once its write completed";
      EXPECT_EQ(booted_before, total);
    } else {
      // A scrambled last byte may by chance complete the magic, over a slot
      // whose every other byte is written: then it is the whole new slot.
      EXPECT_GE(booted_after, 1u);
      EXPECT_LE(booted_after, 2u);
    }
  }
}

TEST(ConfigStore, APowerCutAtAnyByteOfTheFirstWriteBootsTheDefaultOrTheNew) {
  // Nothing stored yet: the built-in default is the "previous" configuration.
  const auto& c = configurations();
  cut_everywhere(FlashModel{}, c.first, crc_of(c.defaults), crc_of(c.first), config::ConfigSource::built_in_defaults);
}

TEST(ConfigStore, APowerCutAtAnyByteBootsTheOldConfigurationOrTheNewNeverTheDefault) {
  const auto& c = configurations();
  FlashModel one_slot;  // A holds the first
  ASSERT_TRUE(write_config_slot(one_slot, c.first, kBoard).ok());
  cut_everywhere(one_slot, c.second, crc_of(c.first), crc_of(c.second), config::ConfigSource::slot_a);

  FlashModel two_slots = one_slot;  // and B the second (newer): the next write overwrites A
  ASSERT_TRUE(write_config_slot(two_slots, c.second, kBoard).ok());
  cut_everywhere(two_slots, c.third, crc_of(c.second), crc_of(c.third), config::ConfigSource::slot_b);
}

// Gauge P1 150 mmHg; every cushion at code 256 (0.005 mmHg), each bottom the
// head of the pv fill above it (LV 119.3, AO 298.3, LA 500.6 ml: the stated
// 918.6 ml within 0.4 ml, so the liquid balance holds).
constexpr hal::PressureCounts kVentedCounts{2184, 256, 312, 256, 312, 256, 303};

// An application wired to a flash model the way main.cpp wires the board's
// slots, uploading and commanding as a host does.
struct PersistingRig {
  using App = Fakes<CoreController<float>>::App;
  Fakes<CoreController<float>> fakes;
  FlashModel flash;
  App app{fakes.hardware(), CoreController<float>::Config{}, [] {
            ApplicationConfig application = rig_config(0);
            application.board_constraints = kBoard;
            return application;
          }()};
  std::uint32_t host_sequence = 1;
  // What the converters read each period: the bench at rest with every
  // cushion vented (0.07 mmHg below atmospheric, the heads of the pv fill),
  // flickering by a code as a converter with noise does.
  hal::PressureCounts counts = kVentedCounts;
  std::uint32_t periods = 0;

  explicit PersistingRig(bool with_storage = true) {
    (void)load_boot_configuration(app, flash.slot_bytes(0), flash.slot_bytes(1), configurations().defaults, kBoard);
    if (with_storage) {
      ConfigPersistence persistence{};
      persistence.context = &flash;
      persistence.store = [](void* context, std::span<const std::uint8_t> blob) {
        return write_config_slot(*static_cast<FlashModel*>(context), blob, kBoard).ok();
      };
      app.persist_configurations(persistence);
    }
    app.begin();
  }

  template <telemetry::WireMessage M>
  void send(const M& message) {
    std::array<std::uint8_t, telemetry::kMaxFrameSize> frame{};
    const auto encoded = telemetry::encode(message, host_sequence++, frame);
    fakes.link.inject(std::span<const std::uint8_t>{frame}.first(encoded.size));
    period();
    period();
  }

  void period() {
    hal::PressureCounts flickering = counts;
    for (auto& c : flickering) c = static_cast<std::uint16_t>(c + (periods++ & 1u));
    fakes.adc.publish(flickering);
    fakes.tick.fire();
    app.poll();
  }

  void upload(const Blob& blob) {
    for (std::size_t offset = 0; offset < blob.size(); offset += telemetry::kConfigChunkDataSize) {
      send(telemetry::config_chunk_at(blob, offset));
    }
  }

  // The command's ack (the last one sent).
  telemetry::CommandAck command(telemetry::CommandCode code) {
    fakes.link.clear_sent();
    send(telemetry::Command{code, 0.0f});
    const auto acks = messages_of<telemetry::CommandAck>(decode_all(fakes.link.sent_frames()));
    EXPECT_EQ(acks.size(), 1u);
    return acks.empty() ? telemetry::CommandAck{} : acks.back();
  }
};

// An applied upload runs at once but is written to flash only by
// save_config; the next boot then comes up with it.
TEST(ConfigStore, AnAppliedUploadIsPersistedBySaveConfigAndBootedNextTime) {
  PersistingRig rig;
  const auto& c = configurations();
  rig.upload(c.second);
  EXPECT_EQ(rig.app.counters().configs_applied, 1u);
  EXPECT_EQ(rig.app.config_crc(), crc_of(c.second));
  EXPECT_EQ(rig.app.counters().configs_persisted, 0u) << "an upload alone writes nothing";
  EXPECT_EQ(rig.flash.erases(), 0);
  EXPECT_EQ(boot(rig.flash).source, config::ConfigSource::built_in_defaults);

  const telemetry::CommandAck ack = rig.command(telemetry::CommandCode::save_config);
  EXPECT_EQ(ack.result, telemetry::CommandResult::ok);
  EXPECT_EQ(ack.value, 1.0f) << "the count of configurations saved";
  EXPECT_EQ(rig.app.counters().configs_persisted, 1u);
  EXPECT_EQ(rig.app.counters().config_persist_failures, 0u);
  const auto selection = boot(rig.flash);
  EXPECT_EQ(selection.source, config::ConfigSource::slot_a);
  EXPECT_EQ(selection.config_crc, crc_of(c.second));
  EXPECT_EQ(selection.config_crc, rig.app.config_crc());
}

// The booted configuration can be saved too (a fresh board's default, to a slot).
TEST(ConfigStore, SaveConfigWritesTheBootedConfigurationByteForByte) {
  PersistingRig rig;
  EXPECT_EQ(rig.command(telemetry::CommandCode::save_config).result, telemetry::CommandResult::ok);
  const auto selection = boot(rig.flash);
  EXPECT_EQ(selection.source, config::ConfigSource::slot_a);
  EXPECT_EQ(selection.config_crc, crc_of(configurations().defaults));
}

TEST(ConfigStore, SaveConfigIsRefusedWhileRunningAndWithoutStorage) {
  PersistingRig rig;
  // Saved, the configuration is this bench's: start is taken.
  ASSERT_EQ(rig.command(telemetry::CommandCode::save_config).result, telemetry::CommandResult::ok);
  const int erases = rig.flash.erases();
  ASSERT_EQ(rig.command(telemetry::CommandCode::start).result, telemetry::CommandResult::ok);
  const telemetry::CommandAck running = rig.command(telemetry::CommandCode::save_config);
  EXPECT_EQ(running.result, telemetry::CommandResult::rejected_while_running);
  EXPECT_EQ(rig.flash.erases(), erases) << "no erase may stall a run";
  ASSERT_EQ(rig.command(telemetry::CommandCode::stop).result, telemetry::CommandResult::ok);
  EXPECT_EQ(rig.command(telemetry::CommandCode::save_config).result, telemetry::CommandResult::ok);

  PersistingRig qemu_like(false);
  EXPECT_EQ(qemu_like.command(telemetry::CommandCode::save_config).result,
            telemetry::CommandResult::rejected_no_storage);
  EXPECT_EQ(qemu_like.app.counters().configs_persisted, 0u);
}

// A write that fails (power lost under it, here a flash that stops taking
// bytes) is answered write_failed and counted; the slot in effect stays.
TEST(ConfigStore, AFailedSaveIsReportedAndTheSlotInEffectStays) {
  PersistingRig rig;
  const auto& c = configurations();
  ASSERT_EQ(rig.command(telemetry::CommandCode::save_config).result, telemetry::CommandResult::ok);
  rig.upload(c.second);
  rig.flash.cut_power_after(100, false);
  const telemetry::CommandAck ack = rig.command(telemetry::CommandCode::save_config);
  EXPECT_EQ(ack.result, telemetry::CommandResult::write_failed);
  EXPECT_EQ(ack.value, 1.0f) << "still one configuration saved";
  EXPECT_EQ(rig.app.counters().config_persist_failures, 1u);
  rig.flash.restore_power();
  const auto selection = boot(rig.flash);
  EXPECT_EQ(selection.source, config::ConfigSource::slot_a);
  EXPECT_EQ(selection.config_crc, crc_of(c.defaults));
  EXPECT_EQ(rig.app.config_crc(), crc_of(c.second)) << "the upload still runs until reset";
}

// A save stalls the core for seconds with no supervision: refused with a
// fault latched, and while any cushion reads more than 5 mmHg above
// atmospheric (each tank's, on both sides of the bound); nothing erased.
TEST(ConfigStore, SaveConfigIsRefusedUnlessTheBenchIsVentedAndNothingIsLatched) {
  {
    PersistingRig rig;
    rig.counts[layout::kLvPressure] = 4095;  // a railed channel: overpressure and, for a run, missing
    rig.period();
    ASSERT_NE(rig.app.controller_state().supervisor.latched, 0u);
    EXPECT_EQ(rig.command(telemetry::CommandCode::save_config).result, telemetry::CommandResult::rejected_while_faulted);
    EXPECT_EQ(rig.flash.erases(), 0);
  }
  // Code 319 reads 4.93 mmHg, 320 5.01 (the board's line: -20 mmHg at 0, 320 over 4095);
  // the flicker adds one code every other period, so the bound is met at 318.
  // The bottom keeps its head above the cushion.
  for (int tank = 0; tank < 3; ++tank) {
    const int gas = model::tank_gas_index(tank), bottom = model::tank_liquid_index(tank);
    PersistingRig inside;
    inside.counts[std::size_t(gas)] = 318;
    inside.counts[std::size_t(bottom)] = std::uint16_t(kVentedCounts[std::size_t(bottom)] + 318 - 256);
    EXPECT_EQ(inside.command(telemetry::CommandCode::save_config).result, telemetry::CommandResult::ok) << "tank " << tank;
    PersistingRig outside;
    outside.counts[std::size_t(gas)] = 320;
    outside.counts[std::size_t(bottom)] = std::uint16_t(kVentedCounts[std::size_t(bottom)] + 320 - 256);
    EXPECT_EQ(outside.command(telemetry::CommandCode::save_config).result, telemetry::CommandResult::rejected_not_at_rest)
        << "tank " << tank;
    EXPECT_EQ(outside.flash.erases(), 0);
  }
}

// A board on its built-in default is locked out of start until it saves
// (or is sent) a configuration; a saved one runs.
TEST(ConfigStore, SavingTheBuiltInDefaultReleasesStart) {
  PersistingRig rig;
  EXPECT_EQ(rig.command(telemetry::CommandCode::start).result, telemetry::CommandResult::rejected_no_configuration);
  ASSERT_EQ(rig.command(telemetry::CommandCode::save_config).result, telemetry::CommandResult::ok);
  EXPECT_EQ(rig.app.config_status_bits() & telemetry::status_bits::kConfigFallback, 0u);
  EXPECT_EQ(rig.command(telemetry::CommandCode::start).result, telemetry::CommandResult::ok);
}

}  // namespace
}  // namespace hmcl::firmware::testing
