// The controller's configuration (control::ControlConfig<float>) as a byte
// blob: what the host uploads over the serial link (ConfigChunk frames),
// what the board carries as its built-in default, and what each of the two
// configuration slots in flash will hold (DESIGN.md §7).
//
//   blob:  magic u32 | format_version u16 | blob_length u16 | payload | crc16 u16
//
// Every multi-byte field is little-endian, floats travel as their IEEE-754
// binary32 bits, and the CRC (CRC-16/CCITT-FALSE, telemetry/crc16.hpp, the
// same as the serial frames') covers every byte before it. blob_length is the
// whole blob, CRC included. docs/formats.md ("Configuration blob") lists the
// payload field by field.
//
// The payload has a fixed layout for a format version: every field of
// ControlConfig<float>, in declaration order, including the unused tail of
// the fixed-size valve-characteristic arrays (which must be zero, so equal
// configurations always give equal bytes and equal CRCs). Fields are listed
// once, in visit_fields(), with structured bindings: a field added to any of
// the structs makes this header fail to compile until it is given a place in
// the blob (and kFormatVersion is raised).
//
// decode() checks, in this order: size, magic, format version, length, CRC,
// then every field's range (validate()), and names the first field that is
// wrong. The round trip decode(encode(c)) reproduces c bit for bit.
//
// Two slots: a slot is a small header (magic, sequence number, header CRC)
// followed by a blob. select_config() picks the valid slot with the higher
// sequence number and falls back to the built-in default blob, flagging
// telemetry::status_bits::kConfigFallback. It is a pure function of the
// bytes; writing a slot to flash (erase, program, verify) is the board's job.
//
// Freestanding: no heap, no exceptions, fixed buffers, errors as values.
// The functions that touch a whole configuration are [[gnu::cold]]: they run
// at boot and per upload, never in the control loop, so the compiler
// optimises them for size (fully unrolled, the checks alone were 22 KiB of
// flash at -O3).
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

#include "hmcl/control/control_step.hpp"
#include "hmcl/telemetry/crc16.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::config {

using Config = control::ControlConfig<float>;

inline constexpr std::uint32_t kBlobMagic = 0x4743'4D48;  // bytes 'H' 'M' 'C' 'G' on the wire
inline constexpr std::uint16_t kFormatVersion = 2;
inline constexpr std::size_t kBlobHeaderSize = 8;  // magic, format_version, blob_length
inline constexpr std::size_t kBlobCrcSize = 2;

// Payload bytes of format version 2, group by group (docs/formats.md):
inline constexpr std::size_t kPayloadSize =
    16 * 4                                                   // bench: 16 floats
    + 4                                                      // control_period_s
    + layout::kPressureChannelCount * 8 + 2 + 1               // sensors: offset and gain per channel, full scale, mask
    + layout::kPressureChannelCount * 4                       // sensor_sigma_pa
    + 1 + 1 + io::kMaxCurrentPoints * 4 + io::kMaxPressurePoints * 4 +
    io::kMaxPressurePoints * io::kMaxCurrentPoints * 4       // valve_characteristic
    + layout::kGasValveCount * (4 + 4 + 2)                    // valves
    + layout::kGasValveCount * 4                              // cushion_conductances
    + 4 * 4 + 3 * 4 + 4 + 4 + 4 * 4                          // ekf
    + 5 * 4                                                  // reference
    + 4                                                      // p1_ref_gauge_pa
    + 1                                                      // controller
    + 3 * 4                                                  // fbl
    + 2 * 4 + 1                                              // paper
    + 4 * 4 + 2 + 2;                                         // safety
inline constexpr std::size_t kBlobSize = kBlobHeaderSize + kPayloadSize + kBlobCrcSize;
static_assert(kBlobSize <= 0xFFFF, "blob_length is a u16");

// ---------------------------------------------------------------------------
// Errors: what is wrong (BlobError) and where (Field, and the element index
// for arrays; for valve_characteristic.fraction the index is
// pressure_row * kMaxCurrentPoints + current_column).

enum class BlobError : std::uint8_t {
  none = 0,
  too_short = 1,                   // fewer bytes than the header, or than blob_length says
  bad_magic = 2,                   // not a configuration blob (erased flash reads 0xFF...)
  unsupported_format_version = 3,  // a blob of another format version
  bad_length = 4,                  // blob_length is not the size of this format version
  crc_mismatch = 5,                // corrupted
  not_finite = 6,                  // a float field is NaN or infinite
  out_of_range = 7,                // a field outside its allowed range
  not_ascending = 8,               // a grid that must rise strictly (or a curve that must not fall) does not
  unused_entry_not_zero = 9,       // an array entry beyond its count is not +0
  board_mismatch = 10,             // valid, but not for this board (period, ADC or valve full scale)
};

enum class Field : std::uint8_t {
  none = 0,  // header errors
  bench_gas_constant_j_per_kg_k,
  bench_temperature_k,
  bench_liquid_density_kg_per_m3,
  bench_gravity_m_per_s2,
  bench_atmospheric_pressure_pa,
  bench_compressor_pressure_pa,
  bench_balance_tank_volume_m3,
  bench_lv_total_volume_m3,
  bench_lv_cross_section_m2,
  bench_ao_total_volume_m3,
  bench_ao_cross_section_m2,
  bench_la_total_volume_m3,
  bench_la_cross_section_m2,
  bench_mitral_resistance_pa_s_per_m3,
  bench_aortic_resistance_pa_s_per_m3,
  bench_systemic_resistance_pa_s_per_m3,
  control_period_s,
  sensors_offset_pa,
  sensors_gain_pa_per_count,
  sensors_full_scale_counts,
  sensors_enabled_mask,
  sensor_sigma_pa,
  valve_characteristic_current_points,
  valve_characteristic_pressure_points,
  valve_characteristic_current_ma,
  valve_characteristic_pressure_diff_pa,
  valve_characteristic_fraction,
  valves_max_conductance_kg_per_pa_s,
  valves_full_scale_current_ma,
  valves_full_scale_code,
  cushion_conductances,
  ekf_gas_flow_relative,
  ekf_gas_flow_floor_kg_per_s,
  ekf_liquid_flow_m3_per_s,
  ekf_gas_mass_drift_kg_per_s,
  ekf_prior_liquid_m3,
  ekf_prior_liquid_sigma_m3,
  ekf_innovation_gate_sigma,
  ekf_path_conductance_prior_sigma,
  ekf_path_conductance_walk_per_sqrt_s,
  ekf_path_conductance_min,
  ekf_path_conductance_max,
  reference_heart_rate_bpm,
  reference_v_max_m3,
  reference_v_min_m3,
  reference_ejection_s_per_sqrt_s,
  reference_fill_fraction_of_diastole,
  p1_ref_gauge_pa,
  controller,
  fbl_a_volume,
  fbl_a_pressure,
  fbl_a_p1,
  paper_a_e_lv,
  paper_a_e_p1,
  paper_sign,
  safety_max_tank_gauge_pa,
  safety_max_balance_gauge_pa,
  safety_min_lv_volume_m3,
  safety_max_lv_volume_m3,
  safety_max_missing_steps,
  safety_max_rejected_steps,
};
inline constexpr std::size_t kFieldCount = static_cast<std::size_t>(Field::safety_max_rejected_steps) + 1;

