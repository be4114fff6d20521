// The two configuration slots in flash sectors 6 and 7 (linker/stm32f746ng.ld)
// as a config::ConfigSlotFlash, over the register-level flash driver
// (hal/stm32f7/.../flash.hpp). MCU only.
//
// An erase stalls the core for up to 4 s (a 256 KiB sector at x32,
// DS10916 t_ERASE256KB): every instruction fetch waits for the flash, the
// interrupts too, so nothing can feed the watchdog; the 190 words of a slot
// take up to 19 ms more (t_PROG ≤ 100 µs). The application writes a slot
// only when an upload was applied, i.e. while stopped with the valves in
// the safe state (their PWM runs on in hardware), and store_configuration()
// (firmware/main.cpp) stretches the watchdog to at least 5.6 s for the whole
// write and puts it back after. The D-cache may hold the slot's old bytes (the flash changed
// behind it): its lines are invalidated after the erase and after each word.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/config/config_slot_flash.hpp"
#include "hmcl/config/config_slots.hpp"
#include "hmcl/stm32f7/flash.hpp"
#include "hmcl/stm32f7/scb.hpp"

namespace hmcl::boards::stm32f746g_disco {

inline constexpr std::array<std::uint8_t, 2> kConfigSlotSectors{6, 7};
static_assert(stm32f7::kFlashSectors[kConfigSlotSectors[0]].bytes == kConfigSlotSectorBytes &&
                  stm32f7::kFlashSectors[kConfigSlotSectors[1]].bytes == kConfigSlotSectorBytes,
              "each slot is one whole sector");
// IWDG during an erase: LSI/64 and the largest reload, 4096 × 64 / 47 kHz =
// 5.6 s at the fastest LSI (board.hpp kLsiMaxHz).
inline constexpr std::uint32_t kEraseWatchdogPrescalerCode = 4;  // /64
inline constexpr std::uint32_t kEraseWatchdogReload = 4095;
static_assert(64u * (kEraseWatchdogReload + 1) * 1000u / kLsiMaxHz >= 5000u, "outlasts a 4 s sector erase");

class ConfigSlotFlash {
 public:
  ConfigSlotFlash(const std::uint8_t* slot_a, const std::uint8_t* slot_b) : slots_{slot_a, slot_b} {}

  std::span<const std::uint8_t> slot_bytes(std::size_t slot) const {
    return {slots_[slot], config::kSlotWords * config::kSlotWordBytes};
  }

  bool erase_slot(std::size_t slot) {
    if (stm32f7::FlashProgrammer::unlock() != stm32f7::FlashResult::ok) return false;
    const stm32f7::FlashResult erased = stm32f7::FlashProgrammer::erase_sector(kConfigSlotSectors[slot]);
    stm32f7::FlashProgrammer::lock();
    stm32f7::invalidate_data_cache(address(slot, 0), kConfigSlotSectorBytes);
    last_result_ = erased;
    return erased == stm32f7::FlashResult::ok;
  }

  bool program_word(std::size_t slot, std::size_t word_index, std::uint32_t word) {
    if (stm32f7::FlashProgrammer::unlock() != stm32f7::FlashResult::ok) return false;
    const std::uintptr_t target = address(slot, word_index * config::kSlotWordBytes);
    const stm32f7::FlashResult programmed = stm32f7::FlashProgrammer::program_word(target, word);
    stm32f7::FlashProgrammer::lock();
    stm32f7::invalidate_data_cache(target, config::kSlotWordBytes);
    last_result_ = programmed;
    return programmed == stm32f7::FlashResult::ok;
  }

  stm32f7::FlashResult last_result() const { return last_result_; }

 private:
  std::uintptr_t address(std::size_t slot, std::size_t offset) const {
    return reinterpret_cast<std::uintptr_t>(slots_[slot]) + offset;
  }

  std::array<const std::uint8_t*, 2> slots_;
  stm32f7::FlashResult last_result_ = stm32f7::FlashResult::ok;
};
static_assert(config::ConfigSlotFlash<ConfigSlotFlash>);

}  // namespace hmcl::boards::stm32f746g_disco
