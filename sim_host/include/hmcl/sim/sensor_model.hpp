// The seven pressure sensors as the ADC sees them: gauge pressure plus a
// per-channel bias and seeded Gaussian noise, quantised by an N-bit ADC over
// the sensor's range and clipped at its ends. A disabled channel reads 0 and
// is flagged invalid.
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "hmcl/model/bench_state.hpp"
#include "hmcl/sim/scenario.hpp"

namespace hmcl::sim {

struct AdcSample {
  std::array<std::uint16_t, layout::kPressureChannelCount> counts{};
  std::uint8_t valid_mask = 0;  // bit i: channel i present
};

class SensorModel {
 public:
  SensorModel(const SensorSettings& settings, double atmospheric_pressure_pa, std::uint64_t seed);

  AdcSample sample(const model::BenchPressures<double>& absolute_pa);
  // A transducer's offset changes (a scenario event: a sensor that fails).
  void set_bias_mmhg(int channel, double bias_mmhg) { settings_.bias_mmhg[static_cast<std::size_t>(channel)] = bias_mmhg; }

  // The counts → gauge-Pa line of an ideal sensor over this range (what a
  // calibrated board reports); exact inverse of the quantiser's midpoints.
  double pa_per_count() const { return pa_per_count_; }
  double offset_pa() const { return offset_pa_; }
  int full_scale_counts() const { return full_scale_; }

 private:
  SensorSettings settings_;
  double atmospheric_pa_;
  double pa_per_count_;
  double offset_pa_;
  int full_scale_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};
};

}  // namespace hmcl::sim