// Fields that are arrays, so that an error names the element.
[[nodiscard]] constexpr bool is_indexed(Field field) noexcept {
  switch (field) {
    case Field::sensors_offset_pa:
    case Field::sensors_gain_pa_per_count:
    case Field::sensor_sigma_pa:
    case Field::valve_characteristic_current_ma:
    case Field::valve_characteristic_pressure_diff_pa:
    case Field::valve_characteristic_fraction:
    case Field::valves_max_conductance_kg_per_pa_s:
    case Field::valves_full_scale_current_ma:
    case Field::valves_full_scale_code:
    case Field::cushion_conductances:
    case Field::ekf_prior_liquid_m3: return true;
    default: return false;
  }
}

struct DecodeError {
  BlobError error = BlobError::none;
  Field field = Field::none;
  std::uint8_t index = 0;  // element of an indexed field

  [[nodiscard]] constexpr bool ok() const noexcept { return error == BlobError::none; }
  friend constexpr bool operator==(const DecodeError&, const DecodeError&) = default;
};

[[nodiscard]] constexpr const char* to_string(BlobError error) noexcept {
  switch (error) {
    case BlobError::none: return "none";
    case BlobError::too_short: return "too_short";
    case BlobError::bad_magic: return "bad_magic";
    case BlobError::unsupported_format_version: return "unsupported_format_version";
    case BlobError::bad_length: return "bad_length";
    case BlobError::crc_mismatch: return "crc_mismatch";
    case BlobError::not_finite: return "not_finite";
    case BlobError::out_of_range: return "out_of_range";
    case BlobError::not_ascending: return "not_ascending";
    case BlobError::unused_entry_not_zero: return "unused_entry_not_zero";
    case BlobError::board_mismatch: return "board_mismatch";
  }
  return "unknown blob error";
}

// The field's path in ControlConfig, without the index.
[[nodiscard]] constexpr const char* to_string(Field field) noexcept {
  switch (field) {
    case Field::none: return "header";
    case Field::bench_gas_constant_j_per_kg_k: return "bench.gas_constant_j_per_kg_k";
    case Field::bench_temperature_k: return "bench.temperature_k";
    case Field::bench_liquid_density_kg_per_m3: return "bench.liquid_density_kg_per_m3";
    case Field::bench_gravity_m_per_s2: return "bench.gravity_m_per_s2";
    case Field::bench_atmospheric_pressure_pa: return "bench.atmospheric_pressure_pa";
    case Field::bench_compressor_pressure_pa: return "bench.compressor_pressure_pa";
    case Field::bench_balance_tank_volume_m3: return "bench.balance_tank_volume_m3";
    case Field::bench_lv_total_volume_m3: return "bench.lv.total_volume_m3";
    case Field::bench_lv_cross_section_m2: return "bench.lv.cross_section_m2";
    case Field::bench_ao_total_volume_m3: return "bench.ao.total_volume_m3";
    case Field::bench_ao_cross_section_m2: return "bench.ao.cross_section_m2";
    case Field::bench_la_total_volume_m3: return "bench.la.total_volume_m3";
    case Field::bench_la_cross_section_m2: return "bench.la.cross_section_m2";
    case Field::bench_mitral_resistance_pa_s_per_m3: return "bench.mitral_resistance_pa_s_per_m3";
    case Field::bench_aortic_resistance_pa_s_per_m3: return "bench.aortic_resistance_pa_s_per_m3";
    case Field::bench_systemic_resistance_pa_s_per_m3: return "bench.systemic_resistance_pa_s_per_m3";
    case Field::control_period_s: return "control_period_s";
    case Field::sensors_offset_pa: return "sensors.channels.offset_pa";
    case Field::sensors_gain_pa_per_count: return "sensors.channels.gain_pa_per_count";
    case Field::sensors_full_scale_counts: return "sensors.full_scale_counts";
    case Field::sensors_enabled_mask: return "sensors.enabled_mask";
    case Field::sensor_sigma_pa: return "sensor_sigma_pa";
    case Field::valve_characteristic_current_points: return "valve_characteristic.current_points";
    case Field::valve_characteristic_pressure_points: return "valve_characteristic.pressure_points";
    case Field::valve_characteristic_current_ma: return "valve_characteristic.current_ma";
    case Field::valve_characteristic_pressure_diff_pa: return "valve_characteristic.pressure_diff_pa";
    case Field::valve_characteristic_fraction: return "valve_characteristic.fraction";
    case Field::valves_max_conductance_kg_per_pa_s: return "valves.max_conductance_kg_per_pa_s";
    case Field::valves_full_scale_current_ma: return "valves.full_scale_current_ma";
    case Field::valves_full_scale_code: return "valves.full_scale_code";
    case Field::cushion_conductances: return "cushion_conductances";
    case Field::ekf_gas_flow_relative: return "ekf.gas_flow_relative";
    case Field::ekf_gas_flow_floor_kg_per_s: return "ekf.gas_flow_floor_kg_per_s";
    case Field::ekf_liquid_flow_m3_per_s: return "ekf.liquid_flow_m3_per_s";
    case Field::ekf_gas_mass_drift_kg_per_s: return "ekf.gas_mass_drift_kg_per_s";
    case Field::ekf_prior_liquid_m3: return "ekf.prior_liquid_m3";
    case Field::ekf_prior_liquid_sigma_m3: return "ekf.prior_liquid_sigma_m3";
    case Field::ekf_innovation_gate_sigma: return "ekf.innovation_gate_sigma";
    case Field::ekf_path_conductance_prior_sigma: return "ekf.path_conductance_prior_sigma";
    case Field::ekf_path_conductance_walk_per_sqrt_s: return "ekf.path_conductance_walk_per_sqrt_s";
    case Field::ekf_path_conductance_min: return "ekf.path_conductance_min";
    case Field::ekf_path_conductance_max: return "ekf.path_conductance_max";
    case Field::reference_heart_rate_bpm: return "reference.heart_rate_bpm";
    case Field::reference_v_max_m3: return "reference.v_max_m3";
    case Field::reference_v_min_m3: return "reference.v_min_m3";
    case Field::reference_ejection_s_per_sqrt_s: return "reference.ejection_s_per_sqrt_s";
    case Field::reference_fill_fraction_of_diastole: return "reference.fill_fraction_of_diastole";
    case Field::p1_ref_gauge_pa: return "p1_ref_gauge_pa";
    case Field::controller: return "controller";
    case Field::fbl_a_volume: return "fbl.a_volume";
    case Field::fbl_a_pressure: return "fbl.a_pressure";
    case Field::fbl_a_p1: return "fbl.a_p1";
    case Field::paper_a_e_lv: return "paper.a_e_lv";
    case Field::paper_a_e_p1: return "paper.a_e_p1";
    case Field::paper_sign: return "paper.sign";
    case Field::safety_max_tank_gauge_pa: return "safety.max_tank_gauge_pa";
    case Field::safety_max_balance_gauge_pa: return "safety.max_balance_gauge_pa";
    case Field::safety_min_lv_volume_m3: return "safety.min_lv_volume_m3";
    case Field::safety_max_lv_volume_m3: return "safety.max_lv_volume_m3";
    case Field::safety_max_missing_steps: return "safety.max_missing_steps";
    case Field::safety_max_rejected_steps: return "safety.max_rejected_steps";
  }
  return "unknown field";
}

