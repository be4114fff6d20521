// System control block and caches. Cortex-M7 Devices Generic User Guide
// §4.3 (System control block), §4.6 (FPU: CPACR), §4.8 (cache maintenance).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hmcl/stm32f7/cortex_m7.hpp"
#include "hmcl/stm32f7/memory_map.hpp"
#include "hmcl/stm32f7/register.hpp"

namespace hmcl::stm32f7 {

struct Scb {
  using VTOR = Register<base::scb + 0x08>;    // §4.3.4
  using AIRCR = Register<base::scb + 0x0C>;   // §4.3.5
  using CCR = Register<base::scb + 0x14>;     // §4.3.7
  using SHCSR = Register<base::scb + 0x24>;   // §4.3.9
  using CFSR = Register<base::scb + 0x28>;    // §4.3.10
  using HFSR = Register<base::scb + 0x2C>;    // §4.3.11
  using MMFAR = Register<base::scb + 0x34>;   // §4.3.12
  using BFAR = Register<base::scb + 0x38>;    // §4.3.13
  using CCSIDR = Register<base::scb + 0x80>;  // §4.8.3
  using CSSELR = Register<base::scb + 0x84>;  // §4.8.4
  using CPACR = Register<base::scb + 0x88>;   // §4.6.1
};

struct CacheMaintenance {
  using ICIALLU = Register<base::cache_maintenance + 0x00>;  // invalidate all I-cache to PoU
  using DCIMVAC = Register<base::cache_maintenance + 0x0C>;  // invalidate D-cache line by address to PoC
  using DCISW = Register<base::cache_maintenance + 0x10>;    // invalidate D-cache line by set/way
};

namespace scb_aircr {
inline constexpr std::uint32_t vector_key = 0x05FAu << 16;  // VECTKEY: writes without it are ignored
inline constexpr std::uint32_t system_reset_request = bit(2);
}  // namespace scb_aircr

namespace scb_ccr {
inline constexpr std::uint32_t divide_by_zero_trap = bit(4);
inline constexpr std::uint32_t data_cache = bit(16);
inline constexpr std::uint32_t instruction_cache = bit(17);
}  // namespace scb_ccr

namespace scb_shcsr {
inline constexpr std::uint32_t mem_manage_enable = bit(16);
inline constexpr std::uint32_t bus_fault_enable = bit(17);
inline constexpr std::uint32_t usage_fault_enable = bit(18);
}  // namespace scb_shcsr

namespace scb_cfsr {
inline constexpr std::uint32_t mem_manage_stacking_error = bit(4);   // MSTKERR
inline constexpr std::uint32_t mmfar_valid = bit(7);                 // MMARVALID
inline constexpr std::uint32_t bus_stacking_error = bit(12);         // STKERR
inline constexpr std::uint32_t bfar_valid = bit(15);                 // BFARVALID
}  // namespace scb_cfsr

namespace scb_cpacr {
inline constexpr std::uint32_t cp10_cp11_full_access = 0b1111u << 20;
}

namespace scb_ccsidr {
inline constexpr Field associativity{3, 10};  // ways - 1
inline constexpr Field sets{13, 15};          // sets - 1
}  // namespace scb_ccsidr

// Cortex-M7 L1 D-cache geometry for set/way operations: 32-byte lines (set
// index from bit 5), way index in the top bits (bit 30 for four ways).
inline constexpr unsigned kCacheLineShift = 5;
inline constexpr unsigned kDataCacheWayShift = 30;

inline void enable_fpu() {
  Scb::CPACR::set(scb_cpacr::cp10_cp11_full_access);
  cpu::data_synchronization_barrier();
  cpu::instruction_synchronization_barrier();
}

inline void enable_instruction_cache() {
  cpu::data_synchronization_barrier();
  cpu::instruction_synchronization_barrier();
  CacheMaintenance::ICIALLU::write(0);
  cpu::data_synchronization_barrier();
  cpu::instruction_synchronization_barrier();
  Scb::CCR::set(scb_ccr::instruction_cache);
  cpu::data_synchronization_barrier();
  cpu::instruction_synchronization_barrier();
}

// The D-cache holds random tags after reset: invalidate every line before
// turning it on (Generic User Guide §4.8.7, "Enabling the data cache").
inline void enable_data_cache() {
  Scb::CSSELR::write(0);  // level 1 data cache
  cpu::data_synchronization_barrier();
  const std::uint32_t geometry = Scb::CCSIDR::read();
  const std::uint32_t sets = scb_ccsidr::sets.extract(geometry) + 1;
  const std::uint32_t ways = scb_ccsidr::associativity.extract(geometry) + 1;
  for (std::uint32_t set = 0; set < sets; ++set) {
    for (std::uint32_t way = 0; way < ways; ++way) {
      CacheMaintenance::DCISW::write((way << kDataCacheWayShift) | (set << kCacheLineShift));
    }
  }
  cpu::data_synchronization_barrier();
  Scb::CCR::set(scb_ccr::data_cache);
  cpu::data_synchronization_barrier();
  cpu::instruction_synchronization_barrier();
}

// Drops the D-cache's copies of [address, address + bytes), so the next
// read sees memory as it is now: after the flash under them was erased or
// programmed behind the cache (through the flash interface, not a store
// the cache saw). Generic User Guide §4.8.5.
inline void invalidate_data_cache(std::uintptr_t address, std::size_t bytes) {
  constexpr std::uintptr_t kLine = std::uintptr_t{1} << kCacheLineShift;
  cpu::data_synchronization_barrier();
  for (std::uintptr_t line = address & ~(kLine - 1); line < address + bytes; line += kLine) {
    CacheMaintenance::DCIMVAC::write(static_cast<std::uint32_t>(line));
  }
  cpu::data_synchronization_barrier();
  cpu::instruction_synchronization_barrier();
}

[[noreturn]] inline void system_reset() {
  cpu::data_synchronization_barrier();
  Scb::AIRCR::write(scb_aircr::vector_key | scb_aircr::system_reset_request);
  cpu::data_synchronization_barrier();
  for (;;) {
  }
}

}  // namespace hmcl::stm32f7
