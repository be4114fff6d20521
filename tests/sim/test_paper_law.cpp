// The paper's control law (eq. 63–65, `controller` = paper) in closed loop on
// the pv bench with the default noise, as docs/control.md §2 reports it: as
// printed it runs away, sign-corrected it beats within the valves' limits,
// and with g2/g3's limits ×10 it tracks. With the physiological reference
// it beats too, without the pressure guide the cascade FBL has for the
// isovolumic phases, so it tracks that shape worse than the half-cosine.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace {

using namespace hmcl;

const std::string kLimitsTimesTen = "valves.g_max_kg_per_pa_s=[3e-8,2e-6,6e-6,1e-7,1e-7,1e-7,1e-7]";

sim::RunSummary paper_run(const std::vector<std::string>& settings) {
  sim::ScenarioRequest request;
  request.name = "pv";
  request.overrides = {"controller=paper"};
  request.overrides.insert(request.overrides.end(), settings.begin(), settings.end());
  return sim::run_scenario(sim::load_scenario(request), {});
}

TEST(PaperLaw, AsPrintedTheLoopRunsAwayAndTheLvStopsBeating) {
  const auto r = paper_run({"paper.sign=printed"});
  RecordProperty("printed", r.to_json().dump());
  EXPECT_LT(r.sv_ml, 1.0) << "eq. 63's sign feeds the error back: g2 and g3 both open, no beat";
  EXPECT_GT(r.v_lv_tracking_rmse_ml, 30.0);
  EXPECT_EQ(r.fault_code, 0u) << "the LV stays inside its volume window: nothing latches (docs/control.md §2)";
}

TEST(PaperLaw, SignCorrectedItBeatsWithinTheValvesLimitsAndTracksWithThemTimesTen) {
  const auto at_limits = paper_run({"paper.sign=corrected"});
  const auto times_ten = paper_run({"paper.sign=corrected", kLimitsTimesTen});
  RecordProperty("corrected", at_limits.to_json().dump());
  RecordProperty("corrected_limits_x10", times_ten.to_json().dump());
  EXPECT_EQ(at_limits.fault_code, 0u);
  EXPECT_GT(at_limits.sv_ml, 35.0);
  EXPECT_LT(at_limits.sv_ml, 50.0) << "g2/g3 saturate: the beat is short of V_ref's 70 ml";
  EXPECT_EQ(times_ten.fault_code, 0u);
  EXPECT_NEAR(times_ten.sv_ml, 70.0, 2.0);
  EXPECT_LE(times_ten.v_lv_tracking_rmse_ml, 3.0);
}

TEST(PaperLaw, ThePhysiologicalBeatRunsWithoutAPressureGuideAndTracksWorse) {
  const auto half_cosine = paper_run({"paper.sign=corrected", kLimitsTimesTen});
  const auto physiological = paper_run({"paper.sign=corrected", kLimitsTimesTen, "reference.shape=physiological"});
  RecordProperty("physiological", physiological.to_json().dump());
  EXPECT_EQ(physiological.fault_code, 0u);
  EXPECT_NEAR(physiological.sv_ml, 70.0, 2.0);
  EXPECT_GT(physiological.isovolumic_contraction_ms, 30.0) << "the flat V_ref keeps both heart valves shut";
  EXPECT_GT(physiological.isovolumic_relaxation_ms, 40.0);
  // Measured 13.5 ml against 2.3 (docs/control.md §2): the law only holds
  // V_ref, and the isovolumic phases' pressure swing is left to the valves'
  // saturation. A change that brings it near the half-cosine's must say why.
  EXPECT_LE(physiological.v_lv_tracking_rmse_ml, 16.0);
  EXPECT_GT(physiological.v_lv_tracking_rmse_ml, 3.0 * half_cosine.v_lv_tracking_rmse_ml);
}

}  // namespace
