// The sensor chain of a real board on the simulated bench (sensor_chain.hpp,
// docs/model.md "The sensor chain of a real board"): each part measured on
// the sensor model directly, the chain off reading exactly as the model of
// before, and the lab-day preset that turns it all on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "hmcl/sim/plant/sensor_chain.hpp"
#include "hmcl/sim/plant/sensor_model.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/units.hpp"

namespace {

using namespace hmcl;
using sim::SensorChain;
using sim::SensorChainSettings;

constexpr double kAtmosphericPa = 101325.0;
constexpr int kChannels = 7;

sim::SensorSettings ideal_sensors() {
  sim::SensorSettings s;
  s.enabled.fill(true);
  s.adc_bits = 12;
  s.range_min_mmhg = -20.0;
  s.range_max_mmhg = 300.0;
  return s;
}

model::BenchPressures<double> gauge_mmhg(double mmhg) {
  model::BenchPressures<double> p;
  p.setConstant(kAtmosphericPa + units::mmhg_to_pa(mmhg));
  return p;
}

TEST(SensorChain, RandomWalkVarianceGrowsLinearlyWithTime) {
  SensorChainSettings settings;
  settings.zero_walk_mmhg_per_sqrt_h = 1.0;
  constexpr int kSeeds = 2000;
  constexpr double kStepS = 10.0;
  double sum_sq_quarter = 0.0, sum_sq_hour = 0.0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    SensorChain chain(settings, 4095, std::uint64_t(seed));
    for (double t = kStepS; t <= 3600.0; t += kStepS) {
      chain.advance(t);
      if (t == 900.0) {
        for (int ch = 0; ch < kChannels; ++ch) sum_sq_quarter += std::pow(chain.zero_shift_mmhg(ch, t), 2);
      }
    }
    for (int ch = 0; ch < kChannels; ++ch) sum_sq_hour += std::pow(chain.zero_shift_mmhg(ch, 3600.0), 2);
  }
  // σ² = 1 mmHg² per hour: 0.25 after 15 min, 1 after an hour. The
  // estimate's relative σ is √(2/n) = 1.2 % over n = 14000 walks: ±5 % is 4σ.
  const double n = kSeeds * kChannels;
  EXPECT_NEAR(sum_sq_quarter / n, 0.25, 0.05 * 0.25);
  EXPECT_NEAR(sum_sq_hour / n, 1.0, 0.05 * 1.0);
}

TEST(SensorChain, LiquidWarmsToItsEndTemperatureAndMovesZeroAndSpan) {
  SensorChainSettings settings;
  settings.liquid_start_degc = 22.0;
  settings.liquid_end_degc = 27.0;
  settings.liquid_warming_time_constant_s = 1200.0;
  settings.zero_tempco_mmhg_per_degc[2] = 0.3;
  settings.span_tempco_percent_per_degc[2] = -0.1;
  const SensorChain chain(settings, 4095, 1);
  EXPECT_DOUBLE_EQ(chain.liquid_temperature_degc(0.0), 22.0);
  EXPECT_NEAR(chain.liquid_temperature_degc(1200.0), 27.0 - 5.0 / std::numbers::e, 1e-12);  // 25.16 °C
  EXPECT_NEAR(chain.liquid_temperature_degc(6 * 3600.0), 27.0, 1e-6);
  EXPECT_NEAR(chain.zero_shift_mmhg(2, 6 * 3600.0), 0.3 * 5.0, 1e-6);  // 1.5 mmHg once warm
  EXPECT_NEAR(chain.span_factor(2, 6 * 3600.0), 1.0 - 0.005, 1e-9);    // −0.5 % once warm
  EXPECT_DOUBLE_EQ(chain.zero_shift_mmhg(0, 6 * 3600.0), 0.0);         // other channels: no coefficient
  EXPECT_DOUBLE_EQ(chain.span_factor(0, 6 * 3600.0), 1.0);

  // Through the sensor model: 100 mmHg read once warm is 100 · 0.995 + 1.5.
  sim::SensorSettings sensors = ideal_sensors();
  sensors.chain = settings;
  sim::SensorModel model(sensors, kAtmosphericPa, 1);
  const double pa = model.reading_pa(2, units::mmhg_to_pa(100.0), 6 * 3600.0);
  EXPECT_NEAR(units::pa_to_mmhg(pa), 100.0 * 0.995 + 1.5, 1e-5);
}

// Mean (counts − ideal counts) of the sensor model over inputs `from`..`to` mmHg.
double mean_adc_error_counts(sim::SensorModel& model, int channel, double from_mmhg, double to_mmhg) {
  double sum = 0.0;
  int n = 0;
  for (double mmhg = from_mmhg; mmhg <= to_mmhg; mmhg += 0.0013) {
    const double ideal = (units::mmhg_to_pa(mmhg) - model.offset_pa()) / model.pa_per_count();
    sum += model.sample(gauge_mmhg(mmhg), 0.0).counts[std::size_t(channel)] - ideal;
    ++n;
  }
  return sum / n;
}

