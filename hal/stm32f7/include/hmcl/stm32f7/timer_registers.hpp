// Register layout shared by the STM32F7 timers. RM0385 Rev 8: advanced
// TIM1/TIM8 §23.4, general-purpose TIM2-TIM5 §24.4, TIM9-TIM14 §25.4, basic
// TIM6/TIM7 §26.4. Offsets are the same in all of them where the register
// exists.
#pragma once

#include <cstdint>

#include "hmcl/stm32f7/register.hpp"

namespace hmcl::stm32f7 {

namespace tim_offset {
inline constexpr std::uintptr_t cr1 = 0x00;
inline constexpr std::uintptr_t cr2 = 0x04;
inline constexpr std::uintptr_t dier = 0x0C;
inline constexpr std::uintptr_t sr = 0x10;
inline constexpr std::uintptr_t egr = 0x14;
inline constexpr std::uintptr_t ccmr1 = 0x18;  // channels 1, 2
inline constexpr std::uintptr_t ccer = 0x20;
inline constexpr std::uintptr_t cnt = 0x24;
inline constexpr std::uintptr_t psc = 0x28;
inline constexpr std::uintptr_t arr = 0x2C;
inline constexpr std::uintptr_t ccr1 = 0x34;  // CCR2..CCR4 follow every 4 bytes
inline constexpr std::uintptr_t bdtr = 0x44;  // TIM1/TIM8 only
inline constexpr std::uintptr_t register_stride = 0x04;
}  // namespace tim_offset

namespace tim_cr1 {
inline constexpr std::uint32_t counter_enable = bit(0);      // CEN
inline constexpr std::uint32_t update_request_source = bit(2);  // URS: only overflow raises UIF
inline constexpr std::uint32_t auto_reload_preload = bit(7);  // ARPE
}  // namespace tim_cr1

namespace tim_cr2 {
inline constexpr Field master_mode{4, 3};  // MMS
inline constexpr std::uint32_t trgo_on_update = 0b010;
}  // namespace tim_cr2

namespace tim_sr {
inline constexpr std::uint32_t update_interrupt_flag = 1u << 0;  // UIF, rc_w0: write 0 to clear
}  // namespace tim_sr

namespace tim_egr {
inline constexpr std::uint32_t update_generation = bit(0);  // UG: load PSC/ARR/CCR preloads now
}

namespace tim_ccmr {
// Output-compare fields of one channel inside CCMRx; the second channel of a
// register sits 8 bits higher. OCxM is 4 bits split as [6:4] and [16].
inline constexpr unsigned kSecondChannelShift = 8;
inline constexpr std::uint32_t preload_enable = bit(3);  // OCxPE
inline constexpr Field mode_low{4, 3};
inline constexpr std::uint32_t mode_bit3 = bit(16);
inline constexpr std::uint32_t pwm_mode_1 = 0b0110;  // active while CNT < CCR
}  // namespace tim_ccmr

namespace tim_ccer {
inline constexpr unsigned kBitsPerChannel = 4;
inline constexpr std::uint32_t output_enable = bit(0);  // CCxE, at 4 * (channel - 1)
}  // namespace tim_ccer

namespace tim_bdtr {
inline constexpr std::uint32_t main_output_enable = bit(15);  // MOE, advanced timers
}

inline volatile std::uint32_t* timer_register(std::uintptr_t timer_base, std::uintptr_t offset) {
  return reinterpret_cast<volatile std::uint32_t*>(timer_base + offset);
}

}  // namespace hmcl::stm32f7
