// The receive ring between the USART interrupt and the loop.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "hmcl/hal/spsc_byte_ring.hpp"

namespace hmcl::hal {
namespace {

TEST(SpscByteRing, FifoOrderAcrossManyWraps) {
  SpscByteRing<8> ring;
  std::uint8_t next_in = 0, next_out = 0;
  std::array<std::uint8_t, 3> out{};
  for (int round = 0; round < 1000; ++round) {
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(ring.push(next_in++));
    ASSERT_EQ(ring.pop(out), 3u);
    for (std::uint8_t b : out) ASSERT_EQ(b, next_out++);
  }
  EXPECT_EQ(ring.size(), 0u);
}

TEST(SpscByteRing, FullRingRefusesBytesWithoutLosingOldOnes) {
  SpscByteRing<4> ring;
  for (std::uint8_t b = 0; b < 4; ++b) ASSERT_TRUE(ring.push(b));
  EXPECT_FALSE(ring.push(99));
  std::array<std::uint8_t, 8> out{};
  ASSERT_EQ(ring.pop(out), 4u);
  EXPECT_EQ(out[0], 0);
  EXPECT_EQ(out[3], 3);
  EXPECT_EQ(ring.pop(out), 0u);
}

}  // namespace
}  // namespace hmcl::hal
