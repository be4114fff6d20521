// Issue #4, item 6: the firmware's Application, exactly as main.cpp wires it
// (CoreController<float>, configuration from the board's default blob, the
// start command as a frame over the serial link), on the hal/host fakes,
// closing the loop around the SUNDIALS plant through the pv scenario; and
// the same scenario run by hmcl-sim's own drive (the float core directly).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "../sim/csv_table.hpp"
#include "../sim/table_two.hpp"
#include "config_test_support.hpp"
#include "firmware/boot_configuration.hpp"
#include "firmware/core_controller.hpp"
#include "firmware_test_support.hpp"
#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/boards/stm32f746g_disco/default_config_blob.hpp"
#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/sim/run/run.hpp"

namespace hmcl::firmware::testing {
namespace {

namespace board = boards::stm32f746g_disco;
namespace fs = std::filesystem;
namespace status = telemetry::status_bits;

// A sim::Drive that is the firmware: each period the plant's ADC sample goes
// into the fake ADC, the tick fires, the application runs one iteration, and
// the codes the fake valve outputs received go back to the plant's actuators.
class FirmwareApplicationDrive final : public sim::Drive {
 public:
  using App = Fakes<CoreController<float>>::App;

  FirmwareApplicationDrive() : app_(fakes_.hardware(), control::ControlConfig<float>{}, application_config()) {
    // As a lab's board: the configuration saved to a slot (the built-in
    // default alone is not driven).
    boot_ = load_boot_configuration(app_, slot_, {}, board::kDefaultConfigBlob, board::kConfigConstraints);
    app_.begin();
  }

  sim::DriveStep step(long k, const sim::AdcSample& sample) override {
    if (k == 0) fakes_.link.inject(command_frame(telemetry::CommandCode::start));  // as a lab PC would
    fakes_.adc.publish(sample.counts, sample.valid_mask);
    fakes_.tick.fire();
    if (!app_.poll()) ++iterations_missed_;

    const auto sent = decode_all(fakes_.link.sent_frames());
    fakes_.link.clear_sent();
    for (const auto& ack : messages_of<telemetry::CommandAck>(sent)) start_acks_.push_back(ack);
    const auto frames = messages_of<telemetry::ValveCommand>(sent);
    if (frames.size() != 1) ++periods_without_one_valve_frame_;

    const auto& report = app_.controller_state().report;
    sim::DriveStep d;
    d.drives_valve_codes = true;
    d.dac_codes = fakes_.valves.applied();
    d.status = frames.empty() ? 0u : frames.back().status;
    d.fault_code = frames.empty() ? 0u : frames.back().fault_code;
    const bool running = (d.status & status::kRunning) != 0;
    d.v_ref_m3 = running ? double(report.v_ref_m3) : sim::kNotAvailable;
    d.v_lv_estimate_m3 = double(report.estimate[model::kLvLiquidVolume]);
    for (int i = 0; i < layout::kPressureChannelCount; ++i) {
      d.estimated_pressures_pa[i] = double(report.estimated_pressures_pa[i]);
    }
    d.collective_capacitance_kg_per_pa = double(report.collective_capacitance_kg_per_pa);
    d.beat_index = report.beat_index;
    d.pressure_error_pa = double(report.fbl.pressure_error_pa);
    return d;
  }

  const App& app() const { return app_; }
  const config::ConfigSelection& boot() const { return boot_; }
  const Fakes<CoreController<float>>& fakes() const { return fakes_; }
  int iterations_missed() const { return iterations_missed_; }
  int periods_without_one_valve_frame() const { return periods_without_one_valve_frame_; }
  const std::vector<telemetry::CommandAck>& acks() const { return start_acks_; }

 private:
  static ApplicationConfig application_config() {
    ApplicationConfig c = rig_config(board::kTelemetryDivider);
    c.board_constraints = board::kConfigConstraints;
    return c;
  }

  Fakes<CoreController<float>> fakes_;
  Blob slot_ = saved_slot(board::kDefaultConfigBlob);
  App app_;
  config::ConfigSelection boot_;
  int iterations_missed_ = 0;
  int periods_without_one_valve_frame_ = 0;
  std::vector<telemetry::CommandAck> start_acks_;
};

double rmse(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(sum / double(a.size()));
}

double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) largest = std::max(largest, std::abs(a[i] - b[i]));
  return largest;
}

