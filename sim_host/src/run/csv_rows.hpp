// One CSV row of a run, written by run.cpp each control period (csv_rows.cpp).
// Private to src/run/.
#pragma once

#include <cstdio>

#include "hmcl/model/bench_model.hpp"
#include "hmcl/sim/drive/drive.hpp"

namespace hmcl::sim {

// The row of period time t: the bench's true state, what the drive did and
// knew, the plant's resistances then (`plant_bench`) and the bench events.
void write_row(std::FILE* f, double t, const model::BenchParameters<double>& bench,
               const model::BenchParameters<double>& plant_bench, const model::BenchState<double>& x,
               const model::BenchPressures<double>& p, const model::BenchFlows<double>& flows,
               const model::HeartValveOpening<double>& theta, const DriveStep& d, unsigned bench_event);

}  // namespace hmcl::sim
