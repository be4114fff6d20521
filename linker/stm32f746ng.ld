/* STM32F746NG (STM32F746G-DISCO): 1 MiB flash, 320 KiB RAM.
 * Memory map: RM0385 Rev 8, §2.2 (Figure 2, Table 1) and §2.3.
 *
 *   flash  0x0800_0000  1 MiB  AXIM interface (through the L1 I/D-caches)
 *   DTCM   0x2000_0000  64 KiB tightly coupled to the core: zero wait states,
 *                              never cached, reachable by DMA (AHBS port)
 *   SRAM1  0x2001_0000  240 KiB
 *   SRAM2  0x2004_C000  16 KiB
 *
 * Everything the firmware writes lives in DTCM: the stacks, .data, .bss
 * (hot data and every DMA buffer, which must not be cached) and .noinit.
 * The main stack sits at the bottom of DTCM, so an overflow runs into the
 * unmapped space below 0x2000_0000 and faults instead of corrupting data;
 * the fault handlers then switch to their own stack above it.
 */

/* The image may use sectors 0..5 (512 KiB); sectors 6 and 7 (256 KiB each,
 * RM0385 §3, Table 3) are the two configuration slots (docs/formats.md,
 * "Configuration blob"; core/include/hmcl/config/config_slots.hpp), never
 * part of the image. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 512K
  CONFIG_SLOTS (r) : ORIGIN = 0x08080000, LENGTH = 512K
  DTCM  (rwx) : ORIGIN = 0x20000000, LENGTH = 64K
  SRAM1 (rwx) : ORIGIN = 0x20010000, LENGTH = 240K
  SRAM2 (rwx) : ORIGIN = 0x2004C000, LENGTH = 16K
}

ENTRY(Reset_Handler)

HMCL_MAIN_STACK_SIZE  = 8K;
HMCL_FAULT_STACK_SIZE = 512;

__config_slot_a = ORIGIN(CONFIG_SLOTS);
__config_slot_b = ORIGIN(CONFIG_SLOTS) + 256K;

__ram_start = ORIGIN(DTCM);
__ram_end   = ORIGIN(SRAM2) + LENGTH(SRAM2);

SECTIONS
{
  .isr_vector :
  {
    . = ALIGN(512);
    __vector_table_start = .;
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
    KEEP(*(.init))
    KEEP(*(.fini))
  } > FLASH

  .rodata :
  {
    . = ALIGN(4);
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(.preinit_array))
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  /* Never run (main does not return); kept so the image says what it holds. */
  .fini_array :
  {
    . = ALIGN(4);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
  } > FLASH

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __main_stack_limit = .;
    . += HMCL_MAIN_STACK_SIZE;
    __main_stack_top = .;
  } > DTCM

  .fault_stack (NOLOAD) :
  {
    . = ALIGN(8);
    . += HMCL_FAULT_STACK_SIZE;
    __fault_stack_top = .;
  } > DTCM

  /* Survives resets: neither copied nor zeroed by the startup code. */
  .noinit (NOLOAD) :
  {
    . = ALIGN(4);
    *(.noinit .noinit.*)
    . = ALIGN(4);
  } > DTCM

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > DTCM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > DTCM

  /* Cold, large buffers may go here with [[gnu::section(".sram1")]]; none do yet. */
  .sram1 (NOLOAD) : { *(.sram1 .sram1.*) } > SRAM1
}