class ScratchFolder {
 public:
  ScratchFolder() : path_(fs::temp_directory_path() / ("hmcl-app-on-plant-" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~ScratchFolder() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

TEST(ApplicationOnPlant, PvScenarioMatchesHmclSimsOwnFloatRun) {
  const ScratchFolder scratch;

  FirmwareApplicationDrive firmware;
  ASSERT_EQ(firmware.boot().source, config::ConfigSource::slot_a);
  sim::RunOutputs firmware_outputs;
  firmware_outputs.csv_path = scratch.file("application.csv");
  const sim::RunSummary on_fakes = sim::run_scenario(load_named_scenario("pv"), firmware_outputs, firmware);

  sim::RunOutputs sim_outputs;
  sim_outputs.csv_path = scratch.file("hmcl-sim.csv");
  const sim::RunSummary direct = sim::run_scenario(load_named_scenario("pv", {"core_scalar=float"}), sim_outputs);

  // The application ran every period, on time, and the start frame was obeyed.
  const auto& counters = firmware.app().counters();
  EXPECT_EQ(firmware.iterations_missed(), 0);
  EXPECT_EQ(counters.iterations, 20'000u);
  EXPECT_EQ(counters.overruns, 0u);
  EXPECT_EQ(counters.stale_samples, 0u);
  EXPECT_EQ(firmware.fakes().watchdog.feeds(), 20'000);
  EXPECT_EQ(firmware.periods_without_one_valve_frame(), 0);
  ASSERT_EQ(firmware.acks().size(), 1u);
  EXPECT_EQ(firmware.acks()[0].command, telemetry::CommandCode::start);
  EXPECT_EQ(firmware.acks()[0].result, telemetry::CommandResult::ok);
  EXPECT_TRUE(firmware.app().running());

  const auto v_application = test::csv_column(*firmware_outputs.csv_path, "v_lv_ml");
  const auto v_sim = test::csv_column(*sim_outputs.csv_path, "v_lv_ml");
  ASSERT_EQ(v_application.size(), 20'000u);
  ASSERT_EQ(v_sim.size(), v_application.size());
  const double v_lv_rmse_ml = rmse(v_application, v_sim);
  const double v_lv_max_difference_ml = max_abs_difference(v_application, v_sim);
  RecordProperty("v_lv_rmse_application_vs_hmcl_sim_ml", std::to_string(v_lv_rmse_ml));
  RecordProperty("v_lv_max_difference_application_vs_hmcl_sim_ml", std::to_string(v_lv_max_difference_ml));
  std::printf("V_LV application vs hmcl-sim (float core): RMSE %.9g ml, largest difference %.9g ml\n", v_lv_rmse_ml,
              v_lv_max_difference_ml);
  EXPECT_LE(v_lv_rmse_ml, 1.0) << "issue #4: V_LV RMSE between the two runs at most 1 ml";
  // Both run control::step<float> on the same bits (the default blob decodes
  // to sim::control_config<float>(pv) exactly) and the same samples, so they
  // should not differ at all; a difference means the wiring changed something
  // (a period of delay, a lost command, another configuration).
  EXPECT_EQ(v_lv_max_difference_ml, 0.0) << "the application and the core directly give the same V_LV";
  EXPECT_EQ(test::csv_column(*firmware_outputs.csv_path, "v_lv_estimate_ml"),
            test::csv_column(*sim_outputs.csv_path, "v_lv_estimate_ml"));
  EXPECT_EQ(test::csv_column(*firmware_outputs.csv_path, "g2_kg_per_pa_s"),
            test::csv_column(*sim_outputs.csv_path, "g2_kg_per_pa_s"));

  // hmcl-sim's pv run as a user starts it (double core): float against
  // double, within 1 ml as well.
  sim::RunOutputs double_outputs;
  double_outputs.csv_path = scratch.file("hmcl-sim-double.csv");
  const sim::RunSummary direct_double = sim::run_scenario(load_named_scenario("pv"), double_outputs);
  const double v_lv_rmse_vs_double_ml = rmse(v_application, test::csv_column(*double_outputs.csv_path, "v_lv_ml"));
  RecordProperty("v_lv_rmse_application_vs_hmcl_sim_double_ml", std::to_string(v_lv_rmse_vs_double_ml));
  std::printf("V_LV application vs hmcl-sim (double core): RMSE %.6g ml\n", v_lv_rmse_vs_double_ml);
  EXPECT_LE(v_lv_rmse_vs_double_ml, 1.0);
  EXPECT_GT(v_lv_rmse_vs_double_ml, 0.0) << "a different scalar type does change the bits (the comparison is live)";

  {
    SCOPED_TRACE("application on the host fakes");
    test::expect_table_two_pv(on_fakes);
  }
  {
    SCOPED_TRACE("hmcl-sim, double core");
    test::expect_table_two_pv(direct_double);
  }
  {
    SCOPED_TRACE("hmcl-sim, float core");
    test::expect_table_two_pv(direct);
  }
  RecordProperty("application_summary", on_fakes.to_json().dump());
}

}  // namespace
}  // namespace hmcl::firmware::testing
