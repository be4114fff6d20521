// A source of complete pressure scans. Whoever implements it guarantees that
// a sample handed out is one scan (never half of one and half of the next).
#pragma once

#include <concepts>
#include <cstdint>

#include "hmcl/hal/bench_channels.hpp"
#include "hmcl/io/sensor_sample.hpp"

namespace hmcl::hal {

// One scan as the core takes it (io::SensorSample: counts and valid mask),
// numbered by its driver.
struct PressureSample : io::SensorSample {
  std::uint32_t sequence = 0;  // increments once per completed scan
};

// latest(out): copies the most recent complete scan into `out`; returns true
// when it is newer than the one returned by the previous call.
template <typename T>
concept PressureAdc = requires(T& adc, PressureSample& out) {
  { adc.latest(out) } -> std::same_as<bool>;
};

}  // namespace hmcl::hal
