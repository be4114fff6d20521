// Shared pieces of the configuration tests: the pv configuration as the host
// builds it, blobs as byte vectors, and a field-by-field view of a
// configuration for bit-exact comparisons.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "hmcl/config/config_slots.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/sim/scenario/control_config.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/telemetry/crc16.hpp"

namespace hmcl::firmware::testing {

using Blob = std::vector<std::uint8_t>;

inline sim::Scenario load_named_scenario(const std::string& name, std::vector<std::string> overrides = {}) {
  sim::ScenarioRequest request;
  request.name = name;
  request.overrides = std::move(overrides);
  return sim::load_scenario(request);
}

// sim::control_config<float> of the shipped pv scenario (what hmcl-export-config exports).
inline config::Config pv_config(std::vector<std::string> overrides = {}) {
  return sim::control_config<float>(load_named_scenario("pv", std::move(overrides)));
}

inline Blob encode_blob(const config::Config& c) {
  Blob blob(config::kBlobSize);
  const auto encoded = config::encode(c, blob);
  EXPECT_TRUE(encoded.ok()) << config::to_string(encoded.error.field);
  return blob;
}

// The blob of any configuration, valid or not (to feed decode() bad fields).
inline Blob encode_blob_unchecked(const config::Config& c) {
  Blob blob(config::kBlobSize);
  (void)config::detail::encode_unchecked(c, blob);
  return blob;
}

// A flash slot holding `blob`, as save_config writes it. A board booted on
// its built-in default alone is locked out of start and calibrate; one booted
// on a slot runs.
inline Blob saved_slot(std::span<const std::uint8_t> blob, std::uint32_t sequence = 1) {
  Blob slot(config::kSlotSize, 0xFF);
  EXPECT_TRUE(config::encode_slot(sequence, blob, slot));
  return slot;
}

// Recomputes the CRC of a blob whose bytes a test changed.
inline void reseal(Blob& blob) {
  const std::size_t crc_at = config::kBlobSize - config::kBlobCrcSize;
  const std::uint16_t crc = telemetry::crc16::compute(std::span<const std::uint8_t>{blob}.first(crc_at));
  blob[crc_at] = static_cast<std::uint8_t>(crc);
  blob[crc_at + 1] = static_cast<std::uint8_t>(crc >> 8);
}

inline config::DecodeError decode_error_of(const Blob& blob) {
  config::Config scratch{};
  return config::decode(blob, scratch).error;
}

inline std::string describe(const config::DecodeError& error) {
  std::array<char, 128> text{};
  config::describe(error, text);
  return text.data();
}

// One scalar of a configuration: which field, which element, its bits.
struct FieldValue {
  config::Field field;
  std::uint8_t index;
  std::uint32_t bits;  // float bits, or the integer / enum value
  bool is_float;
};

inline std::vector<FieldValue> flatten(const config::Config& c) {
  std::vector<FieldValue> values;
  config::visit_fields([&](config::Field field, std::uint8_t index, const auto& value) {
    using V = std::remove_cvref_t<decltype(value)>;
    if constexpr (std::is_same_v<V, float>) {
      values.push_back({field, index, std::bit_cast<std::uint32_t>(value), true});
    } else {
      values.push_back({field, index, static_cast<std::uint32_t>(value), false});
    }
  }, c);
  return values;
}

// Names the first field whose bits differ.
inline ::testing::AssertionResult same_bits(const config::Config& a, const config::Config& b) {
  const auto x = flatten(a);
  const auto y = flatten(b);
  if (x.size() != y.size()) return ::testing::AssertionFailure() << "different field counts";
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (x[i].bits != y[i].bits) {
      return ::testing::AssertionFailure() << config::to_string(x[i].field) << "[" << int(x[i].index) << "]: 0x"
                                           << std::hex << x[i].bits << " vs 0x" << y[i].bits;
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace hmcl::firmware::testing
