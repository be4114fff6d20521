// The configuration blob (core/include/hmcl/config/control_config_blob.hpp):
// layout, bit-exact round trip, the checks decode() makes and the names of
// what they find wrong.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "config_test_support.hpp"
#include "hmcl/config/control_config_blob.hpp"

namespace hmcl::firmware::testing {
namespace {

using config::BlobError;
using config::DecodeError;
using config::Field;

std::uint16_t le16(const Blob& b, std::size_t at) { return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8)); }
std::uint32_t le32(const Blob& b, std::size_t at) {
  return std::uint32_t{b[at]} | (std::uint32_t{b[at + 1]} << 8) | (std::uint32_t{b[at + 2]} << 16) |
         (std::uint32_t{b[at + 3]} << 24);
}

TEST(ConfigBlob, HeaderPayloadAndCrcAreWhereTheFormatSays) {
  const config::Config c = pv_config();
  const Blob blob = encode_blob(c);
  ASSERT_EQ(blob.size(), 774u);
  EXPECT_EQ(config::kPayloadSize, 764u);
  EXPECT_EQ(std::string(blob.begin(), blob.begin() + 4), "HMCG") << "magic, little-endian";
  EXPECT_EQ(le16(blob, 4), 6u) << "format version";
  EXPECT_EQ(le16(blob, 6), 774u) << "blob_length counts the whole blob";
  EXPECT_EQ(le32(blob, 8), std::bit_cast<std::uint32_t>(c.bench.gas_constant_j_per_kg_k)) << "first payload field";
  EXPECT_EQ(le16(blob, 8 + 733 - 4), c.safety.max_missing_steps) << "format 2's u16 before its last";
  EXPECT_EQ(le16(blob, 8 + 733 - 2), c.safety.max_rejected_steps) << "format 2's last payload field";
  EXPECT_EQ(le32(blob, 8 + 733), std::bit_cast<std::uint32_t>(c.ekf.disagreement_gate_factor))
      << "format 3's field follows format 2's payload";
  EXPECT_EQ(le32(blob, 8 + 737), std::bit_cast<std::uint32_t>(c.calibration.total_fill_m3))
      << "format 4's fields follow format 3's";
  EXPECT_EQ(le16(blob, 8 + 761), c.safety.max_frozen_steps) << "format 5's field follows format 4's";
  EXPECT_EQ(blob[8 + 763], static_cast<std::uint8_t>(c.reference.shape)) << "format 6's field follows format 5's";
  const std::uint16_t crc = telemetry::crc16::compute(std::span<const std::uint8_t>{blob}.first(772));
  EXPECT_EQ(le16(blob, 772), crc) << "CRC-16 of everything before it, little-endian";
}

