// The STM32F746G-DISCO tables are consistent: every sensor and valve has its
// own pin and converter input / timer channel, calibration round-trips.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <tuple>
#include <utility>

#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/stm32f7/usart.hpp"

namespace hmcl::boards::stm32f746g_disco {
namespace {

std::pair<int, int> key(const stm32f7::Pin& pin) { return {static_cast<int>(pin.port), pin.number}; }

TEST(BoardTables, SevenSensorsOnDistinctPinsAndInputsInChannelOrder) {
  std::set<std::pair<int, int>> pins;
  std::set<std::pair<int, int>> inputs;
  for (std::size_t i = 0; i < kSensors.size(); ++i) {
    const SensorWiring& sensor = kSensors[i];
    EXPECT_EQ(static_cast<std::size_t>(sensor.channel), i) << sensor.name << " out of PressureChannel order";
    EXPECT_LE(sensor.pin.number, 15);
    EXPECT_LE(sensor.adc_input, 18);
    pins.insert(key(sensor.pin));
    inputs.insert({static_cast<int>(sensor.adc), sensor.adc_input});
  }
  EXPECT_EQ(pins.size(), layout::kPressureChannelCount);
  EXPECT_EQ(inputs.size(), layout::kPressureChannelCount);
}

// RM0385 / datasheet: which pins each converter input is bonded to.
TEST(BoardTables, SensorPinsCarryTheConverterInputsTheTableClaims) {
  auto expected_input = [](const SensorWiring& s) -> int {
    if (s.pin == stm32f7::Pin{Port::a, 0}) return 0;  // ADC123_IN0
    if (s.pin == stm32f7::Pin{Port::a, 4}) return s.adc == AdcInstance::adc3 ? -1 : 4;  // ADC12_IN4 only
    if (s.pin.port == Port::f && s.pin.number >= 6 && s.pin.number <= 10) {
      return s.adc == AdcInstance::adc3 ? s.pin.number - 2 : -1;  // PF6..PF10 = ADC3_IN4..IN8
    }
    return -1;
  };
  for (const auto& sensor : kSensors) EXPECT_EQ(sensor.adc_input, expected_input(sensor)) << sensor.name;
}

TEST(BoardTables, ScanCoversSixAdc3InputsPlusOneCompanion) {
  const auto on_adc3 = std::count_if(kSensors.begin(), kSensors.end(),
                                     [](const SensorWiring& s) { return s.adc == AdcInstance::adc3; });
  EXPECT_EQ(static_cast<std::size_t>(on_adc3), kScanLength);
  EXPECT_EQ(kSensors.size() - kScanLength, 1u);
}

TEST(BoardTables, SevenValvesOnDistinctPinsAndTimerChannels) {
  std::set<std::pair<int, int>> pins;
  std::set<std::pair<std::uintptr_t, int>> outputs;
  for (std::size_t i = 0; i < kValves.size(); ++i) {
    const ValveWiring& valve = kValves[i];
    EXPECT_EQ(static_cast<std::size_t>(valve.valve), i) << valve.name << " out of Valve order";
    EXPECT_GE(valve.pwm.channel, 1);
    EXPECT_LE(valve.pwm.channel, 4);
    EXPECT_EQ(valve.pwm.advanced_timer, valve.pwm.timer_base == stm32f7::base::tim8 ||
                                            valve.pwm.timer_base == stm32f7::base::tim1);
    if (valve.pwm.timer_base == stm32f7::base::tim12) {
      EXPECT_LE(valve.pwm.channel, 2) << "TIM12 has two channels";
    }
    pins.insert(key(valve.pin));
    outputs.insert({valve.pwm.timer_base, valve.pwm.channel});
  }
  EXPECT_EQ(pins.size(), layout::kGasValveCount);
  EXPECT_EQ(outputs.size(), layout::kGasValveCount);
}

TEST(BoardTables, ValveAndSensorPinsDoNotCollideWithEachOtherOrTheVcp) {
  std::set<std::pair<int, int>> used{key(kVcpTxPin), key(kVcpRxPin)};
  for (const auto& sensor : kSensors) EXPECT_TRUE(used.insert(key(sensor.pin)).second) << sensor.name;
  for (const auto& valve : kValves) EXPECT_TRUE(used.insert(key(valve.pin)).second) << valve.name;
}

TEST(BoardTables, AlternateFunctionMatchesTheTimer) {
  for (const auto& valve : kValves) {
    const auto timer = valve.pwm.timer_base;
    const int expected = timer == stm32f7::base::tim8 ? 3 : timer == stm32f7::base::tim4 ? 2 : 9;
    EXPECT_EQ(valve.alternate_function, expected) << valve.name << " (AF2 TIM3-5, AF3 TIM8-11, AF9 TIM12-14)";
  }
}

TEST(BoardTables, SafeStateClosesInletsAndOpensVents) {
  for (const auto& valve : kValves) {
    const std::uint16_t code = kSafeValveCodes[static_cast<std::size_t>(valve.valve)];
    const bool energised = code == kValveFullScaleCode;
    ASSERT_TRUE(energised || code == 0) << valve.name;
    const bool open = energised == valve.normally_closed;
    EXPECT_EQ(open, model::is_vent(valve.valve)) << valve.name;
  }
  // docs/architecture.md §1: g1, g2, g4, g5 feed gas in; g3, g6, g7 vent.
  EXPECT_EQ(kSafeValveCodes, (hal::ValveCodes{0, 0, 4095, 0, 0, 4095, 4095}));
}

TEST(BoardTables, ValveCurrentCodesSpanTheDriverRange) {
  EXPECT_EQ(valve_code_for_current_ma(0.0f), 0);
  EXPECT_EQ(valve_code_for_current_ma(-5.0f), 0);
  EXPECT_EQ(valve_code_for_current_ma(kValveFullScaleCurrentMa), kValveFullScaleCode);
  EXPECT_EQ(valve_code_for_current_ma(1000.0f), kValveFullScaleCode);
  EXPECT_EQ(valve_code_for_current_ma(kValveFullScaleCurrentMa / 2.0f), 2048);
  EXPECT_EQ(kPwmPeriodRegister + 1u, 4095u) << "CCR = code gives duty code/4095; 4095 is 100 %";
}

TEST(BoardTables, CalibrationRoundTripIsExactForAllCodes) {
  const auto& calibration = kDefaultCalibration;
  for (int channel = 0; channel < static_cast<int>(layout::kPressureChannelCount); ++channel) {
    for (std::uint32_t code = 0; code <= kAdcFullScaleCode; ++code) {
      const float pa = calibration.gauge_pa(channel, static_cast<std::uint16_t>(code));
      ASSERT_EQ(calibration.counts(channel, pa), code) << "channel " << channel << " code " << code;
    }
  }
}

TEST(BoardTables, DefaultCalibrationSpansMinusTwentyToThreeHundredMmHg) {
  const auto& calibration = kDefaultCalibration;
  EXPECT_EQ(calibration.full_scale_counts, 4095);
  for (int channel = 0; channel < static_cast<int>(layout::kPressureChannelCount); ++channel) {
    EXPECT_NEAR(units::pa_to_mmhg(calibration.gauge_pa(channel, 0)), -20.0f, 1e-4f);
    EXPECT_NEAR(units::pa_to_mmhg(calibration.gauge_pa(channel, kAdcFullScaleCode)), 300.0f, 1e-3f);
    EXPECT_FALSE(calibration.bottom_rail_is_atmospheric(channel)) << "code 0 is below atmospheric: not a reading";
    EXPECT_EQ(calibration.counts(channel, units::mmhg_to_pa(-25.0f)), 0) << "below range clamps";
    EXPECT_EQ(calibration.counts(channel, units::mmhg_to_pa(400.0f)), kAdcFullScaleCode) << "above range clamps";
  }
}

TEST(BoardTables, ClockTreeGives216MHzAndTheBusLimits) {
  EXPECT_EQ(kClockTree.sysclk_hz(), 216'000'000u);
  EXPECT_EQ(kClockTree.pll48_hz(), 48'000'000u);
  EXPECT_EQ(kClockTree.pclk1_hz(), 54'000'000u);
  EXPECT_EQ(kClockTree.pclk2_hz(), 108'000'000u);
  EXPECT_EQ(kApb2PwmTimebase.prescaler, 1u);
  EXPECT_EQ(kApb1PwmTimebase.prescaler, 0u);
  EXPECT_EQ(kPwmFrequencyHz, 26'373u);
}

TEST(BoardTables, VcpBaudRateDividerIsWithinTolerance) {
  const std::uint32_t divider = stm32f7::Usart<stm32f7::base::usart1>::divider_for(kUsart1KernelHz, kVcpBaud);
  const double actual = static_cast<double>(kUsart1KernelHz) / divider;
  EXPECT_LT(std::abs(actual - kVcpBaud) / kVcpBaud, 0.01) << "UART tolerates about 2 % total";
}

}  // namespace
}  // namespace hmcl::boards::stm32f746g_disco
