// Cortex-M7 instructions the drivers need, as inline functions.
// Cortex-M7 Devices Generic User Guide §3 (instruction set): DSB, ISB, WFI, CPSID/CPSIE.
#pragma once

#include <cstdint>

namespace hmcl::stm32f7::cpu {

inline void data_synchronization_barrier() { asm volatile("dsb 0xF" ::: "memory"); }
inline void data_memory_barrier() { asm volatile("dmb 0xF" ::: "memory"); }
inline void instruction_synchronization_barrier() { asm volatile("isb 0xF" ::: "memory"); }
inline void wait_for_interrupt() { asm volatile("wfi" ::: "memory"); }
inline void disable_interrupts() { asm volatile("cpsid i" ::: "memory"); }
inline void enable_interrupts() { asm volatile("cpsie i" ::: "memory"); }
inline void disable_faults() { asm volatile("cpsid f" ::: "memory"); }

// Sleeps until an interrupt is pending unless `ready()` already holds. PRIMASK
// is set around the test so an interrupt that fires between the test and the
// WFI still wakes the core (WFI wakes on a pending interrupt even when
// PRIMASK masks it; the handler runs when PRIMASK is cleared).
template <typename Ready>
inline void sleep_until(Ready ready) {
  disable_interrupts();
  if (!ready()) wait_for_interrupt();
  enable_interrupts();
}

}  // namespace hmcl::stm32f7::cpu
