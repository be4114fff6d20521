// The configuration's fields as values: their numbers (Field), names, and
// everything else the table says of them (FieldSpec), derived from
// config/field_table.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hmcl/config/field_table.hpp"
#include "hmcl/units.hpp"

namespace hmcl::config {

using Config = control::ControlConfig<float>;

// none: an error of the blob's header, not of a field.
enum class Field : std::uint8_t {
  none = 0,
#define HMCL_FIELD_ENUMERATOR(id, ...) id,
#define HMCL_RECORD_ENUMERATORS(count, LIST) LIST(HMCL_FIELD_ENUMERATOR)
  HMCL_CONFIG_FIELDS(HMCL_FIELD_ENUMERATOR, HMCL_RECORD_ENUMERATORS)
#undef HMCL_RECORD_ENUMERATORS
#undef HMCL_FIELD_ENUMERATOR
};

struct FieldSpec {
  Field id;
  std::uint16_t since;  // blob format version that added the field
  const char* path;
  std::size_t count;
  const char* si_unit;
  Source source;
  const char* key;  // nullptr: derived
  KeyUnit key_unit;
  double lo, hi;
  Bounds bounds;
  double default_value;
  const char* doc;
};

// One spec per field, indexed by Field − 1.
inline constexpr FieldSpec kFieldSpecs[] = {
#define HMCL_FIELD_SPEC(id, since, path, count, access, si_unit, source, key, key_unit, lo, hi, bounds, default_value, \
                        doc)                                                                                     \
  {Field::id, since, path, static_cast<std::size_t>(count), si_unit, Source::source, key, KeyUnit::key_unit, lo, hi, \
   Bounds::bounds, default_value, doc},
#define HMCL_RECORD_SPECS(count, LIST) LIST(HMCL_FIELD_SPEC)
    HMCL_CONFIG_FIELDS(HMCL_FIELD_SPEC, HMCL_RECORD_SPECS)
#undef HMCL_RECORD_SPECS
#undef HMCL_FIELD_SPEC
};
inline constexpr std::size_t kFieldCount = std::size(kFieldSpecs) + 1;  // with Field::none

[[nodiscard]] constexpr const FieldSpec& spec(Field field) noexcept {
  return kFieldSpecs[static_cast<std::size_t>(field) - 1];
}

// Fields that are arrays, so that an error names the element.
[[nodiscard]] constexpr bool is_indexed(Field field) noexcept {
  return field != Field::none && spec(field).count > 1;
}

// The field's path in ControlConfig, without the index.
[[nodiscard]] constexpr const char* to_string(Field field) noexcept {
  if (field == Field::none) return "header";
  if (static_cast<std::size_t>(field) >= kFieldCount) return "unknown field";
  return spec(field).path;
}

// The format version a board writes: the newest field's.
inline constexpr std::uint16_t kFormatVersion = [] {
  std::uint16_t newest = 0;
  for (const FieldSpec& s : kFieldSpecs) newest = s.since > newest ? s.since : newest;
  return newest;
}();
// The oldest format version still read (its fields are the table's first rows).
inline constexpr std::uint16_t kOldestFormatVersion = 2;

// SI value per unit of the key: a key's value times this is the member's.
// (mmhg_above_atmosphere adds the atmospheric pressure too: a relation,
// checked in validate().)
[[nodiscard]] constexpr double si_per_key_unit(KeyUnit unit) noexcept {
  switch (unit) {
    case KeyUnit::mmhg:
    case KeyUnit::mmhg_above_atmosphere: return units::kPaPerMmHg;
    case KeyUnit::ml:
    case KeyUnit::ml_per_s: return units::kM3PerMl;
    case KeyUnit::litre: return 1.0e-3;
    case KeyUnit::dyn_s_cm5: return units::kPaSPerM3PerDynSPerCm5;
    case KeyUnit::si:
    case KeyUnit::choice: return 1.0;
  }
  return 1.0;
}

[[nodiscard]] constexpr bool excludes_low(Bounds b) noexcept { return b == Bounds::kOpenLow || b == Bounds::kOpen; }
[[nodiscard]] constexpr bool excludes_high(Bounds b) noexcept { return b == Bounds::kOpenHigh || b == Bounds::kOpen; }

// Whether v lies in the range [lo, hi] with the ends `bounds` excludes taken
// out; one rule for the board (floats, SI) and the scenario reader (doubles,
// key units). NaN lies in no range, except an unchecked one.
template <class T>
[[nodiscard]] constexpr bool within(T v, T lo, T hi, Bounds bounds) noexcept {
  if (bounds == Bounds::kUnchecked) return true;
  const bool above_low = excludes_low(bounds) ? v > lo : v >= lo;
  const bool below_high = excludes_high(bounds) ? v < hi : v <= hi;
  return above_low && below_high;
}

// A field's range in the member's SI unit, as the board checks it.
struct SiRange {
  float lo, hi;
  Bounds bounds;

  template <class V>
  [[nodiscard]] constexpr bool contains(V value) const noexcept {
    return within(static_cast<float>(value), lo, hi, bounds);
  }
};

namespace detail {
constexpr std::array<SiRange, kFieldCount - 1> si_ranges() noexcept {
  std::array<SiRange, kFieldCount - 1> ranges{};
  for (std::size_t f = 0; f < ranges.size(); ++f) {
    const FieldSpec& s = kFieldSpecs[f];
    // A gauge key of an absolute member has no fixed SI range.
    const Bounds bounds = s.key_unit == KeyUnit::mmhg_above_atmosphere ? Bounds::kUnchecked : s.bounds;
    const double per = si_per_key_unit(s.key_unit);
    ranges[f] = {static_cast<float>(s.lo * per), static_cast<float>(s.hi * per), bounds};
  }
  return ranges;
}
constexpr std::array<std::uint8_t, kFieldCount - 1> field_since() noexcept {
  std::array<std::uint8_t, kFieldCount - 1> since{};
  for (std::size_t f = 0; f < since.size(); ++f) since[f] = static_cast<std::uint8_t>(kFieldSpecs[f].since);
  return since;
}
constexpr std::array<float, kFieldCount - 1> si_defaults() noexcept {
  std::array<float, kFieldCount - 1> defaults{};
  for (std::size_t f = 0; f < defaults.size(); ++f) {
    defaults[f] = static_cast<float>(kFieldSpecs[f].default_value * si_per_key_unit(kFieldSpecs[f].key_unit));
  }
  return defaults;
}
}  // namespace detail

// Floats, computed at compile time: the board never does double arithmetic.
inline constexpr std::array<SiRange, kFieldCount - 1> kSiRanges = detail::si_ranges();
inline constexpr std::array<float, kFieldCount - 1> kSiDefaults = detail::si_defaults();
inline constexpr std::array<std::uint8_t, kFieldCount - 1> kFieldSince = detail::field_since();

// Whether a blob of `format_version` carries the field (a compact table: the
// board never reads kFieldSpecs, whose texts are for the host).
[[nodiscard]] constexpr bool carried_in(Field field, std::uint16_t format_version) noexcept {
  return kFieldSince[static_cast<std::size_t>(field) - 1] <= format_version;
}

[[nodiscard]] constexpr const SiRange& si_range(Field field) noexcept {
  return kSiRanges[static_cast<std::size_t>(field) - 1];
}
// The default in the member's unit (for mmhg_above_atmosphere: the gauge value).
[[nodiscard]] constexpr float si_default(Field field) noexcept {
  return kSiDefaults[static_cast<std::size_t>(field) - 1];
}

}  // namespace hmcl::config
