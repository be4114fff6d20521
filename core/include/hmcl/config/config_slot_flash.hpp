// The configuration slots' flash as a board provides it to the slot store
// (firmware/config_store.hpp): each slot read whole, erased, and programmed
// a word at a time. Here, below both, so that a board
// (boards/stm32f746g-disco/.../config_flash.hpp) implements it without
// including the firmware, and a host model (tests/firmware) can too.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/config/config_slots.hpp"

namespace hmcl::config {

inline constexpr std::size_t kSlotWordBytes = 4;
// The slot programmed as whole words; the bytes past kSlotSize stay erased.
inline constexpr std::size_t kSlotWords = (config::kSlotSize + kSlotWordBytes - 1) / kSlotWordBytes;

// slot_bytes(i): what slot i (0 = A, 1 = B) reads now, at least kSlotSize bytes.
// erase_slot(i): every byte of slot i to 0xFF; false if the flash refused.
// program_word(i, word_index, word): the little-endian word at byte
//   4 × word_index of an erased slot i; false if the flash refused.
template <typename F>
concept ConfigSlotFlash = requires(F& flash, const F& const_flash, std::size_t slot, std::size_t word_index,
                                   std::uint32_t word) {
  { const_flash.slot_bytes(slot) } -> std::same_as<std::span<const std::uint8_t>>;
  { flash.erase_slot(slot) } -> std::same_as<bool>;
  { flash.program_word(slot, word_index, word) } -> std::same_as<bool>;
};

}  // namespace hmcl::config
