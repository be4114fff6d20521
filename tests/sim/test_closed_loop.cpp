// The closed loop (plant → sensors → EKF → controller → valves → plant)
// against the paper's Table 2 and its trends, the estimator against the raw
// head difference, float against double, and the loop's own bookkeeping.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "csv_table.hpp"
#include "hmcl/control/control_step.hpp"
#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/control_config.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/units.hpp"
#include "table_two.hpp"

namespace {

using namespace hmcl;

sim::Scenario scenario(const std::string& name, std::vector<std::string> overrides = {}) {
  sim::ScenarioRequest request;
  request.name = name;
  request.overrides = std::move(overrides);
  return sim::load_scenario(request);
}

// Each scenario is run once and shared by the tests that read it.
const sim::RunSummary& summary_of(const std::string& key, const std::string& name,
                                  std::vector<std::string> overrides = {}) {
  static std::map<std::string, sim::RunSummary> cache;
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, sim::run_scenario(scenario(name, overrides), {})).first;
  return it->second;
}

const sim::RunSummary& pv() { return summary_of("pv", "pv"); }
const sim::RunSummary& as() { return summary_of("as", "as"); }
const sim::RunSummary& svr() { return summary_of("svr", "svr"); }

// Table 2, "Numerical" column, 60 bpm (docs/model.md §9).
TEST(ClosedLoop, PhysiologicalVentricleMatchesTableTwo) {
  const auto& r = pv();
  RecordProperty("pv", r.to_json().dump());
  test::expect_table_two_pv(r);
}

// The same on the reference plant (plant.integrator=cvode), which CI keeps running.
TEST(ClosedLoop, PhysiologicalVentricleMatchesTableTwoOnTheCvodePlant) {
  test::expect_table_two_pv(summary_of("pv-cvode", "pv", {"plant.integrator=cvode"}));
}

TEST(ClosedLoop, WithoutSensorNoiseTrackingIsWithinOneMillilitre) {
  const auto& r = summary_of("pv-quiet", "pv", {"sensors.noise_mmhg=0"});
  RecordProperty("pv_noise_free_tracking_rmse_ml", std::to_string(r.v_lv_tracking_rmse_ml));
  EXPECT_LE(r.v_lv_tracking_rmse_ml, 1.0);
  EXPECT_EQ(r.fault_code, 0u);
}

TEST(ClosedLoop, AorticStenosisRaisesPeakLvPressureWithoutRaisingStrokeVolume) {
  EXPECT_GE(as().p_lv_max_mmhg - pv().p_lv_max_mmhg, 10.0);
  EXPECT_LE(as().sv_ml, pv().sv_ml);
  EXPECT_EQ(as().fault_code, 0u);
}

TEST(ClosedLoop, RaisedSystemicResistanceRaisesAorticPressureAndLowersStrokeVolume) {
  EXPECT_GE(svr().p_ao_min_mmhg - pv().p_ao_min_mmhg, 10.0);
  EXPECT_LE(svr().sv_ml, 0.92 * pv().sv_ml);
  EXPECT_EQ(svr().fault_code, 0u);
}

// In a periodic steady state the systemic resistance carries the cardiac
// output: mean P_AO − mean P_LA = R_sys·CO (docs/model.md §9).
TEST(ClosedLoop, MeanPressureDropAcrossTheSystemicResistanceCarriesTheCardiacOutput) {
  for (const auto* r : {&pv(), &as(), &svr()}) {
    EXPECT_LT(std::abs(r->mean_pressure_balance_error), 0.01) << r->to_json().dump();
  }
}

TEST(ClosedLoop, TotalLiquidIsConservedInTheClosedLoop) {
  for (const auto* r : {&pv(), &as(), &svr()}) EXPECT_LE(r->liquid_volume_drift_rel, 1e-9);
}

TEST(ClosedLoop, EstimatorBeatsTheRawHeadDifferenceByFarWithDefaultNoise) {
  const auto& r = pv();
  EXPECT_LE(r.v_lv_estimate_rmse_ml, 2.0);
  EXPECT_LE(3.0 * r.v_lv_estimate_rmse_ml, r.v_lv_head_difference_rmse_ml);
  // The head difference itself is as noisy as docs/control.md §6 says (≈ 19 ml).
  EXPECT_NEAR(r.v_lv_head_difference_rmse_ml, 19.0, 2.0);
}

// Lowest and highest value over the whole run of every pressure column of a run's CSV.
struct PressureExtremes {
  double lowest_mmhg = 1e300, highest_mmhg = -1e300;
  std::string lowest_column, highest_column;
};

PressureExtremes pressure_extremes(const std::string& csv_path) {
  const test::CsvRows rows = test::read_csv(csv_path);
  EXPECT_GT(rows.size(), 1000u) << csv_path;
  PressureExtremes e;
  if (rows.empty()) return e;
  const auto& names = rows.front();
  for (std::size_t column = 0; column < names.size(); ++column) {
    const auto& n = names[column];
    if (!n.starts_with("p") || !n.ends_with("_mmhg") || n.find("estimate") != std::string::npos) continue;
    for (std::size_t row = 1; row < rows.size(); ++row) {
      const double v = std::stod(rows[row].at(column));
      if (v < e.lowest_mmhg) e.lowest_mmhg = v, e.lowest_column = n;
      if (v > e.highest_mmhg) e.highest_mmhg = v, e.highest_column = n;
    }
  }
  return e;
}

