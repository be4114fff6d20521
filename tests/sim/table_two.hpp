// The paper's Table 2, "Numerical" column, PV (60 bpm; docs/model.md §9), with the
// tolerances of issue 3: every run that claims to reproduce it is held to
// these, hmcl-sim's own and the firmware application's on the host fakes.
#pragma once

#include <gtest/gtest.h>

#include "hmcl/sim/run/run_summary.hpp"

namespace hmcl::test {

inline void expect_table_two_pv(const sim::RunSummary& r) {
  EXPECT_EQ(r.beats, 5);
  EXPECT_EQ(r.fault_code, 0u);
  EXPECT_NEAR(r.p_lv_max_mmhg, 131.22, 6.0);
  EXPECT_NEAR(r.p_lv_min_mmhg, 10.23, 3.0);
  EXPECT_NEAR(r.p_ao_max_mmhg, 129.11, 6.0);
  EXPECT_NEAR(r.p_ao_min_mmhg, 74.64, 6.0);
  EXPECT_NEAR(r.v_lv_max_ml, 118.56, 3.0);
  EXPECT_NEAR(r.v_lv_min_ml, 50.04, 3.0);
  EXPECT_NEAR(r.sv_ml, 64.52, 0.10 * 64.52);
  EXPECT_LE(r.v_lv_tracking_rmse_ml, 2.0) << "with the default sensor noise";
}

}  // namespace hmcl::test
