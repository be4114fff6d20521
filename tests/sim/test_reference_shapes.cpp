// Both reference shapes in closed loop on the pv bench with the default
// noise, by the summary's waveform figures (docs/control.md §5, the table
// there; docs/formats.md, "Waveform figures"): the physiological beat's
// isovolumic phases, early ejection peak and tracking at rest, the limit it
// meets at 120 bpm, and the bench's limits on the aortic waveform that
// neither shape lifts.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace {

using namespace hmcl;

// Each run once, shared by the tests that read it.
const sim::RunSummary& pv_run(const std::string& shape, int bpm, const std::string& heart_valves = "ideal") {
  static std::map<std::string, sim::RunSummary> cache;
  const std::string key = shape + "/" + std::to_string(bpm) + "/" + heart_valves;
  auto it = cache.find(key);
  if (it == cache.end()) {
    sim::ScenarioRequest request;
    request.name = "pv";
    request.overrides = {"reference.shape=" + shape, "heart_rate_bpm=" + std::to_string(bpm),
                         "plant.heart_valves=" + heart_valves};
    it = cache.emplace(key, sim::run_scenario(sim::load_scenario(request), {})).first;
  }
  return it->second;
}

// Wiggers-diagram ranges for a resting left heart, and the tracking budget.
TEST(ReferenceShapes, PhysiologicalBeatAtRestHasAHeartsPhasesAndTracks) {
  for (int bpm : {60, 70}) {
    const auto& r = pv_run("physiological", bpm);
    RecordProperty("physiological_" + std::to_string(bpm), r.to_json().dump());
    SCOPED_TRACE(std::to_string(bpm) + " bpm");
    EXPECT_EQ(r.fault_code, 0u);
    EXPECT_EQ(r.beats, 5);
    EXPECT_GE(r.peak_aortic_flow_percent_of_ejection, 20.0);
    EXPECT_LE(r.peak_aortic_flow_percent_of_ejection, 35.0);
    EXPECT_GE(r.isovolumic_contraction_ms, 30.0);
    EXPECT_LE(r.isovolumic_contraction_ms, 70.0);
    EXPECT_GE(r.isovolumic_relaxation_ms, 40.0);
    EXPECT_LE(r.isovolumic_relaxation_ms, 100.0);
    EXPECT_LE(r.v_lv_tracking_rmse_ml, 1.5);
    EXPECT_FALSE(r.authority_limit()) << r.authority_limit()->name;
    // The pressure ramps of the isovolumic phases, not the inlet valve's
    // full-open slew (the half-cosine's +12 500 mmHg/s).
    EXPECT_LE(r.dp_dt_max_mmhg_s, 4000.0);
    EXPECT_GE(r.dp_dt_min_mmhg_s, -4000.0);
    EXPECT_EQ(r.aortic_regurgitant_volume_ml, 0.0) << "ideal valves cannot leak";
  }
}

// Mynard's valves close on a backflow (docs/model.md §4): the summary
// measures it, a fraction of a millilitre a beat through each valve, and
// still finds the beat's phases.
TEST(ReferenceShapes, MynardValvesRegurgitateAndThePhasesAreStillTimed) {
  const auto& r = pv_run("physiological", 70, "mynard");
  EXPECT_EQ(r.fault_code, 0u);
  for (double v : {r.aortic_regurgitant_volume_ml, r.mitral_regurgitant_volume_ml}) {
    EXPECT_GT(v, 0.05);
    EXPECT_LT(v, 1.0);
  }
  EXPECT_GE(r.isovolumic_contraction_ms, 30.0);
  EXPECT_GE(r.isovolumic_relaxation_ms, 40.0);
  EXPECT_LE(r.v_lv_tracking_rmse_ml, 1.5);
}

// At 120 bpm diastole is too short for this bench to fill the LV through the
// mitral resistance, whichever the shape: the summary names the limit.
TEST(ReferenceShapes, At120BpmTheFillLimitIsNamed) {
  for (const char* shape : {"physiological", "half_cosine"}) {
    const auto& r = pv_run(shape, 120);
    SCOPED_TRACE(shape);
    EXPECT_EQ(r.fault_code, 0u);
    EXPECT_GT(r.v_lv_tracking_rmse_ml, 1.5);
    ASSERT_TRUE(r.authority_limit());
    EXPECT_STREQ(r.authority_limit()->name, "fill_limited");
  }
}

// The half-cosine beat (Table 2's) as the issue measured it: a symmetric
// ejection flow, the pressure peak at the end of ejection, next to no
// isovolumic relaxation.
TEST(ReferenceShapes, HalfCosineBeatHasASymmetricEjectionAndALatePressurePeak) {
  const auto& r = pv_run("half_cosine", 60);
  EXPECT_GE(r.peak_aortic_flow_percent_of_ejection, 45.0);
  EXPECT_LE(r.peak_aortic_flow_percent_of_ejection, 55.0);
  EXPECT_GE(r.peak_p_lv_percent_of_ejection, 80.0);
  EXPECT_LE(r.isovolumic_relaxation_ms, 15.0);
  EXPECT_GE(r.dp_dt_max_mmhg_s, 10000.0);
}

// What the bench's aortic tank cannot give (docs/control.md §5): it is a
// compliance behind R_AO, so P_AO rises while the ejection outruns R_sys's
// flow. The early flow peak moves the P_LV peak from 84 % of ejection to
// about 61 %, not into 30–50 %, and MAP stays near DBP + PP/2 (0.48–0.49),
// not DBP + (0.33–0.42)·PP. Should the bench ever reach them, the docs
// must say so.
TEST(ReferenceShapes, TheAorticWaveformStaysAWindkesselsWithEitherShape) {
  for (int bpm : {60, 70}) {
    const auto& r = pv_run("physiological", bpm);
    SCOPED_TRACE(std::to_string(bpm) + " bpm");
    EXPECT_LE(r.peak_p_lv_percent_of_ejection, pv_run("half_cosine", 60).peak_p_lv_percent_of_ejection - 15.0);
    EXPECT_GT(r.peak_p_lv_percent_of_ejection, 50.0) << "update docs/control.md §5";
    EXPECT_GT(r.p_ao_mean_pulse_fraction, 0.42) << "update docs/control.md §5";
  }
  EXPECT_GT(pv_run("half_cosine", 60).p_ao_mean_pulse_fraction, 0.42);
}

}  // namespace
