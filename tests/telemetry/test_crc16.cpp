#include "hmcl/telemetry/crc16.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "telemetry_test_support.hpp"

namespace hmcl::telemetry {
namespace {

std::vector<std::uint8_t> ascii(std::string_view text) { return {text.begin(), text.end()}; }

// CRC-16/CCITT-FALSE bit by bit, straight from the catalogue parameters:
// the reference the table-driven code is checked against.
std::uint16_t bitwise_crc(std::span<const std::uint8_t> data) {
  std::uint16_t crc = 0xFFFF;
  for (const std::uint8_t byte : data) {
    crc = static_cast<std::uint16_t>(crc ^ (byte << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021) : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

TEST(Crc16, CatalogueCheckValueOf123456789) {
  EXPECT_EQ(crc16::compute(ascii("123456789")), 0x29B1);
  EXPECT_EQ(crc16::kCheckValue, 0x29B1);
}

TEST(Crc16, EmptyInputGivesInitialValue) {
  EXPECT_EQ(crc16::compute({}), 0xFFFF);
}

// Values from Python's binascii.crc_hqx(data, 0xFFFF), an independent
// implementation of the same CRC.
TEST(Crc16, MatchesIndependentImplementation) {
  EXPECT_EQ(crc16::compute(ascii("A")), 0xB915);
  std::vector<std::uint8_t> all_bytes(256);
  for (std::size_t i = 0; i < all_bytes.size(); ++i) all_bytes[i] = static_cast<std::uint8_t>(i);
  EXPECT_EQ(crc16::compute(all_bytes), 0x3FBD);
  EXPECT_EQ(crc16::compute(std::vector<std::uint8_t>(8, 0x00)), 0x313E);
  EXPECT_EQ(crc16::compute(std::vector<std::uint8_t>(4, 0xFF)), 0x1D0F);
}

TEST(Crc16, TableDrivenEqualsBitwiseDefinition) {
  test::TestRng rng{0xC0FFEE};
  for (std::size_t length = 0; length < 300; ++length) {
    std::vector<std::uint8_t> data(length);
    for (auto& b : data) b = rng.u8();
    ASSERT_EQ(crc16::compute(data), bitwise_crc(data)) << "length " << length;
  }
}

TEST(Crc16, IncrementalUpdateEqualsOneShotAtEverySplit) {
  test::TestRng rng{7};
  std::vector<std::uint8_t> data(64);
  for (auto& b : data) b = rng.u8();
  const std::uint16_t whole = crc16::compute(data);
  const std::span<const std::uint8_t> all{data};
  for (std::size_t split = 0; split <= data.size(); ++split) {
    const std::uint16_t first = crc16::update(crc16::kInitialValue, all.first(split));
    EXPECT_EQ(crc16::update(first, all.subspan(split)), whole) << "split at " << split;
  }
}

TEST(Crc16, EverySingleBitErrorChangesTheCrc) {
  test::TestRng rng{11};
  std::vector<std::uint8_t> data(58);
  for (auto& b : data) b = rng.u8();
  const std::uint16_t good = crc16::compute(data);
  for (std::size_t bit = 0; bit < data.size() * 8; ++bit) {
    data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    EXPECT_NE(crc16::compute(data), good) << "bit " << bit;
    data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
  }
}

static_assert(crc16::compute(std::array<std::uint8_t, 9>{'1', '2', '3', '4', '5', '6', '7', '8', '9'}) ==
              0x29B1);

}  // namespace
}  // namespace hmcl::telemetry
