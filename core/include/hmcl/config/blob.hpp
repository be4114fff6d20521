// The controller's configuration (control::ControlConfig<float>) as a byte
// blob: what the host uploads over the serial link (ConfigChunk frames),
// what the board carries as its built-in default, and what each of the two
// configuration slots in flash will hold (docs/formats.md, "Configuration
// blob"; the slots are config/config_slots.hpp).
//
//   blob:  magic u32 | format_version u16 | blob_length u16 | payload | crc16 u16
//
// Every multi-byte field is little-endian, floats travel as their IEEE-754
// binary32 bits, and the CRC (CRC-16/CCITT-FALSE, telemetry/crc16.hpp, the
// same as the serial frames') covers every byte before it. blob_length is the
// whole blob, CRC included. docs/formats.md ("Configuration blob") lists the
// payload field by field.
//
// The payload has a fixed layout for a format version: every field of the
// field table (config/field_table.hpp), in its order, including the unused
// tail of the fixed-size valve-characteristic arrays (which must be zero, so
// equal configurations always give equal bytes and equal CRCs). A field
// added to the table changes kPayloadSize: kFormatVersion must be raised.
//
// decode() checks, in this order: size, magic, format version, length, CRC,
// then every field's range (validate()), and names the first field that is
// wrong. The round trip decode(encode(c)) reproduces c bit for bit. A blob
// of an older format version (down to kOldestFormatVersion) decodes too:
// the fields it does not have take their defaults from the table.
//
// Freestanding: no heap, no exceptions, fixed buffers, errors as values.
// The functions that touch a whole configuration are [[gnu::cold]]: they run
// at boot and per upload, never in the control loop, so the compiler
// optimises them for size (fully unrolled, the checks alone were 22 KiB of
// flash at -O3).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <utility>

#include "hmcl/codec/little_endian.hpp"
#include "hmcl/config/blob_error.hpp"
#include "hmcl/config/board_constraints.hpp"
#include "hmcl/config/validate.hpp"
#include "hmcl/config/visit_fields.hpp"
#include "hmcl/telemetry/crc16.hpp"

