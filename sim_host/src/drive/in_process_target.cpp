// `--target host --log` (make_logged_host_drive, make_in_process_target):
// the firmware's Application on the HAL fakes as the far end of a ByteLink,
// in this process, with the host core as its controller, so that the log
// holds the frames the application sends.
#include "hmcl/sim/drive/lockstep_drive.hpp"

#include <algorithm>
#include <array>
#include <vector>

#include "firmware/application.hpp"
#include "firmware/core_controller.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/hal/host/fake_control_tick.hpp"
#include "hmcl/hal/host/fake_cycle_counter.hpp"
#include "hmcl/hal/host/fake_pressure_adc.hpp"
#include "hmcl/hal/host/fake_serial_link.hpp"
#include "hmcl/hal/host/fake_valve_driver.hpp"
#include "hmcl/hal/host/fake_watchdog.hpp"
#include "hmcl/sim/scenario/control_config.hpp"

namespace hmcl::sim {
namespace {

using std::chrono::milliseconds;
namespace sb = telemetry::status_bits;

// The double core as the in-process target's controller. A config blob holds
// a float configuration, which cannot configure the double core; so it takes
// the one blob that stands for its own configuration (the float
// configuration of the same scenario, what hmcl-export-config gives), byte
// for byte, and keeps its own numbers. Any other blob is refused as not for
// this board.
struct DoubleCoreOfTheScenario : firmware::CoreController<double> {
  struct Config : control::ControlConfig<double> {
    std::vector<std::uint8_t> blob;                  // configuration_blob() of the scenario
    io::SensorCalibration<float> blob_sensors{};     // the blob's, for the gauge pressures in Telemetry
  };

  static config::DecodeResult decode_config(std::span<const std::uint8_t> blob, const config::BoardConstraints& board,
                                            const Config& active, Config& decoded) {
    config::Config as_float{};
    config::DecodeResult result = config::decode_for_board(blob, board, as_float);
    if (!result.ok()) return result;
    if (!std::ranges::equal(blob, active.blob)) {
      result.error = {config::BlobError::board_mismatch, config::Field::none, 0};
      return result;
    }
    decoded = active;
    return result;
  }
  static io::SensorCalibration<float> sensor_calibration(const Config& active) { return active.blob_sensors; }
};
static_assert(firmware::AcceptsConfigBlob<DoubleCoreOfTheScenario>);

// The emulated board's deadline (boards/qemu-mps2-an500, kStepDeadlineInstructions:
// the reference board's 1 ms in its 216 MHz cycles); in process a step costs
// only its test load, so the load alone decides whether it is late.
constexpr std::uint32_t kInProcessStepDeadlineCycles = 216'000;

// The board a host simulation is: the scenario's own tick, ADC and valve drive.
config::BoardConstraints host_board(const control::ControlConfig<float>& c) {
  return {c.control_period_s, c.sensors.full_scale_counts, c.valves[0].full_scale_code,
          c.valves[0].full_scale_current_ma};
}

// What the core drives in its safe state (control::step: inlets shut, vents
// fully open), so that the application's safe state is the core's.
template <typename T>
hal::ValveCodes core_safe_codes(const control::ControlConfig<T>& c) {
  hal::ValveCodes codes{};
  for (int v = 0; v < layout::kGasValveCount; ++v) {
    if (safety::is_vent(v)) codes[static_cast<std::size_t>(v)] = c.valves[v].full_scale_code;
  }
  return codes;
}

// The firmware's Application in lockstep on the host fakes, as the far end of
// a ByteLink: what is written to it is received by the application; a read
// runs the application once and returns what it sent. It never waits.
template <firmware::Controller Ctl>
class InProcessApplication final : public ByteLink {
 public:
  using App = firmware::Application<hal::host::FakePressureAdc, hal::host::FakeValveDriver,
                                    hal::host::FakeControlTick, hal::host::FakeSerialLink, hal::host::FakeWatchdog,
                                    hal::host::FakeCycleCounter, Ctl>;

  InProcessApplication(const typename Ctl::Config& controller_config, const firmware::ApplicationConfig& config,
                       const hal::ValveCodes& safe_codes)
      : valves_(safe_codes),
        app_({adc_, valves_, tick_, link_, watchdog_, cycles_}, controller_config, with_step_load(config, cycles_)) {
    link_.collect_as_stream();
    app_.begin();
  }

  void write(std::span<const std::uint8_t> bytes) override { link_.inject(bytes); }

  std::size_t read(std::span<std::uint8_t> buffer, milliseconds) override {
    if (unread_.empty()) {
      (void)app_.poll();
      const auto& sent = link_.sent_stream();
      unread_.insert(unread_.end(), sent.begin(), sent.end());
      link_.clear_sent();
    }
    const std::size_t n = std::min(buffer.size(), unread_.size());
    std::copy_n(unread_.begin(), n, buffer.begin());
    unread_.erase(unread_.begin(), unread_.begin() + static_cast<std::ptrdiff_t>(n));
    return n;
  }

