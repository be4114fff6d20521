// Embedded flash interface: wait states (ACR) for the clock tree, and the
// programming driver for the configuration slots (unlock, sector erase,
// 32-bit programming, error flags). RM0385 Rev 8, §3 "Embedded Flash
// memory": §3.3.2 sector organisation (Table 3), §3.3.5-3.3.7 unlock, erase
// and program sequences, §3.7 "FLASH registers".
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hmcl/stm32f7/cortex_m7.hpp"
#include "hmcl/stm32f7/memory_map.hpp"
#include "hmcl/stm32f7/register.hpp"

namespace hmcl::stm32f7 {

struct FlashInterface {
  using ACR = Register<base::flash_interface + 0x00>;   // §3.7.1
  using KEYR = Register<base::flash_interface + 0x04>;  // §3.7.2
  using SR = Register<base::flash_interface + 0x0C>;    // §3.7.4
  using CR = Register<base::flash_interface + 0x10>;    // §3.7.5
  // FLASH_CR unlocks after these two writes to FLASH_KEYR, in this order; a
  // wrong write locks it until reset (§3.3.5).
  static constexpr std::uint32_t kKey1 = 0x4567'0123;
  static constexpr std::uint32_t kKey2 = 0xCDEF'89AB;
};

namespace flash_acr {
inline constexpr Field latency{0, 4};         // wait states; RM0385 Table 5: 7 WS at 210-216 MHz, 2.7-3.6 V
inline constexpr std::uint32_t prefetch = bit(8);  // PRFTEN
inline constexpr std::uint32_t art_enable = bit(9);   // ARTEN
inline constexpr std::uint32_t art_reset = bit(11);   // ARTRST
}  // namespace flash_acr

namespace flash_sr {
inline constexpr std::uint32_t end_of_operation = bit(0);        // EOP
inline constexpr std::uint32_t operation_error = bit(1);         // OPERR
inline constexpr std::uint32_t write_protection_error = bit(4);  // WRPERR
inline constexpr std::uint32_t alignment_error = bit(5);         // PGAERR
inline constexpr std::uint32_t parallelism_error = bit(6);       // PGPERR
inline constexpr std::uint32_t erase_sequence_error = bit(7);    // ERSERR
inline constexpr std::uint32_t busy = bit(16);                   // BSY
inline constexpr std::uint32_t errors =
    operation_error | write_protection_error | alignment_error | parallelism_error | erase_sequence_error;
}  // namespace flash_sr

namespace flash_cr {
inline constexpr std::uint32_t program = bit(0);       // PG
inline constexpr std::uint32_t sector_erase = bit(1);  // SER
inline constexpr Field sector_number{3, 4};            // SNB: 0..7 on the 1 MiB single-bank parts
inline constexpr Field parallelism{8, 2};              // PSIZE
inline constexpr std::uint32_t start = bit(16);        // STRT
inline constexpr std::uint32_t lock = bit(31);         // LOCK
// PSIZE x32: the widest the supply allows without VPP, 2.7-3.6 V (RM0385
// Table 7); the DISCO board runs at 3.3 V.
inline constexpr std::uint32_t kParallelismX32 = 2;
}  // namespace flash_cr

struct FlashSector {
  std::uint8_t number;
  std::uintptr_t address;
  std::size_t bytes;
};

// STM32F74x/75x with 1 MiB (RM0385 Table 3): 4 × 32 KiB, 128 KiB, 3 × 256 KiB.
inline constexpr std::array<FlashSector, 8> kFlashSectors{{
    {0, 0x0800'0000, 32 * 1024},
    {1, 0x0800'8000, 32 * 1024},
    {2, 0x0801'0000, 32 * 1024},
    {3, 0x0801'8000, 32 * 1024},
    {4, 0x0802'0000, 128 * 1024},
    {5, 0x0804'0000, 256 * 1024},
    {6, 0x0808'0000, 256 * 1024},
    {7, 0x080C'0000, 256 * 1024},
}};
static_assert([] {
  std::uintptr_t next = kFlashSectors[0].address;
  for (const FlashSector& sector : kFlashSectors) {
    if (sector.address != next) return false;
    next += sector.bytes;
  }
  return next == 0x0800'0000 + 1024 * 1024;
}(), "the sectors tile the 1 MiB flash");

enum class FlashResult : std::uint8_t {
  ok = 0,
  still_locked = 1,             // the key sequence did not unlock FLASH_CR
  timeout = 2,                  // BSY never cleared
  write_protected = 3,          // WRPERR
  misaligned = 4,               // PGAERR
  wrong_parallelism = 5,        // PGPERR
  erase_sequence_error = 6,     // ERSERR
  operation_error = 7,          // OPERR
  not_a_sector = 8,             // no sector has that number
};

// Register-level programming: one operation at a time, each waiting for BSY
// to clear. While an erase or program runs, any read of the flash (an
// instruction fetch included) stalls the bus until it ends (§3.3.4): the
// caller's code stops, and its interrupts with it. The caller arranges for
// that (firmware: taken only while the valves are safe, the watchdog
// stretched; boards/stm32f746g-disco/.../config_flash.hpp).
class FlashProgrammer {
 public:
  static FlashResult unlock() {
    if (!FlashInterface::CR::any(flash_cr::lock)) return FlashResult::ok;
    FlashInterface::KEYR::write(FlashInterface::kKey1);
    FlashInterface::KEYR::write(FlashInterface::kKey2);
    return FlashInterface::CR::any(flash_cr::lock) ? FlashResult::still_locked : FlashResult::ok;
  }
  static void lock() { FlashInterface::CR::set(flash_cr::lock); }

  // Sets every byte of the sector to 0xFF (§3.3.6).
  static FlashResult erase_sector(std::uint8_t number) {
    if (number >= kFlashSectors.size()) return FlashResult::not_a_sector;
    if (const FlashResult ready = wait_while_busy(); ready != FlashResult::ok) return ready;
    FlashInterface::SR::write(flash_sr::errors | flash_sr::end_of_operation);  // write 1 to clear
    FlashInterface::CR::write(flash_cr::parallelism(flash_cr::kParallelismX32) | flash_cr::sector_erase |
                              flash_cr::sector_number(number));
    FlashInterface::CR::set(flash_cr::start);
    cpu::data_synchronization_barrier();
    const FlashResult result = finish();
    FlashInterface::CR::clear(flash_cr::sector_erase | flash_cr::sector_number.mask());
    return result;
  }

  // Programs one aligned 32-bit word of an erased location (§3.3.7). The
  // store goes through the AXIM port; the DSB makes sure it has left the
  // core's write buffer before BSY is polled.
  static FlashResult program_word(std::uintptr_t address, std::uint32_t word) {
    if ((address & 3u) != 0) return FlashResult::misaligned;
    if (const FlashResult ready = wait_while_busy(); ready != FlashResult::ok) return ready;
    FlashInterface::SR::write(flash_sr::errors | flash_sr::end_of_operation);
    FlashInterface::CR::write(flash_cr::parallelism(flash_cr::kParallelismX32) | flash_cr::program);
    *reinterpret_cast<volatile std::uint32_t*>(address) = word;
    cpu::data_synchronization_barrier();
    const FlashResult result = finish();
    FlashInterface::CR::clear(flash_cr::program);
    return result;
  }

 private:
  // A 256 KiB erase takes up to 4 s at x32 (DS10916, t_ERASE256KB); the
  // core is stalled for most of it, so the poll count is only a backstop.
  static FlashResult wait_while_busy() {
    return wait_until([] { return !FlashInterface::SR::any(flash_sr::busy); }, 0xFFFF'FFFFu) ? FlashResult::ok
                                                                                              : FlashResult::timeout;
  }
  static FlashResult finish() {
    if (const FlashResult done = wait_while_busy(); done != FlashResult::ok) return done;
    const std::uint32_t status = FlashInterface::SR::read();
    FlashInterface::SR::write(flash_sr::errors | flash_sr::end_of_operation);
    if (status & flash_sr::write_protection_error) return FlashResult::write_protected;
    if (status & flash_sr::alignment_error) return FlashResult::misaligned;
    if (status & flash_sr::parallelism_error) return FlashResult::wrong_parallelism;
    if (status & flash_sr::erase_sequence_error) return FlashResult::erase_sequence_error;
    if (status & flash_sr::operation_error) return FlashResult::operation_error;
    return FlashResult::ok;
  }
};

}  // namespace hmcl::stm32f7
