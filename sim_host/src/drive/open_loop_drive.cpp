// The open-loop drive (make_open_loop_drive): g2/g3 on a schedule at the heart
// rate, P1 held by the paper's eq. 63, no volume feedback.
#include <algorithm>
#include <cmath>

#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/units.hpp"

namespace hmcl::sim {
namespace {

class OpenLoopDrive final : public Drive {
 public:
  OpenLoopDrive(const Scenario& s, const SensorModel& sensors)
      : scenario_(s), pa_per_count_(sensors.pa_per_count()), offset_pa_(sensors.offset_pa()) {}

  DriveStep step(long k, const AdcSample& sample) override {
    const double dt = scenario_.control_period_s;
    const double period = 60.0 / scenario_.heart_rate_bpm;
    const double t = double(k) * dt;
    const int beat = static_cast<int>(std::floor(t / period));
    const double phase = t - double(beat) * period;

    DriveStep out;
    out.beat_index = beat;
    const double g2 = phase < scenario_.open_loop.systole_fraction * period
                          ? scenario_.open_loop.g2_open_kg_per_pa_s : 0.0;
    const double g3 = g2 > 0.0 ? 0.0 : scenario_.open_loop.g3_open_kg_per_pa_s;
    out.conductances[model::kLvInletValve] = std::min(g2, scenario_.g_max[model::kLvInletValve]);
    out.conductances[model::kLvVentValve] = std::min(g3, scenario_.g_max[model::kLvVentValve]);
    out.conductances[model::kSupplyValve] = supply_conductance(sample, out.conductances[model::kLvInletValve]);
    return out;
  }

 private:
  double absolute_pa(const AdcSample& s, int channel) const {
    return scenario_.bench.atmospheric_pressure_pa + offset_pa_ + pa_per_count_ * s.counts[channel];
  }

  // Eq. 63 on the measured pressures: choose g1 so that, by the Euler model
  // of eq. 60, e_P1[k+1] = a_P1·e_P1[k]; saturated to [0, g1_max].
  double supply_conductance(const AdcSample& s, double g2) const {
    const auto& b = scenario_.bench;
    const double p1 = absolute_pa(s, model::kBalancePressure);
    const double p1_ref = b.atmospheric_pressure_pa + units::mmhg_to_pa(scenario_.p1_ref_mmhg);
    const double alpha1 = b.rt() / b.balance_tank_volume_m3;
    const double dt = scenario_.control_period_s;
    const double outflow = g2 * (p1 - absolute_pa(s, model::kLvGasPressure));
    const double wanted = p1_ref - scenario_.open_loop.a_p1 * (p1_ref - p1);
    const double drive = b.compressor_pressure_pa - p1;
    if (drive <= 0.0) return 0.0;
    const double g1 = (wanted - p1 + dt * alpha1 * outflow) / (dt * alpha1 * drive);
    return std::clamp(g1, 0.0, scenario_.g_max[model::kSupplyValve]);
  }

  const Scenario& scenario_;
  double pa_per_count_;
  double offset_pa_;
};

}  // namespace

std::unique_ptr<Drive> make_open_loop_drive(const Scenario& scenario, const SensorModel& sensors) {
  return std::make_unique<OpenLoopDrive>(scenario, sensors);
}

}  // namespace hmcl::sim