TEST(SensorChain, AdcBowPeaksAtMidScaleAndOffsetShiftsEveryCode) {
  sim::SensorSettings sensors = ideal_sensors();
  sensors.chain.adc_inl_bow_lsb = 2.0;
  sim::SensorModel bowed(sensors, kAtmosphericPa, 7);
  const SensorChain chain(sensors.chain, bowed.full_scale_counts(), 7);
  for (int ch = 0; ch < kChannels; ++ch) {
    // Mid-scale is 140 mmHg on −20..300: the bow's ±2 LSB there, none at the ends.
    EXPECT_NEAR(std::abs(mean_adc_error_counts(bowed, ch, 139.0, 141.0)), 2.0, 0.02) << ch;
    EXPECT_NEAR(std::abs(chain.adc_error_counts(ch, 4095.0 / 2)), 2.0, 1e-12) << ch;
    EXPECT_NEAR(chain.adc_error_counts(ch, 0.0), 0.0, 1e-12) << ch;
    EXPECT_NEAR(chain.adc_error_counts(ch, 4095.0), 0.0, 1e-12) << ch;
  }
  sensors.chain.adc_inl_bow_lsb = 0.0;
  sensors.chain.adc_offset_lsb = {1.5, -1.5, 0.0, 0.0, 0.0, 0.0, 0.0};
  sim::SensorModel offset(sensors, kAtmosphericPa, 7);
  EXPECT_NEAR(mean_adc_error_counts(offset, 0, 50.0, 60.0), 1.5, 0.01);
  EXPECT_NEAR(mean_adc_error_counts(offset, 1, 50.0, 60.0), -1.5, 0.01);
  EXPECT_NEAR(mean_adc_error_counts(offset, 2, 50.0, 60.0), 0.0, 0.01);
}

TEST(SensorChain, AdcCodeWidthsVaryByTheDnl) {
  sim::SensorSettings sensors = ideal_sensors();
  sensors.chain.adc_dnl_lsb = 0.8;
  sim::SensorModel model(sensors, kAtmosphericPa, 3);
  // A fine ramp over 1000 codes: each code's width from its first and last input.
  const double step_counts = 0.001;
  std::vector<int> hits(4096, 0);
  for (double counts = 1000.0; counts < 2000.0; counts += step_counts) {
    const double mmhg = units::pa_to_mmhg(model.offset_pa() + counts * model.pa_per_count());
    ++hits[model.sample(gauge_mmhg(mmhg), 0.0).counts[4]];
  }
  double widest_error = 0.0;
  for (int code = 1010; code < 1990; ++code) {
    widest_error = std::max(widest_error, std::abs(hits[std::size_t(code)] * step_counts - 1.0));
  }
  // Widths are 1 + s_k − s_(k−1), the shifts uniform in ±0.4: at most 0.8 LSB
  // off, and over 980 codes some come within 0.1 of it.
  EXPECT_LE(widest_error, 0.8 + 2 * step_counts);
  EXPECT_GE(widest_error, 0.7);
}

TEST(SensorChain, MainsPickUpHasItsAmplitudeFrequencyAndPhase) {
  sim::SensorSettings sensors = ideal_sensors();
  sensors.chain.mains_mmhg = 2.0;
  sensors.chain.mains_hz = 50.0;
  sensors.chain.mains_phase_deg = {0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0};
  sim::SensorModel model(sensors, kAtmosphericPa, 1);
  constexpr int kSamples = 1000;  // 1 s at 1 kHz: bins of 1 Hz
  std::vector<std::array<double, kChannels>> mmhg(kSamples);
  for (int k = 0; k < kSamples; ++k) {
    const auto sample = model.sample(gauge_mmhg(100.0), k * 1e-3);
    for (int ch = 0; ch < kChannels; ++ch) {
      mmhg[std::size_t(k)][std::size_t(ch)] = units::pa_to_mmhg(model.offset_pa() + sample.counts[std::size_t(ch)] * model.pa_per_count());
    }
  }
  for (int ch = 0; ch < kChannels; ++ch) {
    auto bin = [&](int hz) {
      std::complex<double> sum = 0.0;
      for (int k = 0; k < kSamples; ++k) sum += mmhg[std::size_t(k)][std::size_t(ch)] * std::polar(1.0, -2.0 * std::numbers::pi * hz * k / kSamples);
      return 2.0 * sum / double(kSamples);
    };
    int peak_hz = 1;
    for (int hz = 1; hz < kSamples / 2; ++hz) {
      if (std::abs(bin(hz)) > std::abs(bin(peak_hz))) peak_hz = hz;
    }
    EXPECT_EQ(peak_hz, 50) << ch;
    const std::complex<double> b = bin(50);
    EXPECT_NEAR(std::abs(b), 2.0, 0.02) << ch;
    // A sine of phase φ is the DFT bin A·e^(i(φ − 90°)).
    const double phase_rad = sensors.chain.mains_phase_deg[std::size_t(ch)] * std::numbers::pi / 180.0;
    EXPECT_NEAR(std::abs(b - std::polar(2.0, phase_rad - std::numbers::pi / 2)), 0.0, 0.03) << ch;
  }
}