// The heart-rate sweep of docs/model.md §9 at 30…120 bpm with the same V_ref. Run without sensor
// noise, so that "SV does not rise" is a statement about the loop and not about
// the noise's draw; the default-noise sweep follows.
TEST(ClosedLoop, HeartRateSweepRaisesCardiacOutputAndNotStrokeVolume) {
  const std::vector<double> rates = {30, 45, 60, 75, 90, 105, 120};
  const auto base = scenario("hr", {"sensors.noise_mmhg=0"});
  const std::string folder = testing::TempDir();
  std::vector<sim::RunSummary> runs;
  std::string table;
  for (double bpm : rates) {
    sim::RunOutputs outputs;
    outputs.csv_path = folder + "/hr-sweep-" + std::to_string(int(bpm)) + ".csv";
    runs.push_back(sim::run_scenario(base.at_heart_rate(bpm), outputs));
    const auto& r = runs.back();
    table += std::to_string(int(bpm)) + " bpm: SV " + std::to_string(r.sv_ml) + " CO " +
             std::to_string(r.co_l_min) + "; ";
    EXPECT_EQ(r.fault_code, 0u) << bpm << " bpm";
    // Every pressure channel, every period of the run, not only the summary's beats.
    const auto extremes = pressure_extremes(*outputs.csv_path);
    EXPECT_GE(extremes.lowest_mmhg, 0.0) << bpm << " bpm, " << extremes.lowest_column;
    EXPECT_LE(extremes.highest_mmhg, 250.0) << bpm << " bpm, " << extremes.highest_column;
    std::filesystem::remove(*outputs.csv_path);
  }
  RecordProperty("sweep", table);
  for (std::size_t i = 1; i < runs.size(); ++i) {
    EXPECT_GT(runs[i].co_l_min, runs[i - 1].co_l_min) << rates[i] << " bpm";
    if (rates[i] > 60) {
      // Not above: within 0.001 ml, the plant integrator's own V_LV error
      // against CVODE at rtol 1e-10 (≤ 2.4e-4 ml, docs/performance.md);
      // at 60 and 75 bpm the loop tracks V_ref's swing to that level.
      EXPECT_LE(runs[i].sv_ml, runs[i - 1].sv_ml + 1e-3) << rates[i] << " bpm";
    }
  }
  EXPECT_LT(runs.back().sv_ml, runs[2].sv_ml) << "at 120 bpm the swing must have shrunk";
}

// The same sweep with the default sensor noise. CO must still rise at every
// step. Up to 75 bpm the loop delivers the reference's whole swing, so SV is
// flat and its beat-to-beat value moves with the noise's draw by a few
// hundredths of a millilitre (the V_LV estimate's error): there "does not rise"
// can only be resolved to that error, and the check allows twice the 60 bpm
// estimate RMSE. From 90 bpm SV falls by millilitres, far beyond it.
TEST(ClosedLoop, HeartRateSweepWithDefaultNoiseRaisesCardiacOutput) {
  const std::vector<double> rates = {30, 45, 60, 75, 90, 105, 120};
  const auto base = scenario("hr");
  std::vector<sim::RunSummary> runs;
  for (double bpm : rates) runs.push_back(sim::run_scenario(base.at_heart_rate(bpm), {}));
  const double resolution_ml = 2.0 * runs[2].v_lv_estimate_rmse_ml;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(runs[i].fault_code, 0u) << rates[i] << " bpm";
    if (i == 0) continue;
    EXPECT_GT(runs[i].co_l_min, runs[i - 1].co_l_min) << rates[i] << " bpm";
    if (rates[i] > 60) {
      EXPECT_LE(runs[i].sv_ml, runs[i - 1].sv_ml + resolution_ml) << rates[i] << " bpm";
    }
  }
  EXPECT_LT(runs[4].sv_ml, runs[2].sv_ml - 1.0) << "from 90 bpm SV must fall by more than the noise";
}