namespace detail {

constexpr std::size_t append_text(std::span<char> out, std::size_t at, const char* text) noexcept {
  for (; *text != '\0'; ++text) {
    if (at + 1 < out.size()) out[at] = *text;
    ++at;
  }
  return at;
}

constexpr std::size_t append_index(std::span<char> out, std::size_t at, unsigned value) noexcept {
  std::array<char, 4> digits{};
  std::size_t n = 0;
  do {
    digits[n++] = static_cast<char>('0' + value % 10u);
    value /= 10u;
  } while (value != 0 && n < digits.size());
  at = append_text(out, at, "[");
  while (n > 0) {
    const char digit[2] = {digits[--n], '\0'};
    at = append_text(out, at, digit);
  }
  return append_text(out, at, "]");
}

}  // namespace detail

// "valve_characteristic.fraction[2][3]: not_ascending" into `out` (always
// terminated; cut short if `out` is too small). Returns the full length.
constexpr std::size_t describe(const DecodeError& error, std::span<char> out) noexcept {
  std::size_t at = detail::append_text(out, 0, to_string(error.field));
  if (is_indexed(error.field)) {
    if (error.field == Field::valve_characteristic_fraction) {
      at = detail::append_index(out, at, error.index / io::kMaxCurrentPoints);
      at = detail::append_index(out, at, error.index % io::kMaxCurrentPoints);
    } else {
      at = detail::append_index(out, at, error.index);
    }
  }
  at = detail::append_text(out, at, ": ");
  at = detail::append_text(out, at, to_string(error.error));
  if (!out.empty()) out[at < out.size() ? at : out.size() - 1] = '\0';
  return at;
}

// ---------------------------------------------------------------------------
// The field list: every field of ControlConfig<float>, in wire order.
// `visit(field, index, value)` is called once per scalar; value is a float,
// std::uint8_t, std::uint16_t, int (valve-characteristic point counts, one
// byte on the wire) or a one-byte enum. Structured bindings make the compiler
// check that each struct has exactly the fields listed.