TEST(SensorChain, SpikesComeAtTheirRateOneSampleEach) {
  SensorChainSettings settings;
  settings.spikes_per_hour = 3600.0;  // one a second per channel
  settings.spike_mmhg = 20.0;
  SensorChain chain(settings, 4095, 11);
  int spikes = 0, adjacent = 0;
  std::array<bool, kChannels> last{};
  for (int k = 1; k <= 1'000'000; ++k) {  // 1000 s at 1 kHz
    const double t = k * 1e-3;
    chain.advance(t);
    for (int ch = 0; ch < kChannels; ++ch) {
      const double v = chain.pickup_mmhg(ch, t);
      const bool spike = v != 0.0;
      if (spike) {
        EXPECT_EQ(std::abs(v), 20.0);
        ++spikes;
        if (last[std::size_t(ch)]) ++adjacent;
      }
      last[std::size_t(ch)] = spike;
    }
  }
  // 7000 expected (Poisson: σ = 84); ±4σ. Two in a row: 7000 · 1e-3 = 7 expected.
  EXPECT_NEAR(spikes, 7000, 335);
  EXPECT_LE(adjacent, 25);
}

TEST(SensorChain, OffReadsExactlyAsTheModelBefore) {
  // The model before the chain: (1 + s)·P + offset + drift·t + noise, the
  // noise one draw per channel per sample from mt19937_64(seed).
  sim::SensorSettings sensors = ideal_sensors();
  sensors.noise_mmhg = 0.5;
  sensors.bias_mmhg = {1.0, -2.0, 0.5, 0.0, 3.0, -1.0, 0.25};
  sensors.span_error_percent = {1.0, 0.0, -1.0, 0.5, 0.0, 2.0, -0.5};
  sensors.drift_mmhg_per_min = {0.1, 0.0, -0.2, 0.0, 0.0, 0.3, 0.0};
  sim::SensorModel model(sensors, kAtmosphericPa, 42);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> unit(0.0, 1.0);
  int differing = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * 1e-3;
    const double mmhg = 80.0 + 40.0 * std::sin(2 * std::numbers::pi * t);
    const auto pressures = gauge_mmhg(mmhg);
    const auto sample = model.sample(pressures, t);
    for (std::size_t ch = 0; ch < kChannels; ++ch) {
      const double noise_pa = units::mmhg_to_pa(0.5) * unit(rng);
      const double gauge_pa = pressures[Eigen::Index(ch)] - kAtmosphericPa;
      const double read_pa = (1.0 + sensors.span_error_percent[ch] / 100.0) * gauge_pa +
                             units::mmhg_to_pa(sensors.bias_mmhg[ch] + sensors.drift_mmhg_per_min[ch] * t / 60.0) + noise_pa;
      const double counts = std::clamp(std::nearbyint((read_pa - model.offset_pa()) / model.pa_per_count()), 0.0, 4095.0);
      if (sample.counts[ch] != std::uint16_t(counts)) ++differing;
    }
  }
  EXPECT_EQ(differing, 0);
}

TEST(SensorChain, LabDayPresetTurnsTheChainOnAndRuns) {
  sim::ScenarioRequest request;
  request.name = "lab-day";
  request.duration_s = 10.0;  // the summary's 5 beats are beats 5–9
  const sim::Scenario s = sim::load_scenario(request);
  EXPECT_TRUE(s.calibration.run);
  EXPECT_DOUBLE_EQ(s.sensors.chain.zero_walk_mmhg_per_sqrt_h, 0.7);
  EXPECT_DOUBLE_EQ(s.sensors.chain.liquid_end_degc, 27.0);
  EXPECT_DOUBLE_EQ(s.sensors.chain.adc_inl_bow_lsb, 1.5);
  EXPECT_DOUBLE_EQ(s.sensors.chain.adc_dnl_lsb, 1.0);
  EXPECT_DOUBLE_EQ(s.sensors.chain.mains_mmhg, 0.2);
  EXPECT_DOUBLE_EQ(s.sensors.chain.spikes_per_hour, 6.0);
  const sim::RunSummary summary = sim::run_scenario(s, {std::nullopt, true});
  EXPECT_DOUBLE_EQ(summary.sim_time_s, 10.0);
  EXPECT_TRUE(std::isfinite(summary.v_lv_tracking_rmse_ml));
}

}  // namespace
