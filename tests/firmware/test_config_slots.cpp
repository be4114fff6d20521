// Two configuration slots (docs/formats.md, "Configuration blob"): select_config() over the bytes of
// both slots and the built-in default blob.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "config_test_support.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::firmware::testing {
namespace {

using config::ConfigSource;
using config::SlotError;

const config::BoardConstraints kBoard{1.0e-3f, 4095, 4095, 165.0f};

Blob slot_holding(const Blob& blob, std::uint32_t sequence) {
  Blob slot(config::kSlotSize + 64, 0xFF);  // a sector is larger than a slot; the rest stays erased
  EXPECT_TRUE(config::encode_slot(sequence, blob, slot));
  return slot;
}

Blob erased_slot() { return Blob(config::kSlotSize, 0xFF); }

std::uint16_t crc_of(const Blob& blob) {
  config::Config scratch{};
  return config::decode(blob, scratch).crc;
}

// Three distinguishable valid configurations: defaults, A, B.
struct Configurations {
  config::Config defaults = pv_config();
  config::Config a = pv_config({"heart_rate_bpm=70"});
  config::Config b = pv_config({"heart_rate_bpm=80"});
  Blob defaults_blob = encode_blob(defaults);
  Blob a_blob = encode_blob(a);
  Blob b_blob = encode_blob(b);
};

struct Selected {
  config::ConfigSelection selection;
  config::Config config{};
};

Selected select(const Blob& slot_a, const Blob& slot_b, const Blob& defaults) {
  Selected s;
  s.selection = config::select_config(slot_a, slot_b, defaults, kBoard, s.config);
  return s;
}

TEST(ConfigSlots, NewerValidSlotWins) {
  const Configurations c;
  const Selected b_newer = select(slot_holding(c.a_blob, 5), slot_holding(c.b_blob, 6), c.defaults_blob);
  EXPECT_EQ(b_newer.selection.source, ConfigSource::slot_b);
  EXPECT_EQ(b_newer.selection.sequence, 6u);
  EXPECT_TRUE(same_bits(b_newer.config, c.b));
  EXPECT_EQ(b_newer.selection.config_crc, crc_of(c.b_blob));
  EXPECT_EQ(b_newer.selection.status_bits, 0u);

  const Selected a_newer = select(slot_holding(c.a_blob, 9), slot_holding(c.b_blob, 8), c.defaults_blob);
  EXPECT_EQ(a_newer.selection.source, ConfigSource::slot_a);
  EXPECT_EQ(a_newer.selection.sequence, 9u);
  EXPECT_TRUE(same_bits(a_newer.config, c.a)) << "the winner's configuration, although B was checked last";

  const Selected tie = select(slot_holding(c.a_blob, 4), slot_holding(c.b_blob, 4), c.defaults_blob);
  EXPECT_EQ(tie.selection.source, ConfigSource::slot_a);
}

// Sequence numbers compare in serial-number order: the writer's newest + 1
// wins across the wrap from 2³² − 1 to 0.
TEST(ConfigSlots, TheNewerSlotWinsAcrossTheSequenceWrap) {
  const Configurations c;
  const Selected wrapped = select(slot_holding(c.a_blob, 0xFFFFFFFFu), slot_holding(c.b_blob, 0), c.defaults_blob);
  EXPECT_EQ(wrapped.selection.source, ConfigSource::slot_b);
  const Selected before = select(slot_holding(c.a_blob, 0), slot_holding(c.b_blob, 0xFFFFFFFFu), c.defaults_blob);
  EXPECT_EQ(before.selection.source, ConfigSource::slot_a);
}

TEST(ConfigSlots, AnInvalidSlotLosesWhateverItsSequence) {
  const Configurations c;
  Blob broken_b = slot_holding(c.b_blob, 100);
  broken_b[config::kSlotHeaderSize + 200] ^= 0x04;  // a bit of the blob, after programming
  const Selected s = select(slot_holding(c.a_blob, 1), broken_b, c.defaults_blob);
  EXPECT_EQ(s.selection.source, ConfigSource::slot_a);
  EXPECT_TRUE(same_bits(s.config, c.a));
  EXPECT_EQ(s.selection.slots[1].error, SlotError::invalid_blob);
  EXPECT_EQ(s.selection.slots[1].blob.error, config::BlobError::crc_mismatch);

  Blob broken_header_a = slot_holding(c.a_blob, 100);
  broken_header_a[5] ^= 0x01;  // the sequence number
  const Selected t = select(broken_header_a, slot_holding(c.b_blob, 2), c.defaults_blob);
  EXPECT_EQ(t.selection.source, ConfigSource::slot_b);
  EXPECT_EQ(t.selection.slots[0].error, SlotError::header_crc_mismatch);
}

TEST(ConfigSlots, HalfWrittenSlotIsNotTaken) {
  const Configurations c;
  const Blob complete = slot_holding(c.b_blob, 7);
  for (const std::size_t written : {std::size_t{4}, config::kSlotHeaderSize, config::kSlotHeaderSize + 300,
                                    config::kSlotSize - 1}) {
    Blob partial = erased_slot();
    std::copy_n(complete.begin(), written, partial.begin());
    const Selected s = select(slot_holding(c.a_blob, 6), partial, c.defaults_blob);
    EXPECT_EQ(s.selection.source, ConfigSource::slot_a) << written << " bytes programmed";
    EXPECT_FALSE(s.selection.slots[1].valid());
  }
}

TEST(ConfigSlots, NoValidSlotFallsBackToTheDefaultsAndSaysSo) {
  const Configurations c;
  const Selected erased = select(erased_slot(), erased_slot(), c.defaults_blob);
  EXPECT_EQ(erased.selection.source, ConfigSource::built_in_defaults);
  EXPECT_EQ(erased.selection.status_bits, telemetry::status_bits::kConfigFallback);
  EXPECT_EQ(erased.selection.slots[0].error, SlotError::erased);
  EXPECT_EQ(erased.selection.slots[1].error, SlotError::erased);
  EXPECT_TRUE(same_bits(erased.config, c.defaults));
  EXPECT_EQ(erased.selection.config_crc, crc_of(c.defaults_blob));

  const Selected none = select(Blob{}, Blob{}, c.defaults_blob);
  EXPECT_EQ(none.selection.source, ConfigSource::built_in_defaults);
  EXPECT_EQ(none.selection.slots[0].error, SlotError::too_short);

  Blob foreign(config::kSlotSize, 0x00);
  const Selected other = select(foreign, erased_slot(), c.defaults_blob);
  EXPECT_EQ(other.selection.slots[0].error, SlotError::bad_magic);
  EXPECT_EQ(other.selection.source, ConfigSource::built_in_defaults);
}

TEST(ConfigSlots, SlotForAnotherBoardIsSkipped) {
  const Configurations c;
  const Blob two_ms = encode_blob(pv_config({"control_period_s=0.002"}));
  const Selected s = select(slot_holding(c.a_blob, 1), slot_holding(two_ms, 2), c.defaults_blob);
  EXPECT_EQ(s.selection.source, ConfigSource::slot_a);
  EXPECT_EQ(s.selection.slots[1].blob.error, config::BlobError::board_mismatch);
  EXPECT_EQ(s.selection.slots[1].blob.field, config::Field::control_period_s);
}

TEST(ConfigSlots, NothingValidAtAllIsNoConfiguration) {
  Blob bad_defaults = encode_blob(pv_config());
  bad_defaults[50] ^= 0x01;
  const Selected s = select(erased_slot(), erased_slot(), bad_defaults);
  EXPECT_EQ(s.selection.source, ConfigSource::none);
  EXPECT_FALSE(s.selection.ok());
  EXPECT_EQ(s.selection.defaults_error.error, config::BlobError::crc_mismatch);
}

}  // namespace
}  // namespace hmcl::firmware::testing