template <class C, class Visitor>
[[gnu::cold]] constexpr void visit_fields(C& config, Visitor&& visit) {
  auto& [bench, control_period_s, sensors, sensor_sigma_pa, valve_characteristic, valves, cushion_conductances, ekf,
         reference, p1_ref_gauge_pa, controller, fbl, paper, safety] = config;

  {
    auto& [gas_constant, temperature, density, gravity, atmospheric, compressor, balance_volume, lv, ao, la,
           mitral, aortic, systemic] = bench;
    visit(Field::bench_gas_constant_j_per_kg_k, 0, gas_constant);
    visit(Field::bench_temperature_k, 0, temperature);
    visit(Field::bench_liquid_density_kg_per_m3, 0, density);
    visit(Field::bench_gravity_m_per_s2, 0, gravity);
    visit(Field::bench_atmospheric_pressure_pa, 0, atmospheric);
    visit(Field::bench_compressor_pressure_pa, 0, compressor);
    visit(Field::bench_balance_tank_volume_m3, 0, balance_volume);
    auto& [lv_volume, lv_area] = lv;
    visit(Field::bench_lv_total_volume_m3, 0, lv_volume);
    visit(Field::bench_lv_cross_section_m2, 0, lv_area);
    auto& [ao_volume, ao_area] = ao;
    visit(Field::bench_ao_total_volume_m3, 0, ao_volume);
    visit(Field::bench_ao_cross_section_m2, 0, ao_area);
    auto& [la_volume, la_area] = la;
    visit(Field::bench_la_total_volume_m3, 0, la_volume);
    visit(Field::bench_la_cross_section_m2, 0, la_area);
    visit(Field::bench_mitral_resistance_pa_s_per_m3, 0, mitral);
    visit(Field::bench_aortic_resistance_pa_s_per_m3, 0, aortic);
    visit(Field::bench_systemic_resistance_pa_s_per_m3, 0, systemic);
  }

  visit(Field::control_period_s, 0, control_period_s);

  {
    auto& [channels, full_scale_counts, enabled_mask] = sensors;
    for (std::size_t i = 0; i < channels.size(); ++i) {
      auto& [offset, gain] = channels[i];
      visit(Field::sensors_offset_pa, static_cast<std::uint8_t>(i), offset);
      visit(Field::sensors_gain_pa_per_count, static_cast<std::uint8_t>(i), gain);
    }
    visit(Field::sensors_full_scale_counts, 0, full_scale_counts);
    visit(Field::sensors_enabled_mask, 0, enabled_mask);
  }

  for (std::size_t i = 0; i < sensor_sigma_pa.size(); ++i) {
    visit(Field::sensor_sigma_pa, static_cast<std::uint8_t>(i), sensor_sigma_pa[i]);
  }

  {
    auto& [current_points, pressure_points, current_ma, pressure_diff_pa, fraction] = valve_characteristic;
    visit(Field::valve_characteristic_current_points, 0, current_points);
    visit(Field::valve_characteristic_pressure_points, 0, pressure_points);
    for (std::size_t i = 0; i < current_ma.size(); ++i) {
      visit(Field::valve_characteristic_current_ma, static_cast<std::uint8_t>(i), current_ma[i]);
    }
    for (std::size_t p = 0; p < pressure_diff_pa.size(); ++p) {
      visit(Field::valve_characteristic_pressure_diff_pa, static_cast<std::uint8_t>(p), pressure_diff_pa[p]);
    }
    for (std::size_t p = 0; p < fraction.size(); ++p) {
      for (std::size_t i = 0; i < fraction[p].size(); ++i) {
        visit(Field::valve_characteristic_fraction, static_cast<std::uint8_t>(p * io::kMaxCurrentPoints + i),
              fraction[p][i]);
      }
    }
  }

  for (std::size_t v = 0; v < valves.size(); ++v) {
    auto& [max_conductance, full_scale_current, full_scale_code] = valves[v];
    visit(Field::valves_max_conductance_kg_per_pa_s, static_cast<std::uint8_t>(v), max_conductance);
    visit(Field::valves_full_scale_current_ma, static_cast<std::uint8_t>(v), full_scale_current);
    visit(Field::valves_full_scale_code, static_cast<std::uint8_t>(v), full_scale_code);
  }

  for (int v = 0; v < layout::kGasValveCount; ++v) {
    visit(Field::cushion_conductances, static_cast<std::uint8_t>(v), cushion_conductances(v));
  }

  {
    auto& [gas_flow_relative, gas_flow_floor, liquid_flow, gas_mass_drift, prior_liquid, prior_sigma, gate,
           path_prior_sigma, path_walk, path_min, path_max] = ekf;
    visit(Field::ekf_gas_flow_relative, 0, gas_flow_relative);
    visit(Field::ekf_gas_flow_floor_kg_per_s, 0, gas_flow_floor);
    visit(Field::ekf_liquid_flow_m3_per_s, 0, liquid_flow);
    visit(Field::ekf_gas_mass_drift_kg_per_s, 0, gas_mass_drift);
    for (std::size_t i = 0; i < prior_liquid.size(); ++i) {
      visit(Field::ekf_prior_liquid_m3, static_cast<std::uint8_t>(i), prior_liquid[i]);
    }
    visit(Field::ekf_prior_liquid_sigma_m3, 0, prior_sigma);
    visit(Field::ekf_innovation_gate_sigma, 0, gate);
    visit(Field::ekf_path_conductance_prior_sigma, 0, path_prior_sigma);
    visit(Field::ekf_path_conductance_walk_per_sqrt_s, 0, path_walk);
    visit(Field::ekf_path_conductance_min, 0, path_min);
    visit(Field::ekf_path_conductance_max, 0, path_max);
  }

  {
    auto& [heart_rate, v_max, v_min, ejection, fill_fraction] = reference;
    visit(Field::reference_heart_rate_bpm, 0, heart_rate);
    visit(Field::reference_v_max_m3, 0, v_max);
    visit(Field::reference_v_min_m3, 0, v_min);
    visit(Field::reference_ejection_s_per_sqrt_s, 0, ejection);
    visit(Field::reference_fill_fraction_of_diastole, 0, fill_fraction);
  }

  visit(Field::p1_ref_gauge_pa, 0, p1_ref_gauge_pa);
  visit(Field::controller, 0, controller);

  {
    auto& [a_volume, a_pressure, a_p1] = fbl;
    visit(Field::fbl_a_volume, 0, a_volume);
    visit(Field::fbl_a_pressure, 0, a_pressure);
    visit(Field::fbl_a_p1, 0, a_p1);
  }
  {
    auto& [a_e_lv, a_e_p1, sign] = paper;
    visit(Field::paper_a_e_lv, 0, a_e_lv);
    visit(Field::paper_a_e_p1, 0, a_e_p1);
    visit(Field::paper_sign, 0, sign);
  }
  {
    auto& [max_tank, max_balance, min_lv, max_lv, max_missing, max_rejected] = safety;
    visit(Field::safety_max_tank_gauge_pa, 0, max_tank);
    visit(Field::safety_max_balance_gauge_pa, 0, max_balance);
    visit(Field::safety_min_lv_volume_m3, 0, min_lv);
    visit(Field::safety_max_lv_volume_m3, 0, max_lv);
    visit(Field::safety_max_missing_steps, 0, max_missing);
    visit(Field::safety_max_rejected_steps, 0, max_rejected);
  }
}

// ---------------------------------------------------------------------------
// Byte packing, little-endian, one byte at a time.

namespace detail {

class BlobWriter {
 public:
  constexpr explicit BlobWriter(std::span<std::uint8_t> out) noexcept : out_{out} {}

  constexpr void u8(std::uint8_t value) noexcept {
    if (position_ < out_.size()) out_[position_] = value;
    ++position_;
  }
  constexpr void u16(std::uint16_t value) noexcept {
    u8(static_cast<std::uint8_t>(value));
    u8(static_cast<std::uint8_t>(value >> 8));
  }
  constexpr void u32(std::uint32_t value) noexcept {
    for (int shift = 0; shift < 32; shift += 8) u8(static_cast<std::uint8_t>(value >> shift));
  }

  template <class T>
  constexpr void field(const T& value) noexcept {
    if constexpr (std::is_same_v<T, float>) {
      u32(std::bit_cast<std::uint32_t>(value));
    } else if constexpr (std::is_same_v<T, std::uint16_t>) {
      u16(value);
    } else if constexpr (std::is_same_v<T, std::uint8_t> || std::is_same_v<T, int>) {
      u8(static_cast<std::uint8_t>(value));
    } else {
      static_assert(std::is_enum_v<T>, "field type has no wire encoding");
      u8(static_cast<std::uint8_t>(value));
    }
  }

  [[nodiscard]] constexpr std::size_t position() const noexcept { return position_; }

 private:
  std::span<std::uint8_t> out_;
  std::size_t position_ = 0;
};

class BlobReader {
 public:
  constexpr explicit BlobReader(std::span<const std::uint8_t> in) noexcept : in_{in} {}

  constexpr std::uint8_t u8() noexcept { return position_ < in_.size() ? in_[position_++] : std::uint8_t{0}; }
  constexpr std::uint16_t u16() noexcept {
    const std::uint16_t low = u8();
    return static_cast<std::uint16_t>(low | (std::uint16_t{u8()} << 8));
  }
  constexpr std::uint32_t u32() noexcept {
    std::uint32_t value = 0;
    for (int shift = 0; shift < 32; shift += 8) value |= std::uint32_t{u8()} << shift;
    return value;
  }

  template <class T>
  constexpr void field(T& value) noexcept {
    if constexpr (std::is_same_v<T, float>) {
      value = std::bit_cast<float>(u32());
    } else if constexpr (std::is_same_v<T, std::uint16_t>) {
      value = u16();
    } else if constexpr (std::is_same_v<T, std::uint8_t> || std::is_same_v<T, int>) {
      value = static_cast<T>(u8());
    } else {
      static_assert(std::is_enum_v<T>, "field type has no wire encoding");
      value = static_cast<T>(u8());  // any byte; validate() judges it
    }
  }

