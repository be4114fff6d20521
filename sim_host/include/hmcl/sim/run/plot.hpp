// The plot of a run (hmcl-sim --plot), made by tools/plot_run.py.
#pragma once

#include <optional>
#include <string>

namespace hmcl::sim {

struct PlotRequest {
  std::string csv, out, title;  // the run's CSV, the image to write, its title
  bool quiet = false;
  std::optional<std::string> summary;  // the summary file, for its figures
  std::optional<std::string> targets;  // a file of the scenario's targets, to mark
};

// Runs the plot script and waits for it. None when the plot was made, else
// the command that failed, as a line to show.
std::optional<std::string> make_plot(const PlotRequest& request);

}  // namespace hmcl::sim