namespace hmcl::config {

inline constexpr std::uint32_t kBlobMagic = 0x4743'4D48;  // bytes 'H' 'M' 'C' 'G' on the wire
inline constexpr std::size_t kBlobHeaderSize = 8;  // magic, format_version, blob_length
inline constexpr std::size_t kBlobCrcSize = 2;

namespace detail {

// A field's value as it travels: floats and u16 as themselves, the point
// counts (int) and enums as one byte.
template <class V>
constexpr auto wire_value(const V& value) noexcept {
  if constexpr (std::is_same_v<V, float> || std::is_same_v<V, std::uint16_t> || std::is_same_v<V, std::uint8_t>) {
    return value;
  } else {
    static_assert(std::is_enum_v<V> || std::is_same_v<V, int>, "field type has no wire encoding");
    return static_cast<std::uint8_t>(value);
  }
}

template <class V>
constexpr void read_wire_value(codec::ByteReader& reader, V& value) noexcept {
  decltype(wire_value(value)) wire{};
  reader(wire);
  value = static_cast<V>(wire);  // any byte; validate() judges it
}

template <class Access>
constexpr std::size_t wire_size_of(Access access) noexcept {
  using Value = std::remove_cvref_t<decltype(access(std::declval<Config&>(), std::size_t{}))>;
  return sizeof(decltype(wire_value(std::declval<Value>())));
}

// Bytes one element of each field takes on the wire, indexed by Field − 1.
inline constexpr std::size_t kWireSizes[] = {
#define HMCL_WIRE_SIZE(id, since, path, count, access, ...) \
  wire_size_of([](auto& c, [[maybe_unused]] std::size_t i) -> decltype(auto) { return (access); }),
#define HMCL_RECORD_WIRE_SIZES(count, LIST) LIST(HMCL_WIRE_SIZE)
    HMCL_CONFIG_FIELDS(HMCL_WIRE_SIZE, HMCL_RECORD_WIRE_SIZES)
#undef HMCL_RECORD_WIRE_SIZES
#undef HMCL_WIRE_SIZE
};
static_assert(std::size(kWireSizes) == kFieldCount - 1);

}  // namespace detail

// Payload bytes of a format version: its fields' wire sizes, from the table.
[[nodiscard]] constexpr std::size_t payload_size(std::uint16_t format_version) noexcept {
  std::size_t size = 0;
  for (std::size_t f = 0; f < std::size(kFieldSpecs); ++f) {
    if (kFieldSpecs[f].since <= format_version) size += kFieldSpecs[f].count * detail::kWireSizes[f];
  }
  return size;
}

namespace detail {
constexpr std::array<std::uint16_t, kFormatVersion - kOldestFormatVersion + 1> payload_sizes() noexcept {
  std::array<std::uint16_t, kFormatVersion - kOldestFormatVersion + 1> sizes{};
  for (std::size_t v = 0; v < sizes.size(); ++v) {
    sizes[v] = static_cast<std::uint16_t>(payload_size(static_cast<std::uint16_t>(kOldestFormatVersion + v)));
  }
  return sizes;
}
inline constexpr auto kPayloadSizes = payload_sizes();
}  // namespace detail

// Whole blob bytes of a format version the board reads (kOldestFormatVersion..kFormatVersion).
[[nodiscard]] constexpr std::size_t blob_size(std::uint16_t format_version) noexcept {
  return kBlobHeaderSize + detail::kPayloadSizes[format_version - kOldestFormatVersion] + kBlobCrcSize;
}

// What a board writes: the newest format version.
inline constexpr std::size_t kPayloadSize = payload_size(kFormatVersion);
inline constexpr std::size_t kBlobSize = blob_size(kFormatVersion);
static_assert(payload_size(2) == 733, "format version 2, as released: its fields and their order are fixed");
static_assert(kBlobSize <= 0xFFFF, "blob_length is a u16");

namespace detail {
// A field newer than the blob being read starts at its default.
template <class V>
constexpr void set_default(Field field, V& value) noexcept {
  const float si = si_default(field);
  if constexpr (std::is_enum_v<V>) {
    value = static_cast<V>(static_cast<std::underlying_type_t<V>>(si));
  } else {
    value = static_cast<V>(si);
  }
}
}  // namespace detail

// ---------------------------------------------------------------------------
// Fitting a board.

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
  // A transducer line the calibration would not have produced from the
  // board's front end (an offset of 1e30 Pa, a gain of the wrong sign).
  const float nominal_span_pa = board.sensor_top_gauge_pa - board.sensor_bottom_gauge_pa;
  if (nominal_span_pa > 0.0f) {
    const auto& cal = c.calibration;
    for (std::size_t ch = 0; ch < c.sensors.channels.size(); ++ch) {
      const auto& line = c.sensors.channels[ch];
      const float offset_error = line.offset_pa - board.sensor_bottom_gauge_pa;
      check.require(offset_error <= cal.max_offset_pa && -offset_error <= cal.max_offset_pa, BlobError::board_mismatch,
                    Field::sensors_offset_pa, ch);
      const float span_error = line.gain_pa_per_count * static_cast<float>(c.sensors.full_scale_counts) / nominal_span_pa - 1.0f;
      check.require(span_error <= cal.max_span_error && -span_error <= cal.max_span_error, BlobError::board_mismatch,
                    Field::sensors_gain_pa_per_count, ch);
    }
  }
  // A board's transducers carry noise: a code repeated for long is a frozen
  // converter, which only this check sees.
  check.require(c.safety.max_frozen_steps != 0, BlobError::board_mismatch, Field::safety_max_frozen_steps);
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
  codec::ByteWriter writer{out.first(kBlobSize)};
  writer(kBlobMagic);
  writer(kFormatVersion);
  writer(static_cast<std::uint16_t>(kBlobSize));
  visit_fields([&](Field, std::uint8_t, const auto& value) { writer(wire_value(value)); }, c);
  const std::uint16_t crc = telemetry::crc16::compute(out.first(kBlobSize - kBlobCrcSize));
  writer(crc);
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
  codec::ByteReader header{bytes.first(kBlobHeaderSize)};
  std::uint32_t magic = 0;
  std::uint16_t format_version = 0, blob_length = 0;
  header(magic);
  header(format_version);
  header(blob_length);
  if (magic != kBlobMagic) return fail(BlobError::bad_magic);
  if (format_version < kOldestFormatVersion || format_version > kFormatVersion) {
    return fail(BlobError::unsupported_format_version);
  }
  const std::size_t size = blob_size(format_version);
  if (blob_length != size) return fail(BlobError::bad_length);
  if (bytes.size() < size) return fail(BlobError::too_short);
  const std::size_t crc_offset = size - kBlobCrcSize;
  const std::uint16_t crc = telemetry::crc16::compute(bytes.first(crc_offset));
  std::uint16_t stored_crc = 0;
  codec::ByteReader{bytes.subspan(crc_offset, kBlobCrcSize)}(stored_crc);
  if (stored_crc != crc) return fail(BlobError::crc_mismatch);
  result.crc = crc;

  codec::ByteReader reader{bytes.subspan(kBlobHeaderSize, size - kBlobHeaderSize - kBlobCrcSize)};
  visit_fields(
      [&](Field field, std::uint8_t, auto& value) {
        if (carried_in(field, format_version)) {
          detail::read_wire_value(reader, value);
        } else {
          detail::set_default(field, value);
        }
      },
      out);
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

}  // namespace hmcl::config
