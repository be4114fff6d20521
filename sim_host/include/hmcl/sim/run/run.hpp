// One scenario run: plant + sensors + drive, recorded to CSV and summarised.
#pragma once

#include <charconv>
#include <functional>
#include <optional>
#include <string>

#include "hmcl/sim/drive/run_error.hpp"
#include "hmcl/sim/run/run_summary.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace hmcl::sim {

class OutputFile;

struct RunOutputs {
  std::optional<std::string> csv_path;  // one row per control period, committed when the run completes
  bool quiet = true;
  // Instead of csv_path: an open file for the rows, which the caller commits
  // once all it has to do is done (hmcl-sim: the sweep runs after the main
  // run), so that a later failure still leaves it as .partial.
  OutputFile* csv = nullptr;
};

// The transducer calibration before the run failed (calibration.run): the
// run did not start, and the controller kept its configuration.
class CalibrationFailed : public RunError {
 public:
  explicit CalibrationFailed(const calibration::CalibrationReport<double>& report);
  const calibration::CalibrationReport<double>& report() const { return report_; }

 private:
  calibration::CalibrationReport<double> report_;
};

// Runs the scenario's main run. Throws RunError (with the time and the
// reason) if the plant cannot be integrated; rows recorded so far are kept in
// "<csv>.partial" (the caller's file, too).
RunSummary run_scenario(const Scenario& scenario, const RunOutputs& outputs);

// The same run with another drive in the loop (e.g. the firmware application
// on host fakes); the scenario still sets plant, sensors and actuators.
class Drive;
RunSummary run_scenario(const Scenario& scenario, const RunOutputs& outputs, Drive& drive);

// The CSV header: each column's name and unit.
std::string csv_header();

namespace detail {
// One CSV cell as a row writes it: std::to_chars, to the byte what printf's
// %.{precision}f / %.{precision}g gave (tests/sim/test_csv_row_format.cpp).
std::string format_csv_number(double value, std::chars_format format, int precision);
}  // namespace detail

}  // namespace hmcl::sim