 private:
  std::span<const std::uint8_t> in_;
  std::size_t position_ = 0;
};

constexpr bool is_finite(float value) noexcept {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(value);
  return (bits & 0x7F80'0000u) != 0x7F80'0000u;
}

constexpr bool is_positive_zero(float value) noexcept { return std::bit_cast<std::uint32_t>(value) == 0; }

constexpr std::uint16_t read_u16(std::span<const std::uint8_t> bytes, std::size_t at) noexcept {
  return static_cast<std::uint16_t>(bytes[at] | (bytes[at + 1] << 8));
}

constexpr std::uint32_t read_u32(std::span<const std::uint8_t> bytes, std::size_t at) noexcept {
  return std::uint32_t{bytes[at]} | (std::uint32_t{bytes[at + 1]} << 8) | (std::uint32_t{bytes[at + 2]} << 16) |
         (std::uint32_t{bytes[at + 3]} << 24);
}

}  // namespace detail

// ---------------------------------------------------------------------------
// Field ranges. The first violation in wire order is reported.

namespace detail {

struct Check {
  DecodeError first{};
  constexpr bool failed() const noexcept { return !first.ok(); }
  // Records `error` at (field, index) unless `ok` or an earlier check failed.
  [[gnu::noinline]] constexpr void require(bool ok, BlobError error, Field field, std::size_t index = 0) noexcept {
    if (!ok && first.ok()) first = {error, field, static_cast<std::uint8_t>(index)};
  }
};

constexpr bool in_unit_interval(float x) noexcept { return x >= 0.0f && x <= 1.0f; }
constexpr bool stable_gain(float a) noexcept { return a > -1.0f && a < 1.0f; }

}  // namespace detail

[[nodiscard, gnu::cold]] inline DecodeError validate(const Config& c) noexcept {
  using detail::Check;
  using detail::in_unit_interval;
  using detail::stable_gain;
  using BE = BlobError;
  Check check;

  // Every float finite, first of all: the range checks below assume it.
  visit_fields(c, [&](Field field, std::uint8_t index, const auto& value) {
    if constexpr (std::is_same_v<std::remove_cvref_t<decltype(value)>, float>) {
      check.require(detail::is_finite(value), BE::not_finite, field, index);
    }
  });
  if (check.failed()) return check.first;

  const auto& b = c.bench;
  check.require(b.gas_constant_j_per_kg_k > 0.0f, BE::out_of_range, Field::bench_gas_constant_j_per_kg_k);
  check.require(b.temperature_k > 0.0f, BE::out_of_range, Field::bench_temperature_k);
  check.require(b.liquid_density_kg_per_m3 > 0.0f, BE::out_of_range, Field::bench_liquid_density_kg_per_m3);
  check.require(b.gravity_m_per_s2 > 0.0f, BE::out_of_range, Field::bench_gravity_m_per_s2);
  check.require(b.atmospheric_pressure_pa > 0.0f, BE::out_of_range, Field::bench_atmospheric_pressure_pa);
  check.require(b.compressor_pressure_pa > b.atmospheric_pressure_pa, BE::out_of_range,
                Field::bench_compressor_pressure_pa);
  check.require(b.balance_tank_volume_m3 > 0.0f, BE::out_of_range, Field::bench_balance_tank_volume_m3);
  check.require(b.lv.total_volume_m3 > 0.0f, BE::out_of_range, Field::bench_lv_total_volume_m3);
  check.require(b.lv.cross_section_m2 > 0.0f, BE::out_of_range, Field::bench_lv_cross_section_m2);
  check.require(b.ao.total_volume_m3 > 0.0f, BE::out_of_range, Field::bench_ao_total_volume_m3);
  check.require(b.ao.cross_section_m2 > 0.0f, BE::out_of_range, Field::bench_ao_cross_section_m2);
  check.require(b.la.total_volume_m3 > 0.0f, BE::out_of_range, Field::bench_la_total_volume_m3);
  check.require(b.la.cross_section_m2 > 0.0f, BE::out_of_range, Field::bench_la_cross_section_m2);
  check.require(b.mitral_resistance_pa_s_per_m3 > 0.0f, BE::out_of_range, Field::bench_mitral_resistance_pa_s_per_m3);
  check.require(b.aortic_resistance_pa_s_per_m3 > 0.0f, BE::out_of_range, Field::bench_aortic_resistance_pa_s_per_m3);
  check.require(b.systemic_resistance_pa_s_per_m3 > 0.0f, BE::out_of_range,
                Field::bench_systemic_resistance_pa_s_per_m3);

  check.require(c.control_period_s > 0.0f && c.control_period_s <= 0.1f, BE::out_of_range, Field::control_period_s);

  for (std::size_t i = 0; i < c.sensors.channels.size(); ++i) {
    check.require(c.sensors.channels[i].gain_pa_per_count > 0.0f, BE::out_of_range, Field::sensors_gain_pa_per_count,
                  i);
  }
  check.require(c.sensors.full_scale_counts > 1, BE::out_of_range, Field::sensors_full_scale_counts);
  check.require((c.sensors.enabled_mask & ~layout::kAllChannelsMask) == 0, BE::out_of_range, Field::sensors_enabled_mask);
  for (std::size_t i = 0; i < c.sensor_sigma_pa.size(); ++i) {
    check.require(c.sensor_sigma_pa[i] > 0.0f, BE::out_of_range, Field::sensor_sigma_pa, i);
  }

  // Valve characteristic: counts within the arrays, grids rising strictly,
  // the current grid from 0 mA, fractions in [0, 1], zero at 0 mA (a closed
  // valve does not leak), never falling with current (so it inverts), and
  // every unused entry +0.
  const auto& map = c.valve_characteristic;
  check.require(map.current_points >= 2 && map.current_points <= io::kMaxCurrentPoints, BE::out_of_range,
                Field::valve_characteristic_current_points);
  check.require(map.pressure_points >= 1 && map.pressure_points <= io::kMaxPressurePoints, BE::out_of_range,
                Field::valve_characteristic_pressure_points);
  if (check.failed()) return check.first;
  const auto currents = static_cast<std::size_t>(map.current_points);
  const auto pressures = static_cast<std::size_t>(map.pressure_points);
  for (std::size_t i = 0; i < map.current_ma.size(); ++i) {
    if (i >= currents) {
      check.require(detail::is_positive_zero(map.current_ma[i]), BE::unused_entry_not_zero,
                    Field::valve_characteristic_current_ma, i);
    } else if (i == 0) {
      check.require(map.current_ma[0] == 0.0f, BE::out_of_range, Field::valve_characteristic_current_ma, 0);
    } else {
      check.require(map.current_ma[i] > map.current_ma[i - 1], BE::not_ascending, Field::valve_characteristic_current_ma,
                    i);
    }
  }
  for (std::size_t p = 0; p < map.pressure_diff_pa.size(); ++p) {
    if (p >= pressures) {
      check.require(detail::is_positive_zero(map.pressure_diff_pa[p]), BE::unused_entry_not_zero,
                    Field::valve_characteristic_pressure_diff_pa, p);
    } else if (p == 0) {
      check.require(map.pressure_diff_pa[0] >= 0.0f, BE::out_of_range, Field::valve_characteristic_pressure_diff_pa, 0);
    } else {
      check.require(map.pressure_diff_pa[p] > map.pressure_diff_pa[p - 1], BE::not_ascending,
                    Field::valve_characteristic_pressure_diff_pa, p);
    }
  }
  for (std::size_t p = 0; p < map.fraction.size(); ++p) {
    for (std::size_t i = 0; i < map.fraction[p].size(); ++i) {
      const float f = map.fraction[p][i];
      const std::size_t index = p * io::kMaxCurrentPoints + i;
      if (p >= pressures || i >= currents) {
        check.require(detail::is_positive_zero(f), BE::unused_entry_not_zero, Field::valve_characteristic_fraction,
                      index);
      } else if (i == 0) {
        check.require(f == 0.0f, BE::out_of_range, Field::valve_characteristic_fraction, index);
      } else {
        check.require(in_unit_interval(f), BE::out_of_range, Field::valve_characteristic_fraction, index);
        check.require(f >= map.fraction[p][i - 1], BE::not_ascending, Field::valve_characteristic_fraction, index);
        if (i + 1 == currents) {  // a valve that never opens cannot be inverted
          check.require(f > 0.0f, BE::out_of_range, Field::valve_characteristic_fraction, index);
        }
      }
    }
  }

  for (std::size_t v = 0; v < c.valves.size(); ++v) {
    const auto& valve = c.valves[v];
    check.require(valve.max_conductance_kg_per_pa_s > 0.0f, BE::out_of_range,
                  Field::valves_max_conductance_kg_per_pa_s, v);
    check.require(valve.full_scale_current_ma > 0.0f, BE::out_of_range, Field::valves_full_scale_current_ma, v);
    check.require(valve.full_scale_code > 0, BE::out_of_range, Field::valves_full_scale_code, v);
  }
  for (int v = 0; v < layout::kGasValveCount; ++v) {
    const float held = c.cushion_conductances(v);
    check.require(held >= 0.0f && held <= c.valves[static_cast<std::size_t>(v)].max_conductance_kg_per_pa_s,
                  BE::out_of_range, Field::cushion_conductances, static_cast<std::size_t>(v));
  }

  const auto& e = c.ekf;
  check.require(e.gas_flow_relative >= 0.0f, BE::out_of_range, Field::ekf_gas_flow_relative);
  check.require(e.gas_flow_floor_kg_per_s >= 0.0f, BE::out_of_range, Field::ekf_gas_flow_floor_kg_per_s);
  check.require(e.liquid_flow_m3_per_s >= 0.0f, BE::out_of_range, Field::ekf_liquid_flow_m3_per_s);
  check.require(e.gas_mass_drift_kg_per_s > 0.0f, BE::out_of_range, Field::ekf_gas_mass_drift_kg_per_s);
  const std::array<float, 3> tank_volumes{b.lv.total_volume_m3, b.ao.total_volume_m3, b.la.total_volume_m3};
  for (std::size_t i = 0; i < e.prior_liquid_m3.size(); ++i) {
    check.require(e.prior_liquid_m3[i] > 0.0f && e.prior_liquid_m3[i] < tank_volumes[i], BE::out_of_range,
                  Field::ekf_prior_liquid_m3, i);
  }
  check.require(e.prior_liquid_sigma_m3 > 0.0f, BE::out_of_range, Field::ekf_prior_liquid_sigma_m3);
  check.require(e.innovation_gate_sigma > 0.0f, BE::out_of_range, Field::ekf_innovation_gate_sigma);
  // Same ranges as the scenario keys (docs/formats.md).
  check.require(e.path_conductance_prior_sigma >= 0.0f && e.path_conductance_prior_sigma <= 10.0f, BE::out_of_range,
                Field::ekf_path_conductance_prior_sigma);
  check.require(e.path_conductance_walk_per_sqrt_s >= 0.0f && e.path_conductance_walk_per_sqrt_s <= 10.0f,
                BE::out_of_range, Field::ekf_path_conductance_walk_per_sqrt_s);
  check.require(e.path_conductance_min >= 1.0e-3f && e.path_conductance_min <= 1.0f, BE::out_of_range,
                Field::ekf_path_conductance_min);
  check.require(e.path_conductance_max >= 1.0f && e.path_conductance_max <= 1.0e3f, BE::out_of_range,
                Field::ekf_path_conductance_max);

  // The reference as apply_command() would accept it.
  const auto& r = c.reference;
  const auto& s = c.safety;
  check.require(r.heart_rate_bpm >= control::kMinHeartRateBpm && r.heart_rate_bpm <= control::kMaxHeartRateBpm,
                BE::out_of_range,
                Field::reference_heart_rate_bpm);
  check.require(r.v_max_m3 < s.max_lv_volume_m3 && r.v_max_m3 < b.lv.total_volume_m3, BE::out_of_range,
                Field::reference_v_max_m3);
  check.require(r.v_min_m3 > s.min_lv_volume_m3 && r.v_min_m3 < r.v_max_m3, BE::out_of_range,
                Field::reference_v_min_m3);
  check.require(r.ejection_s_per_sqrt_s > 0.0f && r.ejection_s_per_sqrt_s <= control::kMaxEjectionSPerSqrtS,
                BE::out_of_range,
                Field::reference_ejection_s_per_sqrt_s);
  check.require(r.fill_fraction_of_diastole > 0.0f && in_unit_interval(r.fill_fraction_of_diastole), BE::out_of_range,
                Field::reference_fill_fraction_of_diastole);
  check.require(c.p1_ref_gauge_pa >= 0.0f && c.p1_ref_gauge_pa < s.max_balance_gauge_pa &&
                    c.p1_ref_gauge_pa + b.atmospheric_pressure_pa < b.compressor_pressure_pa,
                BE::out_of_range, Field::p1_ref_gauge_pa);

  check.require(c.controller == control::ControllerKind::fbl || c.controller == control::ControllerKind::paper,
                BE::out_of_range, Field::controller);
  check.require(stable_gain(c.fbl.a_volume), BE::out_of_range, Field::fbl_a_volume);
  check.require(stable_gain(c.fbl.a_pressure), BE::out_of_range, Field::fbl_a_pressure);
  check.require(stable_gain(c.fbl.a_p1), BE::out_of_range, Field::fbl_a_p1);
  check.require(stable_gain(c.paper.a_e_lv), BE::out_of_range, Field::paper_a_e_lv);
  check.require(stable_gain(c.paper.a_e_p1), BE::out_of_range, Field::paper_a_e_p1);
  check.require(c.paper.sign == control::PaperSign::printed || c.paper.sign == control::PaperSign::corrected,
                BE::out_of_range, Field::paper_sign);

  check.require(s.max_tank_gauge_pa > 0.0f, BE::out_of_range, Field::safety_max_tank_gauge_pa);
  check.require(s.max_balance_gauge_pa > 0.0f, BE::out_of_range, Field::safety_max_balance_gauge_pa);
  check.require(s.min_lv_volume_m3 > 0.0f, BE::out_of_range, Field::safety_min_lv_volume_m3);
  // The supervisor's run counters stop at 0xFFFF; a limit there could never be passed.
  check.require(s.max_missing_steps < 0xFFFF, BE::out_of_range, Field::safety_max_missing_steps);
  check.require(s.max_rejected_steps < 0xFFFF, BE::out_of_range, Field::safety_max_rejected_steps);
  check.require(s.max_lv_volume_m3 > s.min_lv_volume_m3 && s.max_lv_volume_m3 <= b.lv.total_volume_m3,
                BE::out_of_range, Field::safety_max_lv_volume_m3);
  return check.first;
}

// ---------------------------------------------------------------------------
// What a board fixes, which a configuration for it must agree with.

struct BoardConstraints {
  float control_period_s = 0.0f;            // the board's control tick
  std::uint16_t adc_full_scale_counts = 0;  // sensors.full_scale_counts
  std::uint16_t valve_full_scale_code = 0;  // every valves[i].full_scale_code
  float valve_full_scale_current_ma = 0.0f;  // every valves[i].full_scale_current_ma
};

namespace detail {
// Within a few ulps: the values come from different float computations of
// the same decimal numbers.
constexpr bool agrees(float config_value, float board_value) noexcept {
  const float difference = config_value > board_value ? config_value - board_value : board_value - config_value;
  return difference <= 1.0e-6f * (board_value > 0.0f ? board_value : -board_value);
}
}  // namespace detail

[[nodiscard, gnu::cold]] inline DecodeError check_board(const Config& c, const BoardConstraints& board) noexcept {
  detail::Check check;
  check.require(detail::agrees(c.control_period_s, board.control_period_s), BlobError::board_mismatch,
                Field::control_period_s);
  check.require(c.sensors.full_scale_counts == board.adc_full_scale_counts, BlobError::board_mismatch,
                Field::sensors_full_scale_counts);
  for (std::size_t v = 0; v < c.valves.size(); ++v) {
    check.require(detail::agrees(c.valves[v].full_scale_current_ma, board.valve_full_scale_current_ma),
                  BlobError::board_mismatch, Field::valves_full_scale_current_ma, v);
    check.require(c.valves[v].full_scale_code == board.valve_full_scale_code, BlobError::board_mismatch,
                  Field::valves_full_scale_code, v);
  }
  return check.first;
}

// ---------------------------------------------------------------------------
// Encoding and decoding.

struct EncodeResult {
  DecodeError error{};      // why the configuration was not encoded
  std::size_t size = 0;     // kBlobSize when ok
  std::uint16_t crc = 0;    // the blob's CRC (Hello::config_crc)

