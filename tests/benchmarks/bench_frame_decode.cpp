// The decoding of one control period's two frames (a SensorSample and its
// ValveCommand, as hmcl-replay reads them), whole and by part: COBS, CRC.
// Against the control step (bench_control_step.cpp) it says what share of a
// replayed period the decoding is (docs/performance.md, "Host: replay").
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "hmcl/telemetry/frames.hpp"

namespace {

using namespace hmcl;

// A period's two frames with values of a pv run (counts near 2 000, small
// conductances, a status word, step cycles).
std::vector<std::vector<std::uint8_t>> period_frames() {
  telemetry::SensorSample sample{};
  sample.counts = {2870, 1312, 1498, 1420, 1603, 1231, 1260};
  sample.channel_valid_mask = 0x7F;
  telemetry::ValveCommand valves{};
  valves.dac_codes = {812, 2411, 0, 96, 0, 0, 3};
  valves.conductance = {1.2e-8f, 1.9e-7f, 0.0f, 4.4e-9f, 0.0f, 0.0f, 2.1e-10f};
  valves.status = 0x0103;
  valves.step_cycles = 11036;
  std::vector<std::vector<std::uint8_t>> frames;
  std::array<std::uint8_t, telemetry::kMaxFrameSize> wire{};
  auto add = [&](const auto& m, std::uint32_t sequence) {
    const auto e = telemetry::encode(m, sequence, wire);
    frames.emplace_back(wire.begin(), wire.begin() + std::ptrdiff_t(e.size - 1));  // without the 0x00
  };
  add(sample, 40123);
  add(valves, 40124);
  return frames;
}

void BM_DecodePeriodFrames(benchmark::State& state) {
  const auto frames = period_frames();
  for (auto _ : state) {
    for (const auto& f : frames) {
      auto r = telemetry::decode(f);
      benchmark::DoNotOptimize(r);
    }
  }
}

void BM_CobsDecodePeriodFrames(benchmark::State& state) {
  const auto frames = period_frames();
  std::array<std::uint8_t, telemetry::kMaxUnstuffedFrameSize> out{};
  for (auto _ : state) {
    for (const auto& f : frames) {
      auto r = telemetry::cobs::decode(f, out);
      benchmark::DoNotOptimize(r);
      benchmark::DoNotOptimize(out);
    }
  }
}

void BM_Crc16PeriodFrames(benchmark::State& state) {
  const auto frames = period_frames();
  std::vector<std::vector<std::uint8_t>> unstuffed;
  for (const auto& f : frames) {
    std::array<std::uint8_t, telemetry::kMaxUnstuffedFrameSize> out{};
    const auto r = telemetry::cobs::decode(f, out);
    unstuffed.emplace_back(out.begin(), out.begin() + std::ptrdiff_t(r.size - telemetry::kCrcSize));
  }
  for (auto _ : state) {
    for (const auto& u : unstuffed) benchmark::DoNotOptimize(telemetry::crc16::compute(u));
  }
}

BENCHMARK(BM_DecodePeriodFrames);
BENCHMARK(BM_CobsDecodePeriodFrames);
BENCHMARK(BM_Crc16PeriodFrames);

}  // namespace
