#include "hmcl/telemetry/cobs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "telemetry_test_support.hpp"

namespace hmcl::telemetry {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes encoded(const Bytes& input) {
  Bytes out(cobs::max_encoded_size(input.size()));
  const cobs::CobsResult r = cobs::encode(input, out);
  EXPECT_TRUE(r.ok()) << cobs::to_string(r.error);
  out.resize(r.size);
  return out;
}

Bytes decoded(const Bytes& input, cobs::CobsError expected_error = cobs::CobsError::none) {
  Bytes out(input.size() + 1);
  const cobs::CobsResult r = cobs::decode(input, out);
  EXPECT_EQ(r.error, expected_error) << cobs::to_string(r.error);
  out.resize(r.size);
  return out;
}

Bytes range(unsigned first, unsigned last) {  // first..last inclusive
  Bytes bytes;
  for (unsigned b = first; b <= last; ++b) bytes.push_back(static_cast<std::uint8_t>(b));
  return bytes;
}

Bytes concat(std::initializer_list<Bytes> parts) {
  Bytes all;
  for (const Bytes& part : parts) all.insert(all.end(), part.begin(), part.end());
  return all;
}

struct Vector {
  const char* name;
  Bytes plain;
  Bytes stuffed;  // without the 0x00 delimiter
};

// The examples of the Wikipedia article "Consistent Overhead Byte Stuffing"
// (which follow Cheshire & Baker), delimiter left off.
std::vector<Vector> reference_vectors() {
  return {
      {"empty", {}, {0x01}},
      {"one zero", {0x00}, {0x01, 0x01}},
      {"two zeros", {0x00, 0x00}, {0x01, 0x01, 0x01}},
      {"zero at both ends", {0x00, 0x11, 0x00}, {0x01, 0x02, 0x11, 0x01}},
      {"zero inside", {0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {"no zero", {0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {"trailing zeros", {0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
      {"254 non-zero", range(0x01, 0xFE), concat({{0xFF}, range(0x01, 0xFE)})},
      {"leading zero then 254 non-zero", range(0x00, 0xFE), concat({{0x01, 0xFF}, range(0x01, 0xFE)})},
      {"255 non-zero", range(0x01, 0xFF), concat({{0xFF}, range(0x01, 0xFE), {0x02, 0xFF}})},
      {"254 non-zero then zero", concat({range(0x02, 0xFF), {0x00}}),
       concat({{0xFF}, range(0x02, 0xFF), {0x01, 0x01}})},
      {"253 non-zero, zero, one", concat({range(0x03, 0xFF), {0x00, 0x01}}),
       concat({{0xFE}, range(0x03, 0xFF), {0x02, 0x01}})},
  };
}

TEST(Cobs, EncodesReferenceVectors) {
  for (const Vector& v : reference_vectors()) {
    EXPECT_EQ(encoded(v.plain), v.stuffed) << v.name;
  }
}

TEST(Cobs, DecodesReferenceVectors) {
  for (const Vector& v : reference_vectors()) {
    EXPECT_EQ(decoded(v.stuffed), v.plain) << v.name;
  }
}

// The paper's encoder ends a 254-byte final run with an empty 0x01 block;
// ours leaves it off. A receiver must accept both.
TEST(Cobs, DecodesThePapersFormOfAFinalFullBlock) {
  const Bytes papers_form = concat({{0xFF}, range(0x01, 0xFE), {0x01}});
  EXPECT_EQ(decoded(papers_form), range(0x01, 0xFE));
}

TEST(Cobs, MaxEncodedSize) {
  EXPECT_EQ(cobs::max_encoded_size(0), 1u);
  EXPECT_EQ(cobs::max_encoded_size(1), 2u);
  EXPECT_EQ(cobs::max_encoded_size(253), 254u);
  EXPECT_EQ(cobs::max_encoded_size(254), 255u);
  EXPECT_EQ(cobs::max_encoded_size(255), 257u);
  EXPECT_EQ(cobs::max_encoded_size(508), 510u);
  EXPECT_EQ(cobs::max_encoded_size(509), 512u);
  static_assert(cobs::max_encoded_size(58) == 59);
}

TEST(Cobs, RandomRoundTripsStayWithinBoundAndContainNoZero) {
  test::TestRng rng{1999};
  for (std::size_t length = 0; length <= 1100; ++length) {
    // Zero density from none to all, so runs of every length occur.
    const std::uint32_t zero_in_256 = rng.below(257);
    Bytes plain(length);
    for (auto& b : plain) b = rng.below(256) < zero_in_256 ? 0 : static_cast<std::uint8_t>(1 + rng.below(255));
    const Bytes stuffed = encoded(plain);
    ASSERT_LE(stuffed.size(), cobs::max_encoded_size(length)) << "length " << length;
    ASSERT_EQ(std::count(stuffed.begin(), stuffed.end(), 0), 0) << "length " << length;
    ASSERT_EQ(decoded(stuffed), plain) << "length " << length;
    if (zero_in_256 == 0) {
      ASSERT_EQ(stuffed.size(), cobs::max_encoded_size(length)) << "bound is tight";
    }
  }
}

// Runs the span-bounded coder inside a larger buffer and checks that the
// bytes just past the span are untouched.
constexpr std::uint8_t kCanary = 0xA5;

TEST(Cobs, EncodeIntoTooSmallBufferFailsWithoutWritingPastIt) {
  test::TestRng rng{3};
  for (const std::size_t length : {0u, 1u, 5u, 253u, 254u, 255u, 600u}) {
    Bytes plain(length);
    for (auto& b : plain) b = rng.u8();
    const std::size_t needed = encoded(plain).size();
    for (std::size_t capacity = 0; capacity < needed; ++capacity) {
      Bytes backing(capacity + 16, kCanary);
      const cobs::CobsResult r = cobs::encode(plain, std::span(backing).first(capacity));
      ASSERT_EQ(r.error, cobs::CobsError::output_too_small) << "length " << length << " capacity " << capacity;
      ASSERT_EQ(r.size, 0u);
      ASSERT_TRUE(std::all_of(backing.begin() + static_cast<std::ptrdiff_t>(capacity), backing.end(),
                              [](std::uint8_t b) { return b == kCanary; }))
          << "wrote past the span: length " << length << " capacity " << capacity;
    }
    Bytes exact(needed);
    EXPECT_TRUE(cobs::encode(plain, exact).ok()) << "exact-size buffer must suffice, length " << length;
  }
}

TEST(Cobs, DecodeIntoTooSmallBufferFailsWithoutWritingPastIt) {
  const Bytes plain = concat({range(0x01, 0x40), {0x00, 0x00}, range(0x10, 0x20)});
  const Bytes stuffed = encoded(plain);
  for (std::size_t capacity = 0; capacity < plain.size(); ++capacity) {
    Bytes backing(capacity + 16, kCanary);
    const cobs::CobsResult r = cobs::decode(stuffed, std::span(backing).first(capacity));
    ASSERT_EQ(r.error, cobs::CobsError::output_too_small) << "capacity " << capacity;
    ASSERT_TRUE(std::all_of(backing.begin() + static_cast<std::ptrdiff_t>(capacity), backing.end(),
                            [](std::uint8_t b) { return b == kCanary; }))
        << "capacity " << capacity;
  }
}

TEST(Cobs, DecodeRejectsMalformedInput) {
  decoded({}, cobs::CobsError::empty_input);
  decoded({0x00}, cobs::CobsError::unexpected_zero);                    // zero as code byte
  decoded({0x03, 0x11, 0x00}, cobs::CobsError::unexpected_zero);        // zero as data byte
  decoded({0x02, 0x11, 0x00, 0x01}, cobs::CobsError::unexpected_zero);  // zero as later code byte
  decoded({0x05, 0x11, 0x22}, cobs::CobsError::truncated);              // block runs past the end
  decoded({0x02, 0x11, 0x03, 0x22}, cobs::CobsError::truncated);        // last block runs past the end
  decoded({0xFF}, cobs::CobsError::truncated);
}

// Every truncation of a valid encoding either fails or decodes to a prefix
// of the original (a cut on a block boundary is undetectable by COBS alone;
// the frame CRC catches it).
TEST(Cobs, TruncatedEncodingsNeverReadPastTheEnd) {
  test::TestRng rng{5};
  Bytes plain(300);
  for (auto& b : plain) b = rng.below(8) == 0 ? 0 : rng.u8();
  const Bytes stuffed = encoded(plain);
  for (std::size_t cut = 1; cut < stuffed.size(); ++cut) {
    const Bytes prefix(stuffed.begin(), stuffed.begin() + static_cast<std::ptrdiff_t>(cut));
    Bytes out(plain.size() + 1);
    const cobs::CobsResult r = cobs::decode(prefix, out);
    if (r.ok()) {
      ASSERT_LT(r.size, plain.size()) << "cut " << cut;
      ASSERT_TRUE(std::equal(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(r.size), plain.begin()))
          << "cut " << cut;
    } else {
      ASSERT_EQ(r.error, cobs::CobsError::truncated) << "cut " << cut;
    }
  }
}

// Evaluated by the compiler: constant evaluation rejects any out-of-bounds
// access, so this also proves the coder stays inside its spans here.
constexpr bool constexpr_round_trip() {
  std::array<std::uint8_t, 5> plain{0x00, 0x11, 0x00, 0x22, 0x00};
  std::array<std::uint8_t, cobs::max_encoded_size(5)> stuffed{};
  const auto e = cobs::encode(plain, stuffed);
  std::array<std::uint8_t, 5> back{};
  const auto d = cobs::decode(std::span(stuffed).first(e.size), back);
  return e.ok() && d.ok() && d.size == 5 && back == plain && stuffed[0] == 0x01 && stuffed[1] == 0x02;
}
static_assert(constexpr_round_trip());

}  // namespace
}  // namespace hmcl::telemetry
