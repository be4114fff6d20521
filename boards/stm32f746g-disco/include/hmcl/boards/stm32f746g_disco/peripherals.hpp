// The board's peripherals bound to their drivers, and their bring-up. MCU only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/boards/stm32f746g_disco/valve_outputs.hpp"
#include "hmcl/hal/control_tick.hpp"
#include "hmcl/stm32f7/adc.hpp"
#include "hmcl/stm32f7/adc_pressure_scan.hpp"
#include "hmcl/stm32f7/dma.hpp"
#include "hmcl/stm32f7/dwt.hpp"
#include "hmcl/stm32f7/gpio.hpp"
#include "hmcl/stm32f7/iwdg.hpp"
#include "hmcl/stm32f7/nvic.hpp"
#include "hmcl/stm32f7/rcc.hpp"
#include "hmcl/stm32f7/tick_timer.hpp"
#include "hmcl/stm32f7/usart.hpp"

namespace hmcl::boards::stm32f746g_disco {

using PressureScan = stm32f7::AdcPressureScan<stm32f7::Adc3, stm32f7::Dma2Stream0, kScanLength, stm32f7::Adc1>;

using VcpLink = stm32f7::UsartDmaLink<stm32f7::Usart<stm32f7::base::usart1>, stm32f7::Dma2Stream7, kLinkRxCapacity,
                                      kLinkTxCapacity>;

// The control tick is the completion of a scan (TIM6 TRGO starts it), so the
// loop always runs on a sample a few tens of microseconds old.
class ScanCompleteTick {
 public:
  explicit ScanCompleteTick(const PressureScan& scan) : scan_(scan) {}
  std::uint32_t count() const { return scan_.completed_scans(); }

 private:
  const PressureScan& scan_;
};
static_assert(hal::ControlTick<ScanCompleteTick>);

// Interrupt priorities (0 = most urgent). RX first: a byte must be taken
// within one character time (11 us at 921.6 kbit/s).
inline constexpr std::uint8_t kPriorityUsartRx = 1;
inline constexpr std::uint8_t kPriorityScan = 2;
inline constexpr std::uint8_t kPriorityAdcError = 2;

inline constexpr PressureScan::Config scan_config() {
  PressureScan::Config config{};
  std::size_t rank = 0;
  for (const auto& sensor : kSensors) {
    if (sensor.adc == AdcInstance::adc3) {
      config.scan_adc_channels[rank] = sensor.adc_input;
      config.scan_destinations[rank] = static_cast<std::uint8_t>(sensor.channel);
      ++rank;
    } else {
      config.companion_adc_channel = sensor.adc_input;
      config.companion_destination = static_cast<std::uint8_t>(sensor.channel);
    }
  }
  config.sample_time = kAdcSampleTime;
  config.dma_channel = kAdc3DmaChannel;
  config.trigger = stm32f7::adc_cr2::trigger_tim6_trgo;
  return config;
}

inline void start_pressure_scan(PressureScan& scan) {
  using namespace stm32f7;
  for (const auto& sensor : kSensors) {
    enable_port_clock(sensor.pin.port);
    configure_analog(sensor.pin);
  }
  enable_clock<Rcc::AHB1ENR>(rcc_ahb1::dma2);
  enable_clock<Rcc::APB2ENR>(rcc_apb2::adc1 | rcc_apb2::adc3);
  enable_clock<Rcc::APB1ENR>(rcc_apb1::tim6);
  AdcCommon::CCR::write_field(adc_common_ccr::prescaler, adc_common_ccr::prescaler_code(kAdcPrescaler));
  // The timebase first, while no ADC listens to TRGO yet (tick_timer.hpp).
  Tim6TickTimer::configure(tick_timebase_for(kClockTree.apb1_timer_hz(), kControlTickHz));
  scan.start(scan_config());
  Nvic::set_priority(irq::dma2_stream0, kPriorityScan);
  Nvic::set_priority(irq::adc, kPriorityAdcError);
  Nvic::enable(irq::dma2_stream0);
  Nvic::enable(irq::adc);
}

inline void start_tick() { stm32f7::Tim6TickTimer::start(); }

inline void start_vcp_link(VcpLink& link) {
  using namespace stm32f7;
  enable_port_clock(kVcpTxPin.port);
  enable_port_clock(kVcpRxPin.port);
  configure_alternate(kVcpTxPin, kAfUsart1);
  configure_alternate(kVcpRxPin, kAfUsart1, OutputSpeed::high, Pull::up);  // idle-high line if the ST-LINK is off
  enable_clock<Rcc::AHB1ENR>(rcc_ahb1::dma2);
  enable_clock<Rcc::APB2ENR>(rcc_apb2::usart1);
  link.start({kUsart1KernelHz, kVcpBaud, kUsart1TxDmaChannel});
  Nvic::set_priority(irq::usart1, kPriorityUsartRx);
  Nvic::enable(irq::usart1);
}

inline bool start_watchdog() { return stm32f7::IndependentWatchdog::start(kWatchdogPrescalerCode, kWatchdogReload); }

}  // namespace hmcl::boards::stm32f746g_disco
