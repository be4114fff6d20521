// The STM32F746G-DISCO as data: clocks, which pin and ADC input carries each
// pressure sensor, which timer channel drives each valve, calibration
// defaults and valve current ranges. Everything is constexpr and checked at
// compile time; docs/firmware.md has the same tables for the person wiring
// the bench. Pin facts: UM1907 (board), RM0385 and the STM32F746NG datasheet
// (alternate functions); see docs/firmware.md for what was checked where.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hmcl/config/board_constraints.hpp"
#include "hmcl/hal/bench_channels.hpp"
#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/model/bench_topology.hpp"
#include "hmcl/stm32f7/adc.hpp"
#include "hmcl/stm32f7/clock_tree.hpp"
#include "hmcl/stm32f7/gpio.hpp"
#include "hmcl/stm32f7/memory_map.hpp"
#include "hmcl/stm32f7/tim_pwm.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/units.hpp"

namespace hmcl::boards::stm32f746g_disco {

using layout::PressureChannel;
using layout::GasValve;
using stm32f7::Pin;
using stm32f7::Port;

inline constexpr std::string_view kName = "STM32F746G-DISCO";
inline constexpr telemetry::BoardId kBoardId = telemetry::BoardId::stm32f746g_disco;

// ---------------------------------------------------------------- clocks
// 25 MHz crystal (X2; UM1907, HSE clock source) -> PLL: 25/25 = 1 MHz VCO input,
// x432 = 432 MHz VCO, /2 = 216 MHz SYSCLK, /9 = 48 MHz for USB/SDMMC/RNG.
inline constexpr stm32f7::ClockTreeConfig kClockTree{
    .hse_hz = 25'000'000,
    .pll_m = 25, .pll_n = 432, .pll_p = 2, .pll_q = 9,
    .ahb_divider = 1, .apb1_divider = 4, .apb2_divider = 2,
    .flash_wait_states = 7,  // RM0385 Table 5: 210 < HCLK <= 216 MHz at 2.7-3.6 V
};
static_assert(kClockTree.hse_hz / kClockTree.pll_m >= 1'000'000 &&
              kClockTree.hse_hz / kClockTree.pll_m <= 2'000'000, "PLL input 1..2 MHz (RM0385 §5.3.2)");
static_assert(kClockTree.vco_hz() >= 100'000'000 && kClockTree.vco_hz() <= 432'000'000, "VCO 100..432 MHz");
static_assert(kClockTree.sysclk_hz() == 216'000'000);
static_assert(kClockTree.pll48_hz() == 48'000'000);
static_assert(kClockTree.pclk1_hz() == 54'000'000, "APB1 at its 54 MHz limit");
static_assert(kClockTree.pclk2_hz() == 108'000'000, "APB2 at its 108 MHz limit");
static_assert(kClockTree.apb1_timer_hz() == 108'000'000 && kClockTree.apb2_timer_hz() == 216'000'000);

// ---------------------------------------------------------------- control timing
inline constexpr std::uint32_t kControlTickHz = 1000;
inline constexpr float kControlPeriodS = 1.0f / static_cast<float>(kControlTickHz);
inline constexpr std::uint32_t kTelemetryDivider = 100;  // Telemetry at 10 Hz; ValveCommand every tick

// ---------------------------------------------------------------- pressure sensors
enum class AdcInstance : std::uint8_t { adc1 = 1, adc3 = 3 };

struct SensorWiring {
  PressureChannel channel;
  std::string_view name;
  Pin pin;
  std::string_view connector;  // where the wire goes on the board
  AdcInstance adc;
  std::uint8_t adc_input;  // ADCx_INn
};

// Only six ADC inputs reach the Arduino header, all on ADC3 (A0..A5; no
// digital header pin is analogue-capable). The seventh sensor goes to PA4
// (ADC1_IN4), which leaves the board only on the camera connector P1 and is
// free when no camera module is fitted. ADC3 cannot convert PA4, so ADC1
// converts it on the same trigger (see AdcPressureScan's companion).
inline constexpr std::array<SensorWiring, layout::kPressureChannelCount> kSensors{{
    {layout::kBalancePressure, "P1", {Port::a, 0}, "CN5 A0", AdcInstance::adc3, 0},
    {layout::kLvGasPressure, "P_LV,g", {Port::f, 10}, "CN5 A1", AdcInstance::adc3, 8},
    {layout::kLvPressure, "P_LV", {Port::f, 9}, "CN5 A2", AdcInstance::adc3, 7},
    {layout::kAoGasPressure, "P_AO,g", {Port::f, 8}, "CN5 A3", AdcInstance::adc3, 6},
    {layout::kAoPressure, "P_AO", {Port::f, 7}, "CN5 A4", AdcInstance::adc3, 5},
    {layout::kLaGasPressure, "P_LA,g", {Port::f, 6}, "CN5 A5", AdcInstance::adc3, 4},
    {layout::kLaPressure, "P_LA", {Port::a, 4}, "P1 (camera) DCMI_HSYNC", AdcInstance::adc1, 4},
}};

inline constexpr std::size_t kScanLength = 6;  // ADC3 ranks; the seventh channel is ADC1's
inline constexpr std::uint32_t kAdcPrescaler = 4;  // PCLK2 108 MHz / 4 = 27 MHz (max 36 MHz)
inline constexpr stm32f7::AdcSampleTime kAdcSampleTime = stm32f7::AdcSampleTime::cycles_144;
inline constexpr std::uint32_t kAdcClockHz = kClockTree.pclk2_hz() / kAdcPrescaler;
inline constexpr std::uint32_t kScanDurationNs =
    static_cast<std::uint32_t>(kScanLength * (stm32f7::sample_time_cycles(kAdcSampleTime) +
                                              stm32f7::kAdcConversionCycles12Bit) * 1'000'000'000ull / kAdcClockHz);
static_assert(kAdcClockHz <= 36'000'000, "ADC clock limit at VDDA >= 2.4 V");
static_assert(kScanDurationNs < 100'000, "a scan must end long before the next control tick");

// Sensor front end (assumption, see docs/firmware.md): each sensor is
// conditioned to 0-3.3 V for -20..300 mmHg gauge, VREF+ = VDDA = 3.3 V, so
// the 12-bit code spans -20..300 mmHg linearly. Code 0 lies below
// atmospheric so that a transducer's negative offset is read, not clipped
// (the calibration measures it at zero gauge: docs/control.md §9).
inline constexpr float kSensorBottomMmHg = -20.0f;
inline constexpr float kSensorFullScaleMmHg = 300.0f;
inline constexpr std::uint16_t kAdcFullScaleCode = 4095;  // 12-bit conversions
inline constexpr io::SensorCalibration<float> kDefaultCalibration = [] {
  io::SensorCalibration<float> calibration{};
  calibration.full_scale_counts = kAdcFullScaleCode;
  for (auto& channel : calibration.channels) {
    channel = {units::mmhg_to_pa(kSensorBottomMmHg),
               units::mmhg_to_pa(kSensorFullScaleMmHg - kSensorBottomMmHg) / static_cast<float>(kAdcFullScaleCode)};
  }
  return calibration;
}();

// ---------------------------------------------------------------- valves
// What each valve joins, and so whether it vents, is model::kGasValveLinks
// (hmcl/model/bench_topology.hpp); the wiring only says how it is driven.
struct ValveWiring {
  GasValve valve;
  std::string_view name;
  bool normally_closed;  // true: no current = closed
  Pin pin;
  std::string_view connector;
  stm32f7::PwmChannel pwm;
  std::uint8_t alternate_function;
};

inline constexpr std::uint8_t kAfTim4 = 2;   // AF2: TIM3/4/5
inline constexpr std::uint8_t kAfTim8 = 3;   // AF3: TIM8/9/10/11
inline constexpr std::uint8_t kAfTim12 = 9;  // AF9: TIM12/13/14

// Three timers, all PWM at the same frequency. g2/g3, the LV pair the
// controller moves most, share TIM8 so they update on the same edge.
inline constexpr std::array<ValveWiring, layout::kGasValveCount> kValves{{
    {layout::kSupplyValve, "g1", true, {Port::c, 6}, "CN4 D1", {stm32f7::base::tim8, 1, true}, kAfTim8},
    {layout::kLvInletValve, "g2", true, {Port::c, 7}, "CN4 D0", {stm32f7::base::tim8, 2, true}, kAfTim8},
    {layout::kLvVentValve, "g3", true, {Port::i, 2}, "CN7 D8", {stm32f7::base::tim8, 4, true}, kAfTim8},
    {layout::kLaInletValve, "g4", true, {Port::b, 8}, "CN7 D15", {stm32f7::base::tim4, 3, false}, kAfTim4},
    {layout::kAoInletValve, "g5", true, {Port::b, 9}, "CN7 D14", {stm32f7::base::tim4, 4, false}, kAfTim4},
    {layout::kLaVentValve, "g6", true, {Port::h, 6}, "CN4 D6", {stm32f7::base::tim12, 1, false}, kAfTim12},
    {layout::kAoVentValve, "g7", true, {Port::b, 15}, "CN7 D11", {stm32f7::base::tim12, 2, false}, kAfTim12},
}};

// Output code 0..4095 = PWM duty 0..100 % = 0..3.3 V average into an external
// V->I driver (assumption: 50 mA/V, so 0..165 mA; see docs/firmware.md).
inline constexpr std::uint16_t kValveFullScaleCode = 4095;  // 12-bit output codes, as a DAC would take
inline constexpr float kValveFullScaleCurrentMa = 165.0f;
constexpr std::uint16_t valve_code_for_current_ma(float current_ma) {
  if (!(current_ma > 0.0f)) return 0;
  if (current_ma >= kValveFullScaleCurrentMa) return kValveFullScaleCode;
  return static_cast<std::uint16_t>(current_ma / kValveFullScaleCurrentMa * kValveFullScaleCode + 0.5f);
}

// ARR = 4094: the counter runs 0..4094 (4095 steps), PWM mode 1 is high while
// CNT < CCR, so CCR = code gives duty code/4095 exactly and 4095 is 100 %.
inline constexpr std::uint32_t kPwmPeriodRegister = kValveFullScaleCode - 1u;
// Both timer buses count at 108 MHz: TIM8 (APB2, 216 MHz) /2, TIM4/TIM12 (APB1, 108 MHz) /1.
inline constexpr std::uint32_t kPwmCounterHz = 108'000'000;
inline constexpr stm32f7::PwmTimebase kApb2PwmTimebase{kClockTree.apb2_timer_hz() / kPwmCounterHz - 1u,
                                                       kPwmPeriodRegister};
inline constexpr stm32f7::PwmTimebase kApb1PwmTimebase{kClockTree.apb1_timer_hz() / kPwmCounterHz - 1u,
                                                       kPwmPeriodRegister};
inline constexpr std::uint32_t kPwmFrequencyHz = kPwmCounterHz / (kPwmPeriodRegister + 1u);  // 26.37 kHz
static_assert(kPwmFrequencyHz > 20'000, "PWM above the audible range and far above the V->I filter corner");

// Safe state: inlets closed, vents open, whatever kind of valve each one is.
constexpr std::uint16_t safe_code(const ValveWiring& wiring) {
  const bool want_open = model::is_vent(wiring.valve);
  const bool energise = want_open == wiring.normally_closed;
  return energise ? kValveFullScaleCode : std::uint16_t{0};
}
inline constexpr hal::ValveCodes kSafeValveCodes = [] {
  hal::ValveCodes codes{};
  for (const auto& wiring : kValves) codes[static_cast<std::size_t>(wiring.valve)] = safe_code(wiring);
  return codes;
}();

// ---------------------------------------------------------------- configuration
// What any configuration blob for this board must agree with (checked at boot
// and for every upload): the control tick, the 12-bit sensor codes and the
// valve drive's full scale. The built-in default is default_config_blob.hpp,
// generated from the pv scenario (tests/firmware checks it is current and fits).
inline constexpr config::BoardConstraints kConfigConstraints{
    .control_period_s = kControlPeriodS,
    .adc_full_scale_counts = kAdcFullScaleCode,
    .valve_full_scale_code = kValveFullScaleCode,
    .valve_full_scale_current_ma = kValveFullScaleCurrentMa,
    .sensor_bottom_gauge_pa = units::mmhg_to_pa(kSensorBottomMmHg),
    .sensor_top_gauge_pa = units::mmhg_to_pa(kSensorFullScaleMmHg),
};
static_assert(kConfigConstraints.valve_full_scale_current_ma == 165.0f && kConfigConstraints.valve_full_scale_code == 4095,
              "valve drive: 0..165 mA over codes 0..4095 (docs/firmware.md)");
static_assert(kConfigConstraints.adc_full_scale_counts == 4095 && kSensorBottomMmHg == -20.0f &&
                  kSensorFullScaleMmHg == 300.0f,
              "sensors: -20..300 mmHg over 4095 counts (docs/firmware.md)");

// Two configuration slots, one flash sector each (sectors 6 and 7, 256 KiB
// each, RM0385 §3, Table 3), far above the image. Their addresses come
// from the linker script (__config_slot_a/b, linker/stm32f746ng.ld). Reading
// them needs no driver; an applied upload is written to one of them
// (config_flash.hpp, firmware/config_store.hpp). On a fresh board both read
// as erased and the built-in default is used (kConfigFallback).
inline constexpr std::size_t kConfigSlotSectorBytes = 256 * 1024;  // firmware/main.cpp checks a slot fits

// ---------------------------------------------------------------- serial link
// USART1 TX PA9 / RX PB7 go to the ST-LINK/V2-1, which presents them as a USB
// virtual COM port (UM1907, ST-LINK/V2-1 VCP).
inline constexpr Pin kVcpTxPin{Port::a, 9};
inline constexpr Pin kVcpRxPin{Port::b, 7};
inline constexpr std::uint8_t kAfUsart1 = 7;
// A ValveCommand frame (60 bytes) every millisecond needs > 600 kbit/s.
inline constexpr std::uint32_t kVcpBaud = 921'600;
// USART DMA buffers: RX holds 5.5 ms of bytes at 921.6 kbit/s; TX holds one
// tick's largest batch (firmware Application::kMaxBatchSize, 323 B with a
// LinkStatus frame; main.cpp and tests/firmware check it fits).
inline constexpr std::size_t kLinkRxCapacity = 512;
inline constexpr std::size_t kLinkTxCapacity = 352;
inline constexpr std::uint32_t kUsart1KernelHz = kClockTree.pclk2_hz();  // DCKCFGR2.USART1SEL = PCLK2 (reset value)
inline constexpr std::uint32_t kUsart1TxDmaChannel = 4;  // DMA2 stream 7 channel 4 (RM0385 Table 28)
inline constexpr std::uint32_t kAdc3DmaChannel = 2;      // DMA2 stream 0 channel 2 (RM0385 Table 28)
static_assert(static_cast<std::uint64_t>(telemetry::kFrameSizeOf<telemetry::ValveCommand>) * 10u * kControlTickHz <
                  kVcpBaud, "the link must carry one ValveCommand per control period");

// ---------------------------------------------------------------- watchdog
// LSI / 4 with reload 30: 3.75 ms at the nominal 32 kHz, 2.6 ms at the data
// sheet's fastest LSI (47 kHz), 7.1 ms at its slowest (17 kHz): a hung loop
// leaves the valves at their last codes for at most 7.1 ms before the reset
// floats the pins (their drivers' pull-downs: no current), and the loop may
// miss two periods without a reset. A timer's break input would cut the
// outputs in hardware, but of the valves' timers only TIM8 has one (TIM4 and
// TIM12 have none), and it takes an external pin or a clock-security, PVD or
// core-lockup event (RM0385, advanced-control timers and SYSCFG_CBR), not a
// loop that stops feeding the watchdog: the watchdog's reset is that cut.
inline constexpr std::uint32_t kWatchdogPrescalerCode = 0;  // /4
inline constexpr std::uint32_t kWatchdogReload = 30;
inline constexpr std::uint32_t kLsiMinHz = 17'000;
inline constexpr std::uint32_t kLsiMaxHz = 47'000;
static_assert(4u * kWatchdogReload * 1000u / kLsiMaxHz >= 2u, "watchdog never shorter than 2 control periods");
static_assert(4u * kWatchdogReload * 1000u <= 8u * kLsiMinHz, "watchdog at most 8 ms on the slowest LSI");

}  // namespace hmcl::boards::stm32f746g_disco
