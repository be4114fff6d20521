// Writing the configuration slots (config/config_slots.hpp) so that a power
// cut at any point of a write keeps the last good configuration: the next
// boot's select_config() finds the previous slot or the new one, never a
// corrupt one, and the built-in default only when both slots are gone.
//
// A write goes to the slot that boot would not choose (the older valid one,
// or one that is not valid), so the configuration in effect is never
// touched. It erases that slot, programs every word of the new slot but the
// first, and the first (which holds the slot magic) last: until that word is
// programmed the slot reads as "bad magic" and is passed over, whatever
// state the cut left the rest in, so a half-written slot can never pass for
// a whole one by a chance CRC match. Then it reads the slot back.
//
// The flash is a concept (config::ConfigSlotFlash), so the same code runs on the
// STM32 (boards/stm32f746g-disco/.../config_flash.hpp) and on the host's
// flash model in tests/firmware/test_config_store.cpp, which cuts the
// power at every byte of a write and boots after each.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/codec/little_endian.hpp"
#include "hmcl/config/config_slot_flash.hpp"
#include "hmcl/config/config_slots.hpp"
#include "hmcl/telemetry/crc16.hpp"

namespace hmcl::firmware {

// The flash a board gives the store (config/config_slot_flash.hpp).
using config::ConfigSlotFlash;
using config::kSlotWordBytes;
using config::kSlotWords;

enum class SlotWriteResult : std::uint8_t {
  written = 0,
  erase_failed = 1,
  program_failed = 2,
  verify_failed = 3,  // the slot does not read back as written
  not_a_blob = 4,     // the blob is not kBlobSize bytes
};

struct SlotWriteReport {
  SlotWriteResult result = SlotWriteResult::not_a_blob;
  std::size_t slot = 0;        // the slot written (0 = A, 1 = B)
  std::uint32_t sequence = 0;  // its sequence number: the newest valid one + 1

  [[nodiscard]] constexpr bool ok() const noexcept { return result == SlotWriteResult::written; }
};

namespace detail {

// Byte k of the slot image: the header, then the blob, then erased bytes.
struct SlotImage {
  std::array<std::uint8_t, config::kSlotHeaderSize> header{};
  std::span<const std::uint8_t> blob;

  constexpr std::uint8_t byte(std::size_t k) const {
    if (k < config::kSlotHeaderSize) return header[k];
    if (k < config::kSlotSize) return blob[k - config::kSlotHeaderSize];
    return 0xFF;
  }
  constexpr std::uint32_t word(std::size_t index) const {
    std::uint32_t value = 0;
    for (std::size_t b = 0; b < kSlotWordBytes; ++b) {
      value |= std::uint32_t{byte(index * kSlotWordBytes + b)} << (8 * b);
    }
    return value;
  }
};

}  // namespace detail

// Writes `blob` (a valid blob of kBlobSize bytes) into the slot boot would
// not choose, with the sequence number after the newest valid slot's.
// Stack: one config::Config (to judge the slots as boot does), about 1.3 KiB.
template <ConfigSlotFlash Flash>
[[gnu::noinline]] SlotWriteReport write_config_slot(Flash& flash, std::span<const std::uint8_t> blob,
                                                    const config::BoardConstraints& board) {
  SlotWriteReport report{};
  if (blob.size() != config::kBlobSize) return report;

  // Judge both slots exactly as select_config() will at the next boot.
  config::Config scratch{};
  const config::SlotReport a = config::check_slot(flash.slot_bytes(0), board, scratch);
  const config::SlotReport b = config::check_slot(flash.slot_bytes(1), board, scratch);
  const bool b_newer = b.sequence != a.sequence && (b.sequence - a.sequence) < 0x8000'0000u;
  const bool boot_takes_b = b.valid() && (!a.valid() || b_newer);
  const bool boot_takes_a = a.valid() && !boot_takes_b;
  report.slot = boot_takes_a ? 1 : 0;  // never the one in effect
  const std::uint32_t newest = boot_takes_b ? b.sequence : boot_takes_a ? a.sequence : 0;
  report.sequence = newest + 1;

  detail::SlotImage image{};
  image.blob = blob;
  codec::ByteWriter header{std::span<std::uint8_t>{image.header}};
  header(config::kSlotMagic);
  header(report.sequence);
  header(telemetry::crc16::compute(std::span<const std::uint8_t>{image.header}.first(8)));

  if (!flash.erase_slot(report.slot)) {
    report.result = SlotWriteResult::erase_failed;
    return report;
  }
  for (std::size_t w = 1; w < kSlotWords; ++w) {
    if (!flash.program_word(report.slot, w, image.word(w))) {
      report.result = SlotWriteResult::program_failed;
      return report;
    }
  }
  if (!flash.program_word(report.slot, 0, image.word(0))) {  // the magic last: the slot exists from here on
    report.result = SlotWriteResult::program_failed;
    return report;
  }
  const std::span<const std::uint8_t> written = flash.slot_bytes(report.slot);
  for (std::size_t k = 0; k < config::kSlotSize; ++k) {
    if (written[k] != image.byte(k)) {
      report.result = SlotWriteResult::verify_failed;
      return report;
    }
  }
  report.result = SlotWriteResult::written;
  return report;
}

// How the application hands an applied upload to the board's flash (set by
// main.cpp; none on a board without flash slots, e.g. the QEMU one). A plain
// function and its context: no allocation, no virtual call.
struct ConfigPersistence {
  bool (*store)(void* context, std::span<const std::uint8_t> blob) = nullptr;
  void* context = nullptr;
};

}  // namespace hmcl::firmware
