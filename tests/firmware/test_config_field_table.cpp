// The configuration's field table (config/field_table.hpp) against the
// structs it describes and the rules derived from it: every byte of a
// ControlConfig<float> that can hold a value is reached by exactly one row,
// each row's range is enforced by the board's validator on both sides of
// each bound, the SI bounds the board uses are the key ranges converted, and
// an older format's blob decodes with the newer fields at their defaults.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <set>
#include <type_traits>
#include <vector>

#include "config_test_support.hpp"
#include "hmcl/config/control_config_blob.hpp"

namespace {

namespace config = hmcl::config;
using config::Field;

// Bytes of a Config that the table's rows reach, counted per byte.
std::vector<int> coverage(config::Config& c) {
  std::vector<int> hits(sizeof(c), 0);
  const auto* base = reinterpret_cast<const std::uint8_t*>(&c);
  config::visit_fields(
      [&](Field, std::uint8_t, auto& value) {
        const auto* at = reinterpret_cast<const std::uint8_t*>(&value);
        for (std::size_t b = 0; b < sizeof(value); ++b) ++hits[static_cast<std::size_t>(at - base) + b];
      },
      c);
  return hits;
}

TEST(ConfigFieldTable, ReachesEveryMemberOnce) {
  config::Config c{};
  const std::vector<int> hits = coverage(c);
  std::size_t gap = 0;
  for (std::size_t b = 0; b < hits.size(); ++b) {
    EXPECT_LE(hits[b], 1) << "byte " << b << " of ControlConfig<float> is visited twice";
    // Padding is at most 3 bytes (no member is aligned beyond 4 here); a run
    // of 4 unvisited bytes is a member the table does not list.
    gap = hits[b] == 0 ? gap + 1 : 0;
    EXPECT_LT(gap, 4u) << "bytes " << b + 1 - gap << ".." << b << " of ControlConfig<float> belong to no row";
  }
}

TEST(ConfigFieldTable, NumbersAndNamesFollowTheRows) {
  std::set<std::string> paths;
  for (std::size_t i = 1; i < config::kFieldCount; ++i) {
    const auto& spec = config::spec(static_cast<Field>(i));
    EXPECT_EQ(static_cast<std::size_t>(spec.id), i);
    EXPECT_TRUE(paths.insert(spec.path).second) << spec.path << " named twice";
    EXPECT_EQ(config::is_indexed(spec.id), spec.count > 1) << spec.path;
    EXPECT_STREQ(config::to_string(spec.id), spec.path);
    EXPECT_EQ(spec.key == nullptr, spec.source == config::Source::kDerived) << spec.path;
    EXPECT_LE(spec.since, config::kFormatVersion);
  }
  EXPECT_STREQ(config::to_string(Field::none), "header");
  EXPECT_STREQ(config::to_string(static_cast<Field>(config::kFieldCount)), "unknown field");
  EXPECT_EQ(config::payload_size(2), 733u) << "format 2 as released";
  EXPECT_EQ(config::payload_size(4), 761u) << "format 4 as released";
  EXPECT_EQ(config::payload_size(5), 763u) << "format 5 as released";
  EXPECT_EQ(config::kPayloadSize, 764u);
}

// A struct's own default, where it has one, is the table's.
TEST(ConfigFieldTable, StructDefaultsAgreeWithTheTable) {
  const hmcl::estimation::EkfTuning<float> tuning{};
  EXPECT_EQ(tuning.disagreement_gate_factor, config::si_default(Field::ekf_disagreement_gate_factor));
}

// Each scalar field with finite bounds: just inside passes the validator,
// just outside is out_of_range on that field (a relation may refuse the
// inside value first; those fields are skipped where the shipped config
// sits against another field).
TEST(ConfigFieldTable, BoardRefusesEachFieldJustOutsideItsRange) {
  const config::Config good = hmcl::firmware::testing::pv_config();
  ASSERT_TRUE(config::validate(good).ok());
  int checked = 0;
  for (std::size_t i = 1; i < config::kFieldCount; ++i) {
    const Field field = static_cast<Field>(i);
    const config::SiRange range = config::si_range(field);
    if (range.bounds == config::Bounds::kUnchecked) continue;
    for (const bool low : {true, false}) {
      const float bound = low ? range.lo : range.hi;
      if (!std::isfinite(bound)) continue;
      const bool open = low ? config::excludes_low(range.bounds) : config::excludes_high(range.bounds);
      const float toward = low ? -std::numeric_limits<float>::infinity() : std::numeric_limits<float>::infinity();
      const float outside = open ? bound : std::nextafter(bound, toward);
      config::Config bad = good;
      bool set = false;
      config::visit_fields(
          [&](Field f, std::uint8_t index, auto& value) {
            using V = std::remove_cvref_t<decltype(value)>;
            if (f != field || index != 0) return;
            if constexpr (std::is_same_v<V, float>) {
              value = outside;
              set = true;
            } else if constexpr (std::is_integral_v<V>) {
              // Integers: the next whole number outside, if the type holds it.
              const double next = open ? double(bound) : (low ? double(bound) - 1.0 : double(bound) + 1.0);
              if (next >= double(std::numeric_limits<V>::min()) && next <= double(std::numeric_limits<V>::max())) {
                value = static_cast<V>(next);
                set = true;
              }
            } else {  // a choice: one past the last name
              if (!low) {
                value = static_cast<V>(static_cast<int>(bound) + 1);
                set = true;
              }
            }
          },
          bad);
      if (!set) continue;
      const config::DecodeError error = config::validate(bad);
      EXPECT_EQ(error, (config::DecodeError{config::BlobError::out_of_range, field, 0}))
          << config::to_string(field) << (low ? " below " : " above ") << bound;
      ++checked;
    }
  }
  EXPECT_GT(checked, 60) << "bounds exercised";
}

TEST(ConfigFieldTable, SiBoundsAreTheKeyRangesConverted) {
  const auto& max_tank = config::si_range(Field::safety_max_tank_gauge_pa);
  EXPECT_FLOAT_EQ(max_tank.hi, float(5000.0 * hmcl::units::kPaPerMmHg));
  const auto& min_lv = config::si_range(Field::safety_min_lv_volume_m3);
  EXPECT_EQ(min_lv.lo, 0.0f);
  EXPECT_EQ(min_lv.bounds, config::Bounds::kOpenLow);
  const auto& v_max = config::si_range(Field::reference_v_max_m3);
  EXPECT_FLOAT_EQ(v_max.hi, float(1.0e4 * 1.0e-6));
  const auto& resistance = config::si_range(Field::bench_systemic_resistance_pa_s_per_m3);
  EXPECT_FLOAT_EQ(resistance.hi, float(1.0e6 * 1.0e5));
}

// The blob of `c` in an older format: the same payload without the fields
// newer than it.
std::vector<std::uint8_t> older_blob(const config::Config& c, std::uint16_t format) {
  std::array<std::uint8_t, config::kBlobSize> current{};
  EXPECT_TRUE(config::encode(c, current).ok());
  const std::size_t size = config::blob_size(format);
  std::vector<std::uint8_t> older(current.begin(), current.begin() + static_cast<long>(size) - 2);
  older[4] = static_cast<std::uint8_t>(format);
  older[6] = static_cast<std::uint8_t>(size);
  older[7] = static_cast<std::uint8_t>(size >> 8);
  const std::uint16_t crc = hmcl::telemetry::crc16::compute(older);
  older.push_back(static_cast<std::uint8_t>(crc));
  older.push_back(static_cast<std::uint8_t>(crc >> 8));
  return older;
}

// A format-4 blob still decodes, the fields of formats 5 and 6 at their
// defaults; the same blob relabelled as another format is refused by its length.
TEST(ConfigFieldTable, OlderFormatDecodesWithNewFieldsAtTheirDefaults) {
  config::Config c = hmcl::firmware::testing::pv_config();
  c.ekf.disagreement_gate_factor = 7.0f;
  c.safety.max_frozen_steps = 40;
  c.reference.shape = hmcl::control::ReferenceShape::physiological;
  std::vector<std::uint8_t> older = older_blob(c, 4);

  config::Config decoded{};
  const auto result = config::decode(older, decoded);
  ASSERT_TRUE(result.ok()) << config::to_string(result.error.field);
  EXPECT_EQ(decoded.ekf.disagreement_gate_factor, 7.0f) << "format 3's, carried";
  EXPECT_EQ(decoded.safety.max_frozen_steps, 20) << "not carried by format 4: the table's default";
  EXPECT_EQ(decoded.reference.shape, hmcl::control::ReferenceShape::half_cosine) << "format 6's: Table 2's beat";
  // Every field newer than format 4 at the table's default, the rest c's.
  config::Config expected = c;
  config::visit_fields(
      [](config::Field field, std::uint8_t, auto& value) {
        if (!config::carried_in(field, 4)) config::detail::set_default(field, value);
      },
      expected);
  EXPECT_TRUE(hmcl::firmware::testing::same_bits(decoded, expected));

  older[4] = 5;  // claims format 5 with format 4's length
  EXPECT_EQ(config::decode(older, decoded).error.error, config::BlobError::bad_length);
  older[4] = 1;
  EXPECT_EQ(config::decode(older, decoded).error.error, config::BlobError::unsupported_format_version);
}

// Formats 2 and 3 predate the stated fill (format 4): without it the liquid
// balance would not run, so such a blob is refused, naming the field.
TEST(ConfigFieldTable, ABlobFromBeforeTheStatedFillIsRefused) {
  const config::Config c = hmcl::firmware::testing::pv_config();
  for (std::uint16_t format : {std::uint16_t{2}, std::uint16_t{3}}) {
    config::Config decoded{};
    const auto result = config::decode(older_blob(c, format), decoded);
    EXPECT_EQ(result.error, (config::DecodeError{config::BlobError::out_of_range, config::Field::calibration_total_fill_m3, 0}))
        << "format " << format;
  }
}

}  // namespace
