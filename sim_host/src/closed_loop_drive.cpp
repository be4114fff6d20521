#include "hmcl/control/control_step.hpp"
#include "hmcl/sim/control_config.hpp"
#include "hmcl/sim/drive.hpp"

namespace hmcl::sim {
namespace {

template <typename T>
class ClosedLoopDrive final : public Drive {
 public:
  explicit ClosedLoopDrive(const Scenario& s) : config_(control_config<T>(s)) { control::reset(state_, config_); }

  DriveStep step(long k, const AdcSample& sample) override {
    io::SensorSample in;
    in.counts = sample.counts;
    in.valid_mask = sample.valid_mask;
    const auto out = control::step(state_, config_, in);
    if (k == 0) {
      // The EKF initialised on this first sample; the run starts now.
      control::apply_command(state_, config_, telemetry::CommandCode::start, 0.0f);
    }
    const auto& r = state_.report;
    DriveStep d;
    d.drives_valve_codes = true;
    d.dac_codes = out.dac_codes;
    for (int i = 0; i < model::kGasValveCount; ++i) d.conductances[i] = double(out.conductances[i]);
    const bool running = (out.status & telemetry::status_bits::kRunning) != 0;
    d.v_ref_m3 = running ? double(r.v_ref_m3) : kNotAvailable;
    d.v_lv_estimate_m3 = double(r.estimate[model::kLvLiquidVolume]);
    for (int i = 0; i < model::kPressureChannelCount; ++i) d.estimated_pressures_pa[i] = double(r.estimated_pressures_pa[i]);
    d.collective_capacitance_kg_per_pa = double(r.collective_capacitance_kg_per_pa);
    d.beat_index = r.beat_index;
    d.status = out.status;
    d.fault_code = out.fault_code;
    d.pressure_error_pa = double(r.fbl.pressure_error_pa);
    d.r_mitral_estimate_pa_s_per_m3 = double(r.mitral_resistance_estimate);
    d.r_ao_estimate_pa_s_per_m3 = double(r.aortic_resistance_estimate);
    d.r_sys_estimate_pa_s_per_m3 = double(r.systemic_resistance_estimate);
    d.model_disagreement = r.model_disagreement;
    d.supervisor = supervisor_channels(state_.supervisor, config_.safety.max_rejected_steps);
    return d;
  }

  telemetry::CommandResult command(telemetry::CommandCode code, float value) override {
    return control::apply_command(state_, config_, code, value).result;
  }

 private:
  control::ControlConfig<T> config_;
  control::ControlState<T> state_;
};

}  // namespace

std::unique_ptr<Drive> make_closed_loop_drive(const Scenario& scenario) {
  if (scenario.core_scalar == CoreScalar::float32) return std::make_unique<ClosedLoopDrive<float>>(scenario);
  return std::make_unique<ClosedLoopDrive<double>>(scenario);
}

}  // namespace hmcl::sim
