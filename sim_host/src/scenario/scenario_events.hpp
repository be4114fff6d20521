// A scenario's events (a resistance or a sensor bias set mid-run, a command
// as it would arrive over the link) and the check that a run is long enough
// for its summary window.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hmcl/sim/scenario/scenario.hpp"

namespace hmcl::sim {

// "events": [{"t_s": 6, "set": "r_sys_dyn_s_cm5", "value": 2500},
//            {"t_s": 8, "command": "set_heart_rate_bpm", "value": 90}, ...]
std::vector<ScenarioEvent> parse_events(const nlohmann::json& list, const Scenario& s);

// The summary reduces the last summary_beats complete beats, and a beat is
// complete once the next has begun: refuses a run too short for that
// (`which_run` names a sweep's run in the message).
void check_summary_window(const Scenario& s, double heart_rate_bpm, const std::string& which_run);

}  // namespace hmcl::sim
