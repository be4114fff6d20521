// Hemodynamic targets (hmcl-sim --fit): the settings the bench can change —
// heart rate, the ejection's share of the beat, V_ref max, R_sys (a clamp),
// the AO and LA cushions' gas — found by a Newton/Broyden iteration on full
// closed-loop runs, seeded by the bench's physics (docs/control.md §10).
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "hmcl/sim/run/run_summary.hpp"
#include "hmcl/sim/scenario/hemodynamic_targets.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace hmcl::sim {

// One closed-loop run of the fit: the settings it ran and what it measured.
struct FitTrial {
  int index = 0;  // 1, 2, …
  double v_ref_max_ml = 0.0, r_sys_dyn_s_cm5 = 0.0, ao_gas_mmhg = 0.0, la_gas_mmhg = 0.0;
  RunSummary summary;
};

struct FitOutcome {
  bool reached = false;
  // What --fit-output writes: the keys of the final trial's scenario that
  // differ from defaults.json, and every key the fit sets. Empty if not reached.
  nlohmann::json scenario_file;
  // Not reached: which target, the figure it got to, and the limiting
  // setting (or the fault, or the run limit).
  std::string failure;
  FitTrial final_trial;
  int runs = 0;
  double wall_time_s = 0.0;
};

// At most this many closed-loop runs per fit.
inline constexpr int kMaxFitRuns = 12;
// A target is met within these (the fit's own stopping rule).
inline constexpr double kFitPressureToleranceMmhg = 0.5;
inline constexpr double kFitFlowToleranceRelative = 0.005;

// Runs the fit from `start` (closed loop). `progress` gets one line per
// trial run. `output_name` becomes the written scenario's name; the
// description says it was fitted from `start_label` ("scenario 'pv'").
FitOutcome fit_scenario(const Scenario& start, const FitTargets& targets, const std::string& output_name,
                        const std::string& start_label, const std::function<void(const std::string&)>& progress);


// The text of the trial line `progress` gets ("fit run 2: …").
std::string describe_trial(const FitTrial& trial);

}  // namespace hmcl::sim
