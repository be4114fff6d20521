// A run's summary printed to stdout for a person (hmcl-sim without --quiet).
#pragma once

#include "hmcl/sim/run/run_summary.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace hmcl::sim {

// The main run's figures, then a line for each sweep run; a run the
// supervisor stopped says so first.
void print_summary(const Scenario& s, const RunSummary& r);

}  // namespace hmcl::sim
