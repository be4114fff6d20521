// What is wrong with a configuration (BlobError) and where (Field, and the
// element for arrays; for valve_characteristic.fraction the element is
// pressure_row * kMaxCurrentPoints + current_column).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/config/fields.hpp"
#include "hmcl/safety/protections.hpp"

namespace hmcl::config {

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
  board_mismatch = 10,             // valid, but not for this board (period, ADC, valve full scale, sensor lines)
  // sensors.enabled_mask leaves a protection without a channel (the index:
  // the lowest channel it lacks): one code per safety::Protection, in its order.
  blinds_tank_overpressure = 11,
  blinds_supply_overpressure = 12,
  blinds_head_cross_check = 13,
  blinds_liquid_balance = 14,
  blinds_gas_balance = 15,
  blinds_lv_volume_window = 16,
  blinds_ordered_venting = 17,
};
inline constexpr std::uint8_t kFirstBlindsProtectionError = 11;

[[nodiscard]] constexpr BlobError blinds(safety::Protection p) noexcept {
  return static_cast<BlobError>(kFirstBlindsProtectionError + static_cast<std::uint8_t>(p));
}
[[nodiscard]] constexpr bool is_blinds_protection(BlobError e) noexcept {
  const auto code = static_cast<std::uint8_t>(e);
  return code >= kFirstBlindsProtectionError && code < kFirstBlindsProtectionError + safety::kProtectionCount;
}
static_assert(blinds(safety::Protection::ordered_venting) == BlobError::blinds_ordered_venting);

struct DecodeError {
  BlobError error = BlobError::none;
  Field field = Field::none;
  std::uint8_t index = 0;  // element of an indexed field

  [[nodiscard]] constexpr bool ok() const noexcept { return error == BlobError::none; }
  friend constexpr bool operator==(const DecodeError&, const DecodeError&) = default;
};

[[nodiscard]] constexpr const char* to_string(BlobError error) noexcept {
  constexpr std::array<const char*, 18> kNames{
      "none",         "too_short",     "bad_magic",     "unsupported_format_version", "bad_length",    "crc_mismatch",
      "not_finite",   "out_of_range",  "not_ascending", "unused_entry_not_zero",      "board_mismatch",
      "blinds_tank_overpressure", "blinds_supply_overpressure", "blinds_head_cross_check", "blinds_liquid_balance",
      "blinds_gas_balance", "blinds_lv_volume_window", "blinds_ordered_venting"};
  const auto index = static_cast<std::size_t>(error);
  return index < kNames.size() ? kNames[index] : "unknown blob error";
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

// "valve_characteristic.fraction[2][3]: not_ascending" (a blinded protection:
// "sensors.enabled_mask: blinds_liquid_balance: channel 6 not enabled") into `out` (always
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
  if (is_blinds_protection(error.error)) {
    at = detail::append_text(out, at, ": channel ");
    const char digit[2] = {static_cast<char>('0' + error.index % 10u), '\0'};
    at = detail::append_text(out, at, digit);
    at = detail::append_text(out, at, " not enabled");
  }
  if (!out.empty()) out[at < out.size() ? at : out.size() - 1] = '\0';
  return at;
}

}  // namespace hmcl::config
