// The control-period timebase: a basic timer (TIM6) whose update event is
// routed to TRGO (RM0385 §26.3.7, MMS = 010) and starts one ADC scan per
// period. The control loop itself is released by the scan's DMA interrupt,
// so it always runs on a sample a few microseconds old (see
// docs/firmware.md, "Timing").
#pragma once

#include <cstdint>

#include "hmcl/stm32f7/memory_map.hpp"
#include "hmcl/stm32f7/timer_registers.hpp"

namespace hmcl::stm32f7 {

struct TickTimebase {
  std::uint32_t prescaler;  // counter clock = timer clock / (prescaler + 1)
  std::uint32_t period;     // update every period + 1 counts
};

// Prescaler and period for `tick_hz` from `timer_clock_hz`, counting at 1 MHz.
constexpr TickTimebase tick_timebase_for(std::uint32_t timer_clock_hz, std::uint32_t tick_hz) {
  constexpr std::uint32_t kCounterHz = 1'000'000;
  return {timer_clock_hz / kCounterHz - 1u, kCounterHz / tick_hz - 1u};
}

template <std::uintptr_t TimerBase>
struct TickTimer {
  // The UG that loads PSC is an update event too: written before MMS routes
  // updates to TRGO, it starts no ADC scan (one started now would convert
  // inside the ADC's stabilisation time and might feed the first step),
  // and UIF, which it may set, is cleared after it, so the first update
  // seen is the counter's.
  static void configure(const TickTimebase& timebase) {
    *timer_register(TimerBase, tim_offset::cr2) = 0;  // TRGO = reset (MMS 000) until the timebase is loaded
    *timer_register(TimerBase, tim_offset::cr1) = tim_cr1::update_request_source;
    *timer_register(TimerBase, tim_offset::psc) = timebase.prescaler;
    *timer_register(TimerBase, tim_offset::arr) = timebase.period;
    *timer_register(TimerBase, tim_offset::egr) = tim_egr::update_generation;  // load PSC now
    *timer_register(TimerBase, tim_offset::sr) = ~tim_sr::update_interrupt_flag;
    *timer_register(TimerBase, tim_offset::cr2) = tim_cr2::master_mode(tim_cr2::trgo_on_update);
  }
  static void start() {
    *timer_register(TimerBase, tim_offset::cr1) =
        tim_cr1::update_request_source | tim_cr1::auto_reload_preload | tim_cr1::counter_enable;
  }
};

using Tim6TickTimer = TickTimer<base::tim6>;

}  // namespace hmcl::stm32f7