TEST(ConfigBlob, EveryFieldHasItsOwnBytesInDeclarationOrder) {
  const config::Config c = pv_config();
  const Blob original = encode_blob_unchecked(c);
  const auto fields = flatten(c);
  ASSERT_EQ(fields.size(), 201u) << "scalars of ControlConfig<float>, arrays element by element";

  // Change one scalar at a time: exactly its own bytes change, and each
  // field's bytes come after the previous field's.
  std::size_t previous_end = config::kBlobHeaderSize;
  for (std::size_t target = 0; target < fields.size(); ++target) {
    config::Config changed = c;
    std::size_t position = 0;
    std::size_t wire_size = 0;
    config::visit_fields([&](Field, std::uint8_t, auto& value) {
      if (position++ != target) return;
      using V = std::remove_cvref_t<decltype(value)>;
      if constexpr (std::is_same_v<V, float>) {
        value = std::bit_cast<float>(std::bit_cast<std::uint32_t>(value) ^ 0x8000'0001u);  // first and last byte
        wire_size = 4;
      } else if constexpr (std::is_same_v<V, std::uint16_t>) {
        value = static_cast<V>(value ^ 0x8001u);
        wire_size = 2;
      } else {
        value = static_cast<V>(static_cast<std::uint32_t>(value) ^ 0x81u);  // one byte on the wire
        wire_size = 1;
      }
    }, changed);
    const Blob blob = encode_blob_unchecked(changed);
    std::size_t first = blob.size(), last = 0;
    for (std::size_t i = config::kBlobHeaderSize; i < config::kBlobSize - config::kBlobCrcSize; ++i) {
      if (blob[i] != original[i]) {
        first = std::min(first, i);
        last = i;
      }
    }
    ASSERT_LT(first, blob.size()) << config::to_string(fields[target].field) << " does not reach the blob";
    EXPECT_EQ(first, previous_end) << config::to_string(fields[target].field) << " is not packed after its predecessor";
    EXPECT_EQ(last - first + 1, wire_size) << config::to_string(fields[target].field);
    previous_end = last + 1;
  }
  EXPECT_EQ(previous_end, config::kBlobSize - config::kBlobCrcSize) << "the fields fill the payload exactly";
}

TEST(ConfigBlob, RoundTripIsBitExact) {
  const config::Config original = pv_config();
  const Blob blob = encode_blob(original);
  config::Config decoded{};
  const auto result = config::decode(blob, decoded);
  ASSERT_TRUE(result.ok()) << describe(result.error);
  EXPECT_TRUE(same_bits(decoded, original));
  EXPECT_EQ(encode_blob(decoded), blob);
  EXPECT_EQ(result.crc, le16(blob, config::kBlobSize - 2));
}

TEST(ConfigBlob, RoundTripKeepsAwkwardButValidFloatsBitForBit) {
  config::Config c = pv_config();
  c.sensors.channels[0].offset_pa = -0.0f;
  c.sensors.channels[1].offset_pa = std::numeric_limits<float>::denorm_min();
  c.sensors.channels[2].offset_pa = std::numeric_limits<float>::max();  // (-max would put the tank limit beyond the range)
  c.cushion_conductances(4) = std::numeric_limits<float>::denorm_min();
  c.fbl.a_volume = std::nextafter(1.0f, 0.0f);
  c.paper.a_e_p1 = std::nextafter(-1.0f, 0.0f);
  c.ekf.gas_flow_floor_kg_per_s = 0.0f;
  config::Config decoded{};
  ASSERT_TRUE(config::decode(encode_blob(c), decoded).ok());
  EXPECT_TRUE(same_bits(decoded, c));
  EXPECT_EQ(std::bit_cast<std::uint32_t>(decoded.sensors.channels[0].offset_pa), 0x8000'0000u);
}

TEST(ConfigBlob, EveryPayloadBitIsReadIntoAFieldOrRejectedByName) {
  const Blob original = encode_blob(pv_config());
  int accepted = 0, rejected = 0;
  for (std::size_t byte = config::kBlobHeaderSize; byte < config::kBlobSize - config::kBlobCrcSize; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      Blob flipped = original;
      flipped[byte] = static_cast<std::uint8_t>(flipped[byte] ^ (1u << bit));
      reseal(flipped);
      config::Config decoded{};
      const auto result = config::decode(flipped, decoded);
      if (result.ok()) {
        ++accepted;
        ASSERT_EQ(encode_blob_unchecked(decoded), flipped) << "byte " << byte << " bit " << bit;
      } else {
        ++rejected;
        ASSERT_NE(result.error.field, Field::none) << "byte " << byte << " bit " << bit << ": " << describe(result.error);
      }
    }
  }
  EXPECT_GT(accepted, 1000) << "most single-bit changes of valid floats stay valid";
  EXPECT_GT(rejected, 100) << "sign, exponent and count bits break ranges";
}

TEST(ConfigBlob, HeaderProblemsAreNamedInCheckOrder) {
  const Blob good = encode_blob(pv_config());
  auto with = [&](const std::function<void(Blob&)>& change) {
    Blob b = good;
    change(b);
    return decode_error_of(b);
  };
  EXPECT_EQ(with([](Blob& b) { b.resize(7); }).error, BlobError::too_short);
  EXPECT_EQ(with([](Blob& b) { b.resize(773); }).error, BlobError::too_short);
  EXPECT_EQ(with([](Blob& b) { b[0] = 'X'; }).error, BlobError::bad_magic);
  EXPECT_EQ(with([](Blob& b) { std::fill(b.begin(), b.end(), 0xFF); }).error, BlobError::bad_magic)
      << "erased flash";
  EXPECT_EQ(with([](Blob& b) { b[4] = 1; }).error, BlobError::unsupported_format_version) << "older than read";
  EXPECT_EQ(with([](Blob& b) { b[4] = 7; }).error, BlobError::unsupported_format_version) << "newer than this board";
  EXPECT_EQ(with([](Blob& b) { b[4] = 5; }).error, BlobError::bad_length) << "format 5 is read, at its own length";
  EXPECT_EQ(with([](Blob& b) { b[4] = 4; }).error, BlobError::bad_length) << "format 4 is read, at its own length";
  EXPECT_EQ(with([](Blob& b) { b[4] = 2; }).error, BlobError::bad_length) << "format 2 is read, at its own length";
  EXPECT_EQ(with([](Blob& b) { b[6] = static_cast<std::uint8_t>(b[6] + 1); }).error, BlobError::bad_length);
  EXPECT_EQ(with([](Blob& b) { b[100] ^= 0x10; }).error, BlobError::crc_mismatch);
  EXPECT_EQ(with([](Blob& b) { b[772] ^= 0x01; }).error, BlobError::crc_mismatch);
  EXPECT_TRUE(with([](Blob& b) { b.push_back(0xAA); }).ok()) << "trailing bytes (rest of a flash slot) are ignored";
  for (const auto& e : {with([](Blob& b) { b[0] = 'X'; }), with([](Blob& b) { b[100] ^= 0x10; })}) {
    EXPECT_EQ(e.field, Field::none) << "header problems name no field";
  }
}

struct BadField {
  const char* what;
  std::function<void(config::Config&)> change;
  DecodeError expected;
};

// One mutation per rule; the error names the field and element.
const std::vector<BadField>& bad_fields() {
  static const std::vector<BadField> cases = {
      {"NaN anywhere", [](auto& c) { c.sensors.channels[3].gain_pa_per_count = std::nanf(""); },
       {BlobError::not_finite, Field::sensors_gain_pa_per_count, 3}},
      {"infinity", [](auto& c) { c.ekf.gas_mass_drift_kg_per_s = INFINITY; },
       {BlobError::not_finite, Field::ekf_gas_mass_drift_kg_per_s, 0}},
      {"NaN in an unused entry", [](auto& c) { c.valve_characteristic.fraction[5][11] = std::nanf(""); },
       {BlobError::not_finite, Field::valve_characteristic_fraction, 5 * 12 + 11}},
      {"zero tank volume", [](auto& c) { c.bench.lv.total_volume_m3 = 0.0f; },
       {BlobError::out_of_range, Field::bench_lv_total_volume_m3, 0}},
      {"negative tank area", [](auto& c) { c.bench.la.cross_section_m2 = -0.01f; },
       {BlobError::out_of_range, Field::bench_la_cross_section_m2, 0}},
      {"compressor below atmosphere", [](auto& c) { c.bench.compressor_pressure_pa = 90'000.0f; },
       {BlobError::out_of_range, Field::bench_compressor_pressure_pa, 0}},
      {"zero control period", [](auto& c) { c.control_period_s = 0.0f; },
       {BlobError::out_of_range, Field::control_period_s, 0}},
      {"zero sensor gain", [](auto& c) { c.sensors.channels[6].gain_pa_per_count = 0.0f; },
       {BlobError::out_of_range, Field::sensors_gain_pa_per_count, 6}},
      {"eighth sensor enabled", [](auto& c) { c.sensors.enabled_mask = 0xFF; },
       {BlobError::out_of_range, Field::sensors_enabled_mask, 0}},
      {"zero sensor sigma", [](auto& c) { c.sensor_sigma_pa[2] = 0.0f; },
       {BlobError::out_of_range, Field::sensor_sigma_pa, 2}},
      {"more current points than the array", [](auto& c) { c.valve_characteristic.current_points = 13; },
       {BlobError::out_of_range, Field::valve_characteristic_current_points, 0}},
      {"no pressure points", [](auto& c) { c.valve_characteristic.pressure_points = 0; },
       {BlobError::out_of_range, Field::valve_characteristic_pressure_points, 0}},
      {"current grid not from 0 mA", [](auto& c) { c.valve_characteristic.current_ma[0] = 1.0f; },
       {BlobError::out_of_range, Field::valve_characteristic_current_ma, 0}},
      {"current grid falls", [](auto& c) { c.valve_characteristic.current_ma[4] = c.valve_characteristic.current_ma[3]; },
       {BlobError::not_ascending, Field::valve_characteristic_current_ma, 4}},
      {"pressure grid falls", [](auto& c) { c.valve_characteristic.pressure_diff_pa[2] = 1.0f; },
       {BlobError::not_ascending, Field::valve_characteristic_pressure_diff_pa, 2}},
      {"unused current entry set", [](auto& c) { c.valve_characteristic.current_ma[10] = 200.0f; },
       {BlobError::unused_entry_not_zero, Field::valve_characteristic_current_ma, 10}},
      {"unused fraction entry -0", [](auto& c) { c.valve_characteristic.fraction[4][0] = -0.0f; },
       {BlobError::unused_entry_not_zero, Field::valve_characteristic_fraction, 4 * 12}},
      {"fraction above 1", [](auto& c) { c.valve_characteristic.fraction[1][9] = 1.01f; },
       {BlobError::out_of_range, Field::valve_characteristic_fraction, 1 * 12 + 9}},
      {"fraction falls with current", [](auto& c) { c.valve_characteristic.fraction[2][5] = 0.1f; },
       {BlobError::not_ascending, Field::valve_characteristic_fraction, 2 * 12 + 5}},
      {"valve leaks at 0 mA", [](auto& c) { c.valve_characteristic.fraction[3][0] = 0.01f; },
       {BlobError::out_of_range, Field::valve_characteristic_fraction, 3 * 12}},
      {"valve never opens", [](auto& c) { for (auto& f : c.valve_characteristic.fraction[0]) f = 0.0f; },
       {BlobError::out_of_range, Field::valve_characteristic_fraction, 9}},
      {"zero valve size", [](auto& c) { c.valves[4].max_conductance_kg_per_pa_s = 0.0f; },
       {BlobError::out_of_range, Field::valves_max_conductance_kg_per_pa_s, 4}},
      {"zero full-scale code", [](auto& c) { c.valves[1].full_scale_code = 0; },
       {BlobError::out_of_range, Field::valves_full_scale_code, 1}},
      {"cushion valve held beyond its size", [](auto& c) { c.cushion_conductances(5) = 1.0f; },
       {BlobError::out_of_range, Field::cushion_conductances, 5}},
      {"negative cushion conductance", [](auto& c) { c.cushion_conductances(3) = -1e-9f; },
       {BlobError::out_of_range, Field::cushion_conductances, 3}},
      {"no gas drift", [](auto& c) { c.ekf.gas_mass_drift_kg_per_s = 0.0f; },
       {BlobError::out_of_range, Field::ekf_gas_mass_drift_kg_per_s, 0}},
      {"prior liquid beyond the tank", [](auto& c) { c.ekf.prior_liquid_m3[1] = 2.0e-3f; },
       {BlobError::out_of_range, Field::ekf_prior_liquid_m3, 1}},
      {"heart rate 300", [](auto& c) { c.reference.heart_rate_bpm = 300.0f; },
       {BlobError::out_of_range, Field::reference_heart_rate_bpm, 0}},
      {"V_max above the safety window", [](auto& c) { c.reference.v_max_m3 = c.safety.max_lv_volume_m3; },
       {BlobError::out_of_range, Field::reference_v_max_m3, 0}},
      {"V_min above V_max", [](auto& c) { c.reference.v_min_m3 = c.reference.v_max_m3; },
       {BlobError::out_of_range, Field::reference_v_min_m3, 0}},
      {"ejection longer than a 250 bpm beat", [](auto& c) { c.reference.ejection_s_per_sqrt_s = 0.49f; },
       {BlobError::out_of_range, Field::reference_ejection_s_per_sqrt_s, 0}},
      {"fill fraction above 1", [](auto& c) { c.reference.fill_fraction_of_diastole = 1.5f; },
       {BlobError::out_of_range, Field::reference_fill_fraction_of_diastole, 0}},
      {"P1 above the compressor", [](auto& c) { c.p1_ref_gauge_pa = 1.0e5f; },
       {BlobError::out_of_range, Field::p1_ref_gauge_pa, 0}},
      {"unknown controller", [](auto& c) { c.controller = static_cast<control::ControllerKind>(9); },
       {BlobError::out_of_range, Field::controller, 0}},
      {"gain a_V = 1", [](auto& c) { c.fbl.a_volume = 1.0f; }, {BlobError::out_of_range, Field::fbl_a_volume, 0}},
      {"gain a_P = -1", [](auto& c) { c.fbl.a_pressure = -1.0f; }, {BlobError::out_of_range, Field::fbl_a_pressure, 0}},
      {"gain a_P1 = 1.5", [](auto& c) { c.fbl.a_p1 = 1.5f; }, {BlobError::out_of_range, Field::fbl_a_p1, 0}},
      {"paper gain", [](auto& c) { c.paper.a_e_lv = -1.2f; }, {BlobError::out_of_range, Field::paper_a_e_lv, 0}},
      {"unknown paper sign", [](auto& c) { c.paper.sign = static_cast<control::PaperSign>(7); },
       {BlobError::out_of_range, Field::paper_sign, 0}},
      {"no tank limit", [](auto& c) { c.safety.max_tank_gauge_pa = 0.0f; },
       {BlobError::out_of_range, Field::safety_max_tank_gauge_pa, 0}},
      {"tank limit at the sensors' full scale, where it could never trip",
       [](auto& c) { c.safety.max_tank_gauge_pa = c.sensors.gauge_pa(2, c.sensors.full_scale_counts); },
       {BlobError::out_of_range, Field::safety_max_tank_gauge_pa, 0}},
      {"balance limit at P1's full scale", [](auto& c) { c.safety.max_balance_gauge_pa = c.sensors.gauge_pa(0, c.sensors.full_scale_counts); },
       {BlobError::out_of_range, Field::safety_max_balance_gauge_pa, 0}},
      {"no sensor enabled", [](auto& c) { c.sensors.enabled_mask = 0; },
       {BlobError::out_of_range, Field::sensors_enabled_mask, 0}},
      {"a missing-sensor limit of zero", [](auto& c) { c.safety.max_missing_steps = 0; },
       {BlobError::out_of_range, Field::safety_max_missing_steps, 0}},
      {"a rejection limit of zero", [](auto& c) { c.safety.max_rejected_steps = 0; },
       {BlobError::out_of_range, Field::safety_max_rejected_steps, 0}},
      {"missing-sensor limit the counter cannot pass", [](auto& c) { c.safety.max_missing_steps = 0xFFFF; },
       {BlobError::out_of_range, Field::safety_max_missing_steps, 0}},
      {"rejection limit the counter cannot pass", [](auto& c) { c.safety.max_rejected_steps = 0xFFFF; },
       {BlobError::out_of_range, Field::safety_max_rejected_steps, 0}},
      {"LV window beyond the tank", [](auto& c) { c.safety.max_lv_volume_m3 = 1.0e-3f; },
       {BlobError::out_of_range, Field::safety_max_lv_volume_m3, 0}},
      {"calibration hold at the tank limit", [](auto& c) { c.calibration.hold_gauge_pa = c.safety.max_tank_gauge_pa; },
       {BlobError::out_of_range, Field::calibration_hold_gauge_pa, 0}},
      {"no calibration hold", [](auto& c) { c.calibration.hold_gauge_pa = 0.0f; },
       {BlobError::out_of_range, Field::calibration_hold_gauge_pa, 0}},
      {"a stated fill the tanks cannot hold", [](auto& c) { c.calibration.total_fill_m3 = 4.0e-3f; },
       {BlobError::out_of_range, Field::calibration_total_fill_m3, 0}},
      {"a negative stated fill", [](auto& c) { c.calibration.total_fill_m3 = -1.0e-6f; },
       {BlobError::out_of_range, Field::calibration_total_fill_m3, 0}},
      {"no span tolerance", [](auto& c) { c.calibration.max_span_error = 0.0f; },
       {BlobError::out_of_range, Field::calibration_max_span_error, 0}},
      {"no fill tolerance", [](auto& c) { c.safety.max_fill_error_m3 = 0.0f; },
       {BlobError::out_of_range, Field::safety_max_fill_error_m3, 0}},
  };
  return cases;
}

TEST(ConfigBlob, DecodeNamesTheFieldThatIsOutOfRange) {
  const config::Config good = pv_config();
  ASSERT_TRUE(config::validate(good).ok()) << describe(config::validate(good));
  for (const auto& bad : bad_fields()) {
    config::Config c = good;
    bad.change(c);
    const DecodeError error = decode_error_of(encode_blob_unchecked(c));
    EXPECT_EQ(error, bad.expected) << bad.what << ": got " << describe(error) << ", expected " << describe(bad.expected);
    // encode() refuses the same configuration for the same reason, and writes nothing.
    Blob out(config::kBlobSize, 0xEE);
    const auto encoded = config::encode(c, out);
    EXPECT_EQ(encoded.error, bad.expected) << bad.what;
    EXPECT_EQ(encoded.size, 0u);
    EXPECT_EQ(out, Blob(config::kBlobSize, 0xEE)) << bad.what;
  }
}

TEST(ConfigBlob, ErrorsDescribeThemselves) {
  EXPECT_EQ(describe({BlobError::not_ascending, Field::valve_characteristic_fraction, 2 * 12 + 3}),
            "valve_characteristic.fraction[2][3]: not_ascending");
  EXPECT_EQ(describe({BlobError::out_of_range, Field::valves_full_scale_current_ma, 6}),
            "valves.full_scale_current_ma[6]: out_of_range");
  EXPECT_EQ(describe({BlobError::crc_mismatch, Field::none, 0}), "header: crc_mismatch");
  EXPECT_EQ(describe({BlobError::out_of_range, Field::fbl_a_volume, 0}), "fbl.a_volume: out_of_range");
  std::array<char, 8> tiny{};
  const std::size_t full = config::describe({BlobError::out_of_range, Field::fbl_a_volume, 0}, tiny);
  EXPECT_EQ(full, std::string("fbl.a_volume: out_of_range").size());
  EXPECT_EQ(std::string(tiny.data()), "fbl.a_v") << "cut short, still terminated";

  std::set<std::string> names;
  for (std::size_t f = 0; f < config::kFieldCount; ++f) names.insert(config::to_string(static_cast<Field>(f)));
  EXPECT_EQ(names.size(), config::kFieldCount) << "every field has its own name";
  EXPECT_EQ(names.count("unknown field"), 0u);
  std::set<std::string> errors;
  for (int e = 0; e <= static_cast<int>(BlobError::board_mismatch); ++e) {
    errors.insert(config::to_string(static_cast<BlobError>(e)));
  }
  EXPECT_EQ(errors.size(), static_cast<std::size_t>(BlobError::board_mismatch) + 1);
}

TEST(ConfigBlob, BoardCheckNamesWhatDisagreesWithTheBoard) {
  const config::BoardConstraints board{1.0e-3f, 4095, 4095, 165.0f};
  config::Config c = pv_config();
  EXPECT_TRUE(config::check_board(c, board).ok());
  c.control_period_s = 2.0e-3f;
  EXPECT_EQ(config::check_board(c, board), (DecodeError{BlobError::board_mismatch, Field::control_period_s, 0}));
  c = pv_config();
  c.valves[5].full_scale_current_ma = 200.0f;
  EXPECT_EQ(config::check_board(c, board),
            (DecodeError{BlobError::board_mismatch, Field::valves_full_scale_current_ma, 5}));
  c = pv_config();
  c.sensors.full_scale_counts = 1023;
  EXPECT_EQ(config::check_board(c, board),
            (DecodeError{BlobError::board_mismatch, Field::sensors_full_scale_counts, 0}));
  c = pv_config();
  c.valves[0].full_scale_code = 255;
  EXPECT_EQ(config::check_board(c, board), (DecodeError{BlobError::board_mismatch, Field::valves_full_scale_code, 0}));
  // A valid blob for another board is refused by decode_for_board, not by decode.
  const Blob blob = encode_blob(c);
  config::Config scratch{};
  EXPECT_TRUE(config::decode(blob, scratch).ok());
  EXPECT_EQ(config::decode_for_board(blob, board, scratch).error.error, BlobError::board_mismatch);
}

}  // namespace
}  // namespace hmcl::firmware::testing
