// .noinit records: a record is recognised only when intact; reset causes
// decode from RCC_CSR; the record maps onto the FaultRecord frame.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "firmware/fault_record.hpp"
#include "hmcl/stm32f7/rcc.hpp"

namespace hmcl::firmware {
namespace {

PersistentFaultRecord sample_record() {
  PersistentFaultRecord record{};
  record.kind = static_cast<std::uint32_t>(telemetry::FaultKind::usagefault);
  record.boot_count = 7;
  record.pc = 0x0800'0ABC;
  record.lr = 0x0800'0123;
  record.psr = 0x2100'0000;
  record.cfsr = 0x0200'0000;  // DIVBYZERO
  record.hfsr = 0;
  record.exception_number = 6;
  record.seal();
  return record;
}

TEST(FaultRecord, SealedRecordIsValidAndClearedRecordIsNot) {
  PersistentFaultRecord record = sample_record();
  EXPECT_TRUE(record.valid());
  record.clear();
  EXPECT_FALSE(record.valid());
}

TEST(FaultRecord, AnySingleBitFlipIsDetected) {
  const PersistentFaultRecord good = sample_record();
  for (std::size_t byte = 0; byte < sizeof(good); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      PersistentFaultRecord damaged = good;
      auto* raw = reinterpret_cast<std::uint8_t*>(&damaged);
      raw[byte] = static_cast<std::uint8_t>(raw[byte] ^ (1u << bit));
      EXPECT_FALSE(damaged.valid()) << "byte " << byte << " bit " << bit;
    }
  }
}

TEST(FaultRecord, RandomRamIsNotARecord) {
  PersistentFaultRecord junk{};
  std::memset(&junk, 0xA5, sizeof(junk));
  EXPECT_FALSE(junk.valid());
  std::memset(&junk, 0x00, sizeof(junk));
  EXPECT_FALSE(junk.valid());
}

TEST(FaultRecord, MapsOntoTheWireMessage) {
  const auto message = sample_record().to_message();
  EXPECT_EQ(message.fault_kind, telemetry::FaultKind::usagefault);
  EXPECT_EQ(message.boot_count, 7u);
  EXPECT_EQ(message.pc, 0x0800'0ABCu);
  EXPECT_EQ(message.lr, 0x0800'0123u);
  EXPECT_EQ(message.psr, 0x2100'0000u);
  EXPECT_EQ(message.cfsr, 0x0200'0000u);
}

TEST(BootCounter, CountsResetsAndRestartsAfterPowerOn) {
  PersistentBootCounter counter{};
  std::memset(&counter, 0x5A, sizeof(counter));  // RAM after power-up
  EXPECT_EQ(counter.count_boot(false), 1u) << "an invalid record starts at 1";
  EXPECT_EQ(counter.count_boot(false), 2u);
  EXPECT_EQ(counter.count_boot(false), 3u);
  EXPECT_EQ(counter.count_boot(true), 1u) << "power-on starts again";
  EXPECT_TRUE(counter.valid());
}

TEST(ResetCause, DecodesTheRccCsrFlags) {
  namespace csr = stm32f7::rcc_csr;
  EXPECT_TRUE(decode_reset_flags(csr::independent_watchdog_reset | csr::pin_reset).independent_watchdog);
  EXPECT_TRUE(decode_reset_flags(csr::independent_watchdog_reset).watchdog());
  EXPECT_TRUE(decode_reset_flags(csr::window_watchdog_reset).watchdog());
  EXPECT_FALSE(decode_reset_flags(csr::software_reset | csr::pin_reset).watchdog());
  EXPECT_TRUE(decode_reset_flags(csr::power_on_reset | csr::brown_out_reset | csr::pin_reset).power_on);
  EXPECT_TRUE(decode_reset_flags(csr::software_reset).software);
  EXPECT_FALSE(decode_reset_flags(csr::software_reset).power_on);
  // RM0385 §5.3.21: IWDGRSTF is bit 29, PORRSTF bit 27.
  EXPECT_EQ(csr::independent_watchdog_reset, 1u << 29);
  EXPECT_EQ(csr::power_on_reset, 1u << 27);
}

TEST(ResetCause, WatchdogResetBecomesAFaultRecordFrame) {
  const auto message = watchdog_fault_message(4);
  EXPECT_EQ(message.fault_kind, telemetry::FaultKind::watchdog);
  EXPECT_EQ(message.boot_count, 4u);
}

}  // namespace
}  // namespace hmcl::firmware
