// Every protection the controller runs, the fault bits it latches and the
// pressure channels it reads. A configuration whose sensors.enabled_mask
// leaves a protection without one of its channels is refused
// (config/validate.hpp), the error naming the protection and the first
// channel it lacks: a check that skipped a channel not fitted would be a
// protection switched off without a word (docs/safety.md, "Protections and
// their channels", is generated from this table).
//
// Between them the protections read all seven channels, so a bench runs with
// every transducer fitted; there is no reduced-bench mode. The ordered
// venting of the safe state (safety::held_vents) and the liquid balance need
// every tank channel, and without P1 nothing watches Tank 1's pressure.
// Eigen-free, so that the configuration's checks and the docs' tools read it.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hmcl/bench_layout.hpp"
#include "hmcl/indexed_table.hpp"

namespace hmcl::safety {

namespace channel_bits {
inline constexpr std::uint8_t bit(int channel) { return static_cast<std::uint8_t>(1u << channel); }
inline constexpr std::uint8_t kP1 = bit(layout::kBalancePressure);
inline constexpr std::uint8_t kLv = bit(layout::kLvGasPressure) | bit(layout::kLvPressure);
inline constexpr std::uint8_t kAo = bit(layout::kAoGasPressure) | bit(layout::kAoPressure);
inline constexpr std::uint8_t kLa = bit(layout::kLaGasPressure) | bit(layout::kLaPressure);
inline constexpr std::uint8_t kTanks = kLv | kAo | kLa;
}  // namespace channel_bits

enum class Protection : std::uint8_t {
  tank_overpressure = 0,
  supply_overpressure = 1,
  head_cross_check = 2,
  liquid_balance = 3,
  gas_balance = 4,
  lv_volume_window = 5,
  ordered_venting = 6,
};
inline constexpr std::size_t kProtectionCount = 7;

// What the board reads of a protection: its channels (kProtections is
// walked at run time by validate(), so it holds no text; the texts are
// kProtectionDocs', for the host and the docs).
struct ProtectionSpec {
  Protection id;
  std::uint8_t channels;  // bit i: PressureChannel i
};

inline constexpr ProtectionSpec kProtections[kProtectionCount] = {
    {Protection::tank_overpressure, channel_bits::kTanks},
    {Protection::supply_overpressure, channel_bits::kP1},
    {Protection::head_cross_check, channel_bits::kTanks},
    {Protection::liquid_balance, channel_bits::kTanks},
    {Protection::gas_balance, channel_bits::kP1 | channel_bits::kLv},
    {Protection::lv_volume_window, channel_bits::kLv},
    {Protection::ordered_venting, channel_bits::kTanks},
};

struct ProtectionDoc {
  Protection id;
  const char* name;
  const char* latches;  // the fault it latches (safety::faults names), or what it does
  const char* doc;
};

inline constexpr ProtectionDoc kProtectionDocs[kProtectionCount] = {
    {Protection::tank_overpressure, "tank_overpressure", "overpressure",
     "every LV/AO/LA reading, gas and bottom, against safety.max_tank_gauge_pa; a reading at the top rail counts as above it"},
    {Protection::supply_overpressure, "supply_overpressure", "supply_overpressure",
     "P1 against safety.max_balance_gauge_pa; a reading at the top rail counts as above it"},
    {Protection::head_cross_check, "head_cross_check", "sensor_implausible",
     "each tank's head (bottom - gas) within [0, full tank] +- 4 mmHg"},
    {Protection::liquid_balance, "liquid_balance", "liquid_imbalance",
     "the three tanks' measured heads against calibration.total_fill_m3"},
    {Protection::gas_balance, "gas_balance", "gas_imbalance",
     "Tank 1's and the LV cushion's gas mass (the LV's liquid from its head) against what g1, g2, g3 passed"},
    {Protection::lv_volume_window, "lv_volume_window", "volume_out_of_range",
     "the estimated V_LV (from the LV head) within [safety.min_lv_volume, safety.max_lv_volume]"},
    {Protection::ordered_venting, "ordered_venting", "(the safe state)",
     "a vent held shut while its tank would take liquid from another, judged on every tank's gas and bottom"},
};
static_assert(ids_are_indices(kProtectionDocs), "kProtectionDocs is indexed by Protection");

static_assert(ids_are_indices(kProtections), "kProtections is indexed by Protection");

// The channels the protections need between them: a configuration must enable all of them.
inline constexpr std::uint8_t kRequiredChannels = [] {
  unsigned mask = 0;
  for (const ProtectionSpec& p : kProtections) mask |= p.channels;
  return static_cast<std::uint8_t>(mask);
}();
static_assert(kRequiredChannels == layout::kAllChannelsMask);

// The first protection (in table order) that `enabled_mask` leaves without a
// channel, and the lowest such channel; `blind` false when none is.
struct BlindProtection {
  bool blind = false;
  Protection protection = Protection::tank_overpressure;
  int channel = 0;
};

constexpr BlindProtection first_blind_protection(std::uint8_t enabled_mask) {
  for (const ProtectionSpec& p : kProtections) {
    const unsigned lacking = p.channels & ~unsigned{enabled_mask};
    if (lacking == 0) continue;
    int channel = 0;
    while (((lacking >> channel) & 1u) == 0) ++channel;
    return {true, p.id, channel};
  }
  return {};
}

constexpr const ProtectionSpec& spec(Protection p) { return kProtections[static_cast<std::size_t>(p)]; }

}  // namespace hmcl::safety
