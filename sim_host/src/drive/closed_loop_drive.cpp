// The closed-loop drive (make_closed_loop_drive): the core's control step on
// the host, in the scenario's scalar type, one step per period.
#include "hmcl/control/control_step.hpp"
#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/sim/scenario/control_config.hpp"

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
    control::take_calibration(state_, config_);
    if (k == 0) {
      // The EKF initialised on this first sample; the run starts now.
      control::apply_command(state_, config_, telemetry::CommandCode::start, 0.0f);
    }
    DriveStep d;
    d.drives_valve_codes = true;
    d.dac_codes = out.dac_codes;
    for (int i = 0; i < layout::kGasValveCount; ++i) d.conductances[i] = double(out.conductances[i]);
    d.status = out.status;
    d.fault_code = out.fault_code;
    describe_core_step(d, state_, config_);
    return d;
  }

  telemetry::CommandResult command(telemetry::CommandCode code, float value) override {
    return control::apply_command(state_, config_, code, value).result;
  }

  std::optional<calibration::CalibrationReport<double>> calibration_report() const override {
    if (state_.calibration.report().phase == calibration::Phase::idle) return std::nullopt;
    return report_in_double(state_.calibration.report());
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
