// Reset handler: from the reset vector to main().
//
// Order matters:
//   1. FPU access (CPACR) before any instruction that might touch the FPU.
//      The compiler may use FP registers for plain copies under the hard-float
//      ABI, so this happens in assembly, before any compiled code runs.
//   2. .data copied from flash, .bss zeroed (.noinit left alone).
//   3. VTOR pointed at our table. Needed: the F7 boots from the address in
//      its BOOT_ADD0 option bytes, 0x0020_0000 from the factory (the
//      flash's ITCM alias, RM0385 §2.4), and the core starts with VTOR at
//      that boot address; the table is linked at its AXIM address
//      0x0800_0000 (linker/stm32f746ng.ld), where the code runs, so the
//      vector fetches take the same path as everything else. A bootloader
//      that moved VTOR is undone by the same write.
//   4. Caches. I-cache on. D-cache on: the stack, .data, .bss and every DMA
//      buffer are in DTCM, which the Cortex-M7 never caches, so no buffer
//      needs cache maintenance; the D-cache then only speeds up reads of
//      constants in flash (AXIM). Code runs from flash over AXIM through the
//      I-cache; the ART accelerator (enabled with the clock tree) only serves
//      the ITCM flash alias, which this image does not use.
//   5. Configurable faults (MemManage, BusFault, UsageFault) get their own
//      handlers instead of escalating to HardFault; divide by zero traps.
//   6. C++ static constructors (.init_array), then main().
#include <cstddef>
#include <cstdint>

#include "hmcl/stm32f7/scb.hpp"

extern "C" {
extern std::uint32_t __data_load;
extern std::uint32_t __data_start;
extern std::uint32_t __data_end;
extern std::uint32_t __bss_start;
extern std::uint32_t __bss_end;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
extern const std::uint32_t __vector_table_start[];  // linker script: start of .isr_vector
int main();
[[noreturn]] void hmcl_start();
}

// Step 1, then the rest in C++.
extern "C" [[gnu::naked, noreturn]] void Reset_Handler() {
  asm volatile(
      "ldr r0, =0xE000ED88      \n"  // SCB->CPACR
      "ldr r1, [r0]             \n"
      "orr r1, r1, #(0xF << 20) \n"  // CP10, CP11 full access
      "str r1, [r0]             \n"
      "dsb                      \n"
      "isb                      \n"
      "b hmcl_start             \n");
}

extern "C" [[noreturn]] void hmcl_start() {
  using namespace hmcl::stm32f7;
  static_assert(scb_cpacr::cp10_cp11_full_access == (0xFu << 20), "keep Reset_Handler's constant in step");

  const std::uint32_t* source = &__data_load;
  for (std::uint32_t* destination = &__data_start; destination < &__data_end;) *destination++ = *source++;
  for (std::uint32_t* word = &__bss_start; word < &__bss_end;) *word++ = 0;

  Scb::VTOR::write(static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__vector_table_start)));
  cpu::data_synchronization_barrier();

  enable_instruction_cache();
  enable_data_cache();

  Scb::SHCSR::set(scb_shcsr::mem_manage_enable | scb_shcsr::bus_fault_enable | scb_shcsr::usage_fault_enable);
  Scb::CCR::set(scb_ccr::divide_by_zero_trap);

  for (void (**constructor)() = __init_array_start; constructor < __init_array_end; ++constructor) (*constructor)();

  (void)main();
  for (;;) {
  }
}