  std::string describe() const override { return "in-process Application"; }
  const App& app() const { return app_; }

 private:
  // The test hook (test_step_load): the load is the step's whole count, the
  // fake counter's reads cost nothing.
  static firmware::ApplicationConfig with_step_load(firmware::ApplicationConfig config,
                                                    hal::host::FakeCycleCounter& cycles) {
    config.step_load = {[](void* counter, std::uint32_t instructions) {
                          auto& fake = *static_cast<hal::host::FakeCycleCounter*>(counter);
                          fake.set(fake.now() + instructions);
                        },
                        &cycles};
    return config;
  }

  hal::host::FakePressureAdc adc_;  // unused in lockstep: the samples come as frames
  hal::host::FakeValveDriver valves_;
  hal::host::FakeControlTick tick_;
  hal::host::FakeSerialLink link_;
  hal::host::FakeWatchdog watchdog_;
  hal::host::FakeCycleCounter cycles_;  // 0 per read: step_cycles 0, as a host has no target's count
  App app_;
  std::vector<std::uint8_t> unread_;
};

// `--target host --log`: the lockstep drive against the firmware's
// Application in process, with the host core, so the log holds the frames
// the application sends. The CSV and summary describe the application's own
// controller, as the closed-loop drive describes its core.
template <firmware::Controller Ctl>
class LoggedHostDrive final : public Drive {
 public:
  LoggedHostDrive(const Scenario& scenario, std::unique_ptr<InProcessApplication<Ctl>> target, LinkLogWriter& log)
      : target_(*target),
        lockstep_(scenario, std::move(target), &log, {}, [this](DriveStep& d) { describe_controller(d); }) {}

  DriveStep step(long k, const AdcSample& sample) override { return lockstep_.step(k, sample); }
  telemetry::CommandResult command(telemetry::CommandCode code, float value) override {
    return lockstep_.command(code, value);
  }
  bool inject_link_garbage(std::size_t bytes) override { return lockstep_.inject_link_garbage(bytes); }

 private:
  void describe_controller(DriveStep& d) const {
    // The CSV's status is the core's, as in a run without --log.
    d.status &= ~unsigned{sb::kLockstep};
    describe_core_step(d, target_.app().controller_state(), target_.app().controller_config());
  }

  const InProcessApplication<Ctl>& target_;
  LockstepDrive lockstep_;
};

firmware::ApplicationConfig host_application_config(const control::ControlConfig<float>& blob_config,
                                                    std::uint16_t crc) {
  firmware::ApplicationConfig c;
  c.control_period_s = blob_config.control_period_s;
  c.telemetry_divider = 0;  // a lockstep stream is request and reply only (docs/formats.md, "Lockstep")
  c.calibration = blob_config.sensors;
  c.board_id = telemetry::BoardId::host_simulation;
  c.firmware_version = telemetry::make_firmware_version(HMCL_VERSION_MAJOR, HMCL_VERSION_MINOR, HMCL_VERSION_PATCH);
  c.config_crc = crc;
  c.board_constraints = host_board(blob_config);
  c.lockstep = true;
  c.step_deadline_cycles = kInProcessStepDeadlineCycles;
  return c;
}

// Calls `use` with the in-process target of the scenario's core, on its
// configuration and CRC (which the upload then confirms).
template <typename Use>
auto with_in_process_target(const Scenario& scenario, const Use& use) {
  std::uint16_t crc = 0;
  auto blob = configuration_blob(scenario, &crc);
  const control::ControlConfig<float> blob_config = control_config<float>(scenario);
  const firmware::ApplicationConfig app_config = host_application_config(blob_config, crc);
  if (scenario.core_scalar == CoreScalar::float32) {
    return use(std::make_unique<InProcessApplication<firmware::CoreController<float>>>(
        blob_config, app_config, core_safe_codes(blob_config)));
  }
  const DoubleCoreOfTheScenario::Config config{control_config<double>(scenario), std::move(blob), blob_config.sensors};
  return use(std::make_unique<InProcessApplication<DoubleCoreOfTheScenario>>(config, app_config,
                                                                            core_safe_codes(config)));
}

template <firmware::Controller Ctl>
std::unique_ptr<Drive> logged_host_drive(const Scenario& scenario, std::unique_ptr<InProcessApplication<Ctl>> target,
                                         LinkLogWriter& log) {
  return std::make_unique<LoggedHostDrive<Ctl>>(scenario, std::move(target), log);
}

}  // namespace

std::unique_ptr<ByteLink> make_in_process_target(const Scenario& scenario) {
  return with_in_process_target(scenario, [](auto target) -> std::unique_ptr<ByteLink> { return target; });
}

std::unique_ptr<Drive> make_logged_host_drive(const Scenario& scenario, LinkLogWriter& log) {
  return with_in_process_target(
      scenario, [&](auto target) { return logged_host_drive(scenario, std::move(target), log); });
}

}  // namespace hmcl::sim