// Scenario events: a heart-rate command arrives mid-run as over the serial
// link and takes effect at the next beat; a stop sends the bench to its
// safe state (inlets shut, vents open).
TEST(ClosedLoop, EventsReachTheControllerAndThePlant) {
  const auto r = sim::run_scenario(
      scenario("pv", {R"(events=[{"t_s":4.0,"command":"set_heart_rate_bpm","value":75}])", "duration_s=12"}), {});
  EXPECT_EQ(r.hr_bpm, 75.0);
  EXPECT_EQ(r.fault_code, 0u);
  EXPECT_NEAR(r.co_l_min, 75.0 * r.sv_ml / 1000.0, 0.05) << "the last beats ran at 75 bpm";
  // A stop: from the next period on, the valves sit in the safe state.
  const auto s = scenario("pv", {R"(events=[{"t_s":4.0,"command":"stop"}])", "duration_s=8"});
  struct Statuses final : sim::Drive {
    explicit Statuses(const sim::Scenario& sc) : inner(sim::make_closed_loop_drive(sc)) {}
    sim::DriveStep step(long k, const sim::AdcSample& a) override {
      auto d = inner->step(k, a);
      status.push_back(d.status);
      return d;
    }
    telemetry::CommandResult command(telemetry::CommandCode c, float v) override { return inner->command(c, v); }
    std::unique_ptr<sim::Drive> inner;
    std::vector<unsigned> status;
  } drive(s);
  sim::run_scenario(s, {}, drive);
  ASSERT_EQ(drive.status.size(), 8000u);
  EXPECT_TRUE(drive.status[3999] & telemetry::status_bits::kRunning);
  for (std::size_t k = 4000; k < drive.status.size(); ++k) {
    ASSERT_TRUE(drive.status[k] & telemetry::status_bits::kSafeState) << "period " << k;
  }
}

// A drive that forwards to the double core and keeps every sample it saw.
class RecordingDrive final : public sim::Drive {
 public:
  explicit RecordingDrive(const sim::Scenario& s) : inner_(sim::make_closed_loop_drive(s)) {}
  sim::DriveStep step(long k, const sim::AdcSample& sample) override {
    samples.push_back(sample);
    return inner_->step(k, sample);
  }
  std::vector<sim::AdcSample> samples;

 private:
  std::unique_ptr<sim::Drive> inner_;
};

// Both cores read the same 60 s of samples (recorded from a double run) and
// the valve inputs that produced them: the float core runs in the shadow of
// the double one. (Left to predict from its own commands, the float core
// would be fed samples of valves it did not command; docs/performance.md
// gives that number too.)
TEST(ClosedLoop, FloatAndDoubleCoresFedTheSameSamplesAgreeOnVlv) {
  const auto s = scenario("pv", {"duration_s=60"});
  RecordingDrive recorder(s);
  sim::run_scenario(s, {}, recorder);
  auto cd = sim::control_config<double>(s);
  auto cf = sim::control_config<float>(s);
  control::ControlState<double> sd;
  control::ControlState<float> sf, free_running;
  control::reset(sd, cd);
  control::reset(sf, cf);
  control::reset(free_running, cf);
  double worst = 0.0, worst_free = 0.0;
  for (std::size_t k = 0; k < recorder.samples.size(); ++k) {
    io::SensorSample in{recorder.samples[k].counts, recorder.samples[k].valid_mask};
    const auto out = control::step(sd, cd, in);
    control::step(sf, cf, in);
    sf.applied = out.conductances.cast<float>();
    control::step(free_running, cf, in);  // predicts from its own commands
    if (k == 0) {
      control::apply_command(sd, cd, telemetry::CommandCode::start, 0.0f);
      control::apply_command(sf, cf, telemetry::CommandCode::start, 0.0f);
      control::apply_command(free_running, cf, telemetry::CommandCode::start, 0.0f);
    }
    const double v = sd.report.estimate[model::kLvLiquidVolume];
    worst = std::max(worst, std::abs(double(sf.report.estimate[model::kLvLiquidVolume]) - v));
    worst_free = std::max(worst_free, std::abs(double(free_running.report.estimate[model::kLvLiquidVolume]) - v));
  }
  RecordProperty("float_double_vlv_max_difference_ml", std::to_string(units::m3_to_ml(worst)));
  RecordProperty("free_running_vlv_max_difference_ml", std::to_string(units::m3_to_ml(worst_free)));
  EXPECT_EQ(recorder.samples.size(), 60000u);
  EXPECT_LE(units::m3_to_ml(worst), 0.5);
}

// Each core in its own closed loop (same seed): the bench's V_LV stays within 0.5 ml.
TEST(ClosedLoop, FloatAndDoubleCoresEachDrivingThePlantKeepTheSameVlv) {
  const auto s = scenario("pv", {"duration_s=60"});
  auto sf = s;
  sf.core_scalar = sim::CoreScalar::float32;
  const std::string dir = ::testing::TempDir();
  sim::run_scenario(s, {dir + "/double.csv"});
  sim::run_scenario(sf, {dir + "/float.csv"});
  const auto a = test::csv_column(dir + "/double.csv", "v_lv_ml");
  const auto b = test::csv_column(dir + "/float.csv", "v_lv_ml");
  ASSERT_EQ(a.size(), 60000u);
  ASSERT_EQ(b.size(), a.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
  RecordProperty("own_plant_vlv_max_difference_ml", std::to_string(worst));
  EXPECT_LE(worst, 0.5);
}

TEST(ClosedLoop, FloatCoreDrivingItsOwnPlantMeetsTheSameTable) {
  const auto& r = summary_of("pv-float", "pv", {"core_scalar=float"});
  EXPECT_NEAR(r.p_lv_max_mmhg, pv().p_lv_max_mmhg, 1.0);
  EXPECT_NEAR(r.v_lv_min_ml, pv().v_lv_min_ml, 0.5);
  EXPECT_LE(r.v_lv_tracking_rmse_ml, 2.0);
}

}  // namespace