  [[nodiscard]] constexpr bool ok() const noexcept { return error.ok(); }
};

namespace detail {

// Writes the blob of `c` whatever its values (tests use it to build invalid
// blobs). `out` must hold kBlobSize bytes.
[[gnu::cold]] inline std::uint16_t encode_unchecked(const Config& c, std::span<std::uint8_t> out) noexcept {
  BlobWriter writer{out};
  writer.u32(kBlobMagic);
  writer.u16(kFormatVersion);
  writer.u16(static_cast<std::uint16_t>(kBlobSize));
  visit_fields(c, [&](Field, std::uint8_t, const auto& value) { writer.field(value); });
  const std::uint16_t crc = telemetry::crc16::compute(out.first(kBlobSize - kBlobCrcSize));
  writer.u16(crc);
  return crc;
}

}  // namespace detail

// The blob of a valid configuration into out[0, kBlobSize). An invalid
// configuration (validate()) or a short buffer writes nothing.
[[nodiscard, gnu::cold]] inline EncodeResult encode(const Config& c, std::span<std::uint8_t> out) noexcept {
  EncodeResult result{};
  if (out.size() < kBlobSize) {
    result.error = {BlobError::too_short, Field::none, 0};
    return result;
  }
  result.error = validate(c);
  if (!result.ok()) return result;
  result.crc = detail::encode_unchecked(c, out);
  result.size = kBlobSize;
  return result;
}

struct DecodeResult {
  DecodeError error{};
  std::uint16_t crc = 0;  // the blob's CRC once it matched

