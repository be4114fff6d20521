// Two configuration slots in flash, each a small header followed by a blob
// (config/blob.hpp):
//
//   slot:  slot_magic u32 | sequence u32 | header_crc16 u16 | blob
//
// header_crc16 covers slot_magic and sequence. A writer erases the older
// slot, programs it with sequence = newest + 1 and verifies it; a power loss
// at any point leaves the other slot intact, and the selection below never
// takes a half-written slot (its magic, header CRC or blob CRC fail).
//
// select_config() picks the valid slot with the higher sequence number and
// falls back to the built-in default blob, flagging
// status_bits::kConfigFallback. It is a pure function of the bytes; writing
// a slot to flash (erase, program, verify) is the board's job.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/codec/little_endian.hpp"
#include "hmcl/config/blob.hpp"
#include "hmcl/telemetry/crc16.hpp"
#include "hmcl/control/run_status.hpp"

namespace hmcl::config {

inline constexpr std::uint32_t kSlotMagic = 0x544C'5348;  // bytes 'H' 'S' 'L' 'T'
inline constexpr std::size_t kSlotHeaderSize = 10;
inline constexpr std::size_t kSlotSize = kSlotHeaderSize + kBlobSize;

enum class SlotError : std::uint8_t {
  none = 0,
  too_short = 1,            // the span cannot hold a slot
  erased = 2,               // header reads all 0xFF: never written
  bad_magic = 3,            // something else is stored there
  header_crc_mismatch = 4,  // header corrupted (or half written)
  invalid_blob = 5,         // see SlotReport::blob
};

[[nodiscard]] constexpr const char* to_string(SlotError error) noexcept {
  switch (error) {
    case SlotError::none: return "none";
    case SlotError::too_short: return "too_short";
    case SlotError::erased: return "erased";
    case SlotError::bad_magic: return "bad_magic";
    case SlotError::header_crc_mismatch: return "header_crc_mismatch";
    case SlotError::invalid_blob: return "invalid_blob";
  }
  return "unknown slot error";
}

struct SlotReport {
  SlotError error = SlotError::too_short;
  DecodeError blob{};         // when error == invalid_blob
  std::uint32_t sequence = 0;  // when the header is intact
  std::uint16_t config_crc = 0;

  [[nodiscard]] constexpr bool valid() const noexcept { return error == SlotError::none; }
};

// Writes a slot holding `blob` (a valid blob, kBlobSize bytes) into out[0, kSlotSize).
[[nodiscard]] constexpr bool encode_slot(std::uint32_t sequence, std::span<const std::uint8_t> blob,
                                         std::span<std::uint8_t> out) noexcept {
  if (blob.size() < kBlobSize || out.size() < kSlotSize) return false;
  codec::ByteWriter writer{out.first(kSlotSize)};
  writer(kSlotMagic);
  writer(sequence);
  writer(telemetry::crc16::compute(out.first(8)));
  for (std::size_t i = 0; i < kBlobSize; ++i) writer(blob[i]);
  return true;
}

// Checks one slot; decodes its configuration into `out` (unspecified unless valid).
[[nodiscard, gnu::cold]] inline SlotReport check_slot(std::span<const std::uint8_t> slot, const BoardConstraints& board,
                                              Config& out) noexcept {
  SlotReport report{};
  if (slot.size() < kSlotSize) return report;
  bool erased = true;
  for (std::size_t i = 0; i < kSlotHeaderSize; ++i) erased = erased && slot[i] == 0xFF;
  if (erased) {
    report.error = SlotError::erased;
    return report;
  }
  codec::ByteReader header{slot.first(kSlotHeaderSize)};
  std::uint32_t magic = 0, sequence = 0;
  std::uint16_t header_crc = 0;
  header(magic);
  header(sequence);
  header(header_crc);
  if (magic != kSlotMagic) {
    report.error = SlotError::bad_magic;
    return report;
  }
  if (header_crc != telemetry::crc16::compute(slot.first(8))) {
    report.error = SlotError::header_crc_mismatch;
    return report;
  }
  report.sequence = sequence;
  const DecodeResult blob = decode_for_board(slot.subspan(kSlotHeaderSize, kBlobSize), board, out);
  report.blob = blob.error;
  report.config_crc = blob.crc;
  report.error = blob.ok() ? SlotError::none : SlotError::invalid_blob;
  return report;
}

enum class ConfigSource : std::uint8_t {
  none = 0,               // nothing valid, not even the defaults: the board must not run
  slot_a = 1,
  slot_b = 2,
  built_in_defaults = 3,  // no valid slot
};

struct ConfigSelection {
  ConfigSource source = ConfigSource::none;
  std::uint16_t config_crc = 0;  // of the configuration in `out`
  std::uint32_t sequence = 0;    // of the chosen slot
  std::uint16_t status_bits = 0;  // control::status_bits::kConfigFallback when the defaults are used
  std::array<SlotReport, 2> slots{};
  DecodeError defaults_error{};  // why the defaults were refused (source == none)

  [[nodiscard]] constexpr bool ok() const noexcept { return source != ConfigSource::none; }
};

// The configuration to run: the valid slot with the newer sequence number
// (slot A on a tie), else the built-in default blob with kConfigFallback
// set, else none. A slot counts as valid only if its blob also fits the
// board. `out` receives the chosen configuration (unspecified if none).
[[nodiscard, gnu::cold]] inline ConfigSelection select_config(std::span<const std::uint8_t> slot_a,
                                                      std::span<const std::uint8_t> slot_b,
                                                      std::span<const std::uint8_t> default_blob,
                                                      const BoardConstraints& board, Config& out) noexcept {
  ConfigSelection selection{};
  selection.slots[0] = check_slot(slot_a, board, out);
  selection.slots[1] = check_slot(slot_b, board, out);
  const SlotReport& a = selection.slots[0];
  const SlotReport& b = selection.slots[1];
  if (a.valid() || b.valid()) {
    // Serial-number order (RFC 1982): b is newer when b − a, wrapped, is in
    // (0, 2³¹), so the writer's newest + 1 still wins after 2³² − 1.
    const bool b_newer = b.sequence != a.sequence && (b.sequence - a.sequence) < 0x80000000u;
    const bool take_b = b.valid() && (!a.valid() || b_newer);
    const SlotReport& chosen = take_b ? b : a;
    // `out` holds the last slot checked; decode the winner again if that was not it.
    if (!take_b) (void)check_slot(slot_a, board, out);
    selection.source = take_b ? ConfigSource::slot_b : ConfigSource::slot_a;
    selection.config_crc = chosen.config_crc;
    selection.sequence = chosen.sequence;
    return selection;
  }
  const DecodeResult defaults = decode_for_board(default_blob, board, out);
  if (!defaults.ok()) {
    selection.defaults_error = defaults.error;
    return selection;
  }
  selection.source = ConfigSource::built_in_defaults;
  selection.config_crc = defaults.crc;
  selection.status_bits = control::status_bits::kConfigFallback;
  return selection;
}

}  // namespace hmcl::config
