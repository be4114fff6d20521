// Where the control step's instructions go on the Cortex-M7 (QEMU
// mps2-an500, -icount shift=7, SysTick as the instruction counter; see
// mps2/systick.hpp). Not a test: tools/firmware_benchmark.py runs it and
// writes its table into docs/performance.md.
//
// It runs control::step<float> with the board's default (pv) configuration
// on a still bench for a few hundred periods after start, and times, on a
// copy of the state taken before each step, the parts of the step that the
// core makes public: the EKF's predict (model evaluation, Jacobian,
// covariance propagation, process noise) and each of its seven scalar
// fusions, and the model evaluation alone (bench_pressures). The EKF's cost
// hardly depends on the data (fixed-size loops); the controller's branches
// do, which is why the budget itself is measured on whole pv and as runs in
// lockstep. Output: one line per part, "part: median worst", over UART 0,
// then exit 0 through semihosting.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "hmcl/boards/qemu_mps2_an500/board.hpp"
#include "hmcl/boards/qemu_mps2_an500/peripherals.hpp"
#include "hmcl/boards/stm32f746g_disco/default_config_blob.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/control/control_step.hpp"
#include "hmcl/mps2/polled_text.hpp"
#include "hmcl/mps2/semihosting.hpp"

namespace {

using namespace hmcl;
namespace board = boards::qemu_mps2_an500;
using Uart = board::Uart0;

using Text = mps2::PolledText<Uart>;

constexpr std::size_t kPeriods = 256;

struct Samples {
  std::array<std::uint32_t, kPeriods> values{};
  std::size_t count = 0;
  void add(std::uint32_t v) { values[count++] = v; }
  void print(const char* name) {
    std::sort(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(count));
    Text::put(name);
    Text::put(": ");
    Text::put_unsigned(values[count / 2]);
    Text::put(" ");
    Text::put_unsigned(values[count - 1]);
    Text::put("\n");
  }
};

config::Config g_config{};
control::ControlState<float> g_state{};
control::ControlState<float> g_copy{};
board::InstructionCounter g_counter;

Samples g_step, g_predict, g_fusions, g_pressures, g_model, g_rate_jacobian, g_rest;
std::array<Samples, layout::kPressureChannelCount> g_fuse;

}  // namespace

int main() {
  Uart::BAUDDIV::write(Uart::divider_for(mps2::kSystemClockHz, board::kLinkBaud));
  Uart::CTRL::write(mps2::uart_ctrl::tx_enable);
  board::InstructionCounter::start();
  if (!config::decode_for_board(boards::stm32f746g_disco::kDefaultConfigBlob, board::kConfigConstraints, g_config).ok()) {
    Text::put("default configuration does not decode\n");
    mps2::semihosting::exit(false);
  }
  control::reset(g_state, g_config);
  io::SensorSample sample{};
  sample.counts = {2184, 177, 259, 1092, 1133, 68, 123};  // the pv bench at rest, as in target_tests.cpp
  sample.valid_mask = layout::kAllChannelsMask;
  (void)control::step(g_state, g_config, sample);
  (void)control::apply_command(g_state, g_config, telemetry::CommandCode::start, 0.0f);

  for (std::size_t k = 0; k < kPeriods; ++k) {
    g_copy = g_state;
    std::uint32_t t0 = g_counter.now();
    (void)control::step(g_state, g_config, sample);
    std::uint32_t t1 = g_counter.now();
    const std::uint32_t whole = t1 - t0;
    g_step.add(whole);

    model::BenchPressures<float> absolute;
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
      absolute[ch] = g_config.sensors.gauge_pa(ch, sample.counts[static_cast<std::size_t>(ch)]) +
                     g_config.bench.atmospheric_pressure_pa;
    }
    t0 = g_counter.now();
    const auto pressures = model::bench_pressures(g_config.bench, g_copy.ekf.state());
    t1 = g_counter.now();
    g_pressures.add(t1 - t0);
    asm volatile("" : : "r"(&pressures) : "memory");

    // The model evaluation predict starts with, and its ∂f/∂x.
    t0 = g_counter.now();
    {
      const auto p = model::bench_pressures(g_config.bench, g_copy.ekf.state());
      const auto theta = model::ideal_valve_openings(p);
      const auto flows = model::bench_flows(g_config.bench, p, g_copy.applied, theta);
      const auto rate = model::bench_state_rate(flows);
      asm volatile("" : : "r"(&rate) : "memory");
      t1 = g_counter.now();
      g_model.add(t1 - t0);
      t0 = g_counter.now();
      const auto jac = model::sparse_state_jacobian(g_config.bench, g_copy.ekf.state(), g_copy.applied, theta);
      t1 = g_counter.now();
      asm volatile("" : : "r"(&jac) : "memory");
      g_rate_jacobian.add(t1 - t0);
    }
    t0 = g_counter.now();
    g_copy.ekf.predict(g_config.bench, g_copy.applied, g_config.control_period_s, g_config.ekf);
    t1 = g_counter.now();
    g_predict.add(t1 - t0);
    // The seven fusions as the step does them (one sample, linearised at the
    // prior), then each channel alone on a copy of the same prior.
    const auto prior = g_copy.ekf;
    std::array<estimation::FuseResult, layout::kPressureChannelCount> fused{};
    t0 = g_counter.now();
    (void)g_copy.ekf.fuse_sample(g_config.bench, absolute, g_copy.report.usable_mask, g_config.sensor_sigma_pa,
                                 g_config.ekf.innovation_gate_sigma, fused, g_config.ekf);
    t1 = g_counter.now();
    const std::uint32_t fusions = t1 - t0;
    asm volatile("" : : "r"(&fused) : "memory");
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
      auto alone = prior;
      t0 = g_counter.now();
      const auto result = alone.fuse(g_config.bench, ch, absolute[ch],
                                     g_config.sensor_sigma_pa[static_cast<std::size_t>(ch)],
                                     g_config.ekf.innovation_gate_sigma);
      t1 = g_counter.now();
      asm volatile("" : : "r"(&alone), "r"(&result) : "memory");
      g_fuse[static_cast<std::size_t>(ch)].add(t1 - t0);
    }
    g_fusions.add(fusions);
    g_rest.add(whole - std::min(whole, g_predict.values[k] + fusions));
  }
  Text::put("control step profile (instructions, median worst, ");
  Text::put_unsigned(kPeriods);
  Text::put(" periods)\n");
  g_step.print("step");
  g_predict.print("ekf_predict");
  g_pressures.print("bench_pressures");
  g_model.print("model_rates");
  g_rate_jacobian.print("state_jacobian");
  g_fusions.print("ekf_fuse_all");
  constexpr const char* kChannels[] = {"ekf_fuse_p1", "ekf_fuse_p_lv_gas", "ekf_fuse_p_lv", "ekf_fuse_p_ao_gas",
                                       "ekf_fuse_p_ao", "ekf_fuse_p_la_gas", "ekf_fuse_p_la"};
  for (std::size_t ch = 0; ch < g_fuse.size(); ++ch) g_fuse[ch].print(kChannels[ch]);
  g_rest.print("rest");
  mps2::semihosting::exit(true);
}
