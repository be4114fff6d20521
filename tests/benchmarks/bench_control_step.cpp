// Time per control step on the host, float and double: the estimator
// (predict + seven fusions), the controller, and the whole step.
#include <benchmark/benchmark.h>

#include <vector>

#include "hmcl/control/control_step.hpp"
#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/control_config.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace {

using namespace hmcl;

sim::Scenario pv() {
  sim::ScenarioRequest request;
  request.name = "pv";
  return sim::load_scenario(request);
}

// Ten beats of real samples, recorded once from a closed-loop run.
const std::vector<io::SensorSample>& recorded_samples() {
  static const std::vector<io::SensorSample> samples = [] {
    struct Recorder final : sim::Drive {
      explicit Recorder(const sim::Scenario& s) : inner(sim::make_closed_loop_drive(s)) {}
      sim::DriveStep step(long k, const sim::AdcSample& a) override {
        samples.push_back({a.counts, a.valid_mask});
        return inner->step(k, a);
      }
      std::unique_ptr<sim::Drive> inner;
      std::vector<io::SensorSample> samples;
    };
    auto s = pv();
    s.duration_s = 10.0;
    s.summary_beats = 1;
    Recorder r(s);
    sim::run_scenario(s, {}, r);
    return r.samples;
  }();
  return samples;
}

// The pv configuration and a controller state `warm_up` steps into the
// recorded run (started on the first sample).
template <typename T>
struct Running {
  control::ControlConfig<T> config = sim::control_config<T>(pv());
  control::ControlState<T> state;
  explicit Running(std::size_t warm_up) {
    control::reset(state, config);
    const auto& samples = recorded_samples();
    control::step(state, config, samples[0]);
    control::apply_command(state, config, telemetry::CommandCode::start, 0.0f);
    for (std::size_t k = 1; k < warm_up; ++k) control::step(state, config, samples[k]);
  }
};

template <typename T>
void BM_ControlStep(benchmark::State& state) {
  Running<T> r(1);
  const auto& samples = recorded_samples();
  std::size_t k = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(control::step(r.state, r.config, samples[k]));
    if (++k == samples.size()) k = 1;
  }
  state.SetItemsProcessed(state.iterations());
}

template <typename T>
void BM_EkfPredictAndFuse(benchmark::State& state) {
  Running<T> r(3000);  // a realistic estimate
  const auto& c = r.config;
  const auto start = r.state.ekf;
  auto ekf = start;
  model::BenchPressures<T> z;
  for (int ch = 0; ch < 7; ++ch) {
    z[ch] = c.sensors.gauge_pa(ch, recorded_samples()[3000].counts[ch]) + c.bench.atmospheric_pressure_pa;
  }
  long n = 0;
  for (auto _ : state) {
    ekf.predict(c.bench, r.state.applied, c.control_period_s, c.ekf);
    for (int ch = 0; ch < 7; ++ch) {
      benchmark::DoNotOptimize(ekf.fuse(c.bench, ch, z[ch], c.sensor_sigma_pa[ch], c.ekf.innovation_gate_sigma));
    }
    if (++n % 1000 == 0) ekf = start;  // stay near the recorded operating point
  }
  state.SetItemsProcessed(state.iterations());
}

template <typename T>
void BM_FblController(benchmark::State& state) {
  Running<T> r(3000);
  const auto& c = r.config;
  const auto x = r.state.ekf.state();
  auto memory = r.state.fbl;
  const auto g_max = c.max_conductances();
  for (auto _ : state) {
    benchmark::DoNotOptimize(control::fbl_command(c.bench, c.fbl, g_max, c.control_period_s, x,
                                                  c.cushion_conductances, r.state.reference.volume(1),
                                                  r.state.reference.volume(2), control::through_heart_valve<T>(true),
                                                  r.state.p1_ref_pa, memory));
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BM_ControlStep<float>);
BENCHMARK(BM_ControlStep<double>);
BENCHMARK(BM_EkfPredictAndFuse<float>);
BENCHMARK(BM_EkfPredictAndFuse<double>);
BENCHMARK(BM_FblController<float>);
BENCHMARK(BM_FblController<double>);

}  // namespace