  [[nodiscard]] constexpr bool ok() const noexcept { return error.ok(); }
};

// Reads a blob from the start of `bytes` (which may be longer, e.g. a flash
// slot) into `out`. On error `out` is unspecified: decode into a scratch
// configuration and keep the one in use until this returns ok.
[[nodiscard, gnu::cold]] inline DecodeResult decode(std::span<const std::uint8_t> bytes, Config& out) noexcept {
  DecodeResult result{};
  auto fail = [&](BlobError error) {
    result.error = {error, Field::none, 0};
    return result;
  };
  if (bytes.size() < kBlobHeaderSize) return fail(BlobError::too_short);
  if (detail::read_u32(bytes, 0) != kBlobMagic) return fail(BlobError::bad_magic);
  if (detail::read_u16(bytes, 4) != kFormatVersion) return fail(BlobError::unsupported_format_version);
  if (detail::read_u16(bytes, 6) != kBlobSize) return fail(BlobError::bad_length);
  if (bytes.size() < kBlobSize) return fail(BlobError::too_short);
  const std::size_t crc_offset = kBlobSize - kBlobCrcSize;
  const std::uint16_t crc = telemetry::crc16::compute(bytes.first(crc_offset));
  if (detail::read_u16(bytes, crc_offset) != crc) return fail(BlobError::crc_mismatch);
  result.crc = crc;

  detail::BlobReader reader{bytes.subspan(kBlobHeaderSize, kPayloadSize)};
  visit_fields(out, [&](Field, std::uint8_t, auto& value) { reader.field(value); });
  result.error = validate(out);
  return result;
}

// decode() and check_board(): the configuration is valid and fits the board.
[[nodiscard, gnu::cold]] inline DecodeResult decode_for_board(std::span<const std::uint8_t> bytes,
                                                      const BoardConstraints& board, Config& out) noexcept {
  DecodeResult result = decode(bytes, out);
  if (result.ok()) result.error = check_board(out, board);
  return result;
}

// ---------------------------------------------------------------------------
// Two configuration slots.
//
//   slot:  slot_magic u32 | sequence u32 | header_crc16 u16 | blob
//
// header_crc16 covers slot_magic and sequence. A writer erases the older
// slot, programs it with sequence = newest + 1 and verifies it; a power loss
// at any point leaves the other slot intact, and the selection below never
// takes a half-written slot (its magic, header CRC or blob CRC fail).

inline constexpr std::uint32_t kSlotMagic = 0x544C'5348;  // bytes 'H' 'S' 'L' 'T'
inline constexpr std::size_t kSlotHeaderSize = 10;
inline constexpr std::size_t kSlotSize = kSlotHeaderSize + kBlobSize;

enum class SlotError : std::uint8_t {
  none = 0,
  too_short = 1,            // the span cannot hold a slot
  erased = 2,               // header reads all 0xFF: never written
  bad_magic = 3,            // something else is stored there
  header_crc_mismatch = 4,  // header corrupted (or half written)
  invalid_blob = 5,         // see SlotReport::blob
};

[[nodiscard]] constexpr const char* to_string(SlotError error) noexcept {
  switch (error) {
    case SlotError::none: return "none";
    case SlotError::too_short: return "too_short";
    case SlotError::erased: return "erased";
    case SlotError::bad_magic: return "bad_magic";
    case SlotError::header_crc_mismatch: return "header_crc_mismatch";
    case SlotError::invalid_blob: return "invalid_blob";
  }
  return "unknown slot error";
}

struct SlotReport {
  SlotError error = SlotError::too_short;
  DecodeError blob{};         // when error == invalid_blob
  std::uint32_t sequence = 0;  // when the header is intact
  std::uint16_t config_crc = 0;

  [[nodiscard]] constexpr bool valid() const noexcept { return error == SlotError::none; }
};

// Writes a slot holding `blob` (a valid blob, kBlobSize bytes) into out[0, kSlotSize).
[[nodiscard]] constexpr bool encode_slot(std::uint32_t sequence, std::span<const std::uint8_t> blob,
                                         std::span<std::uint8_t> out) noexcept {
  if (blob.size() < kBlobSize || out.size() < kSlotSize) return false;
  detail::BlobWriter writer{out};
  writer.u32(kSlotMagic);
  writer.u32(sequence);
  writer.u16(telemetry::crc16::compute(out.first(8)));
  for (std::size_t i = 0; i < kBlobSize; ++i) writer.u8(blob[i]);
  return true;
}

// Checks one slot; decodes its configuration into `out` (unspecified unless valid).
[[nodiscard, gnu::cold]] inline SlotReport check_slot(std::span<const std::uint8_t> slot, const BoardConstraints& board,
                                              Config& out) noexcept {
  SlotReport report{};
  if (slot.size() < kSlotSize) return report;
  bool erased = true;
  for (std::size_t i = 0; i < kSlotHeaderSize; ++i) erased = erased && slot[i] == 0xFF;
  if (erased) {
    report.error = SlotError::erased;
    return report;
  }
  if (detail::read_u32(slot, 0) != kSlotMagic) {
    report.error = SlotError::bad_magic;
    return report;
  }
  if (detail::read_u16(slot, 8) != telemetry::crc16::compute(slot.first(8))) {
    report.error = SlotError::header_crc_mismatch;
    return report;
  }
  report.sequence = detail::read_u32(slot, 4);
  const DecodeResult blob = decode_for_board(slot.subspan(kSlotHeaderSize, kBlobSize), board, out);
  report.blob = blob.error;
  report.config_crc = blob.crc;
  report.error = blob.ok() ? SlotError::none : SlotError::invalid_blob;
  return report;
}

enum class ConfigSource : std::uint8_t {
  none = 0,               // nothing valid, not even the defaults: the board must not run
  slot_a = 1,
  slot_b = 2,
  built_in_defaults = 3,  // no valid slot
};

struct ConfigSelection {
  ConfigSource source = ConfigSource::none;
  std::uint16_t config_crc = 0;  // of the configuration in `out`
  std::uint32_t sequence = 0;    // of the chosen slot
  std::uint16_t status_bits = 0;  // telemetry::status_bits::kConfigFallback when the defaults are used
  std::array<SlotReport, 2> slots{};
  DecodeError defaults_error{};  // why the defaults were refused (source == none)

  [[nodiscard]] constexpr bool ok() const noexcept { return source != ConfigSource::none; }
};

// The configuration to run: the valid slot with the newer sequence number
// (slot A on a tie), else the built-in default blob with kConfigFallback
// set, else none. A slot counts as valid only if its blob also fits the
// board. `out` receives the chosen configuration (unspecified if none).
[[nodiscard, gnu::cold]] inline ConfigSelection select_config(std::span<const std::uint8_t> slot_a,
                                                      std::span<const std::uint8_t> slot_b,
                                                      std::span<const std::uint8_t> default_blob,
                                                      const BoardConstraints& board, Config& out) noexcept {
  ConfigSelection selection{};
  selection.slots[0] = check_slot(slot_a, board, out);
  selection.slots[1] = check_slot(slot_b, board, out);
  const SlotReport& a = selection.slots[0];
  const SlotReport& b = selection.slots[1];
  if (a.valid() || b.valid()) {
    // Serial-number order (RFC 1982): b is newer when b − a, wrapped, is in
    // (0, 2³¹), so the writer's newest + 1 still wins after 2³² − 1.
    const bool b_newer = b.sequence != a.sequence && (b.sequence - a.sequence) < 0x80000000u;
    const bool take_b = b.valid() && (!a.valid() || b_newer);
    const SlotReport& chosen = take_b ? b : a;
    // `out` holds the last slot checked; decode the winner again if that was not it.
    if (!take_b) (void)check_slot(slot_a, board, out);
    selection.source = take_b ? ConfigSource::slot_b : ConfigSource::slot_a;
    selection.config_crc = chosen.config_crc;
    selection.sequence = chosen.sequence;
    return selection;
  }
  const DecodeResult defaults = decode_for_board(default_blob, board, out);
  if (!defaults.ok()) {
    selection.defaults_error = defaults.error;
    return selection;
  }
  selection.source = ConfigSource::built_in_defaults;
  selection.config_crc = defaults.crc;
  selection.status_bits = telemetry::status_bits::kConfigFallback;
  return selection;
}

}  // namespace hmcl::config
