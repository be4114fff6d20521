// hmcl-sim's command line (hmcl_sim_main.cpp's usage): the options, their
// checks before any work is done, and its exit codes.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "hmcl/sim/drive/lockstep_drive.hpp"
#include "hmcl/sim/drive/target_link.hpp"
#include "hmcl/sim/fit/fit.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace hmcl::sim::hmcl_sim_app {

inline constexpr int kExitUsage = 2;
inline constexpr int kExitRun = 3;
inline constexpr int kExitPlot = 4;
inline constexpr int kExitFaulted = 5;  // the supervisor latched a fault: the bench went to its safe state
inline constexpr int kExitCalibration = 6;  // the transducer calibration before the run failed: no run

struct Options {
  ScenarioRequest request;
  std::optional<std::string> csv, summary, log, plot, image;
  std::optional<QemuLink> qemu_link;
  std::optional<FitTargets> fit;
  std::optional<std::string> fit_output;
  TargetSpec target;
  std::string target_text = "host";
  LockstepTimeouts link_timeouts;
  bool quiet = false;
};

// Bad input: exit 2 before any output exists. Only called before the run.
[[noreturn]] void input_error(const std::string& message);
// The command line as given, checked (a usage error exits 2).
Options parse(int argc, char** argv);
// HMCL_LINK_TIMEOUT_MS, or the defaults.
LockstepTimeouts link_timeouts();
std::string environment_or(const char* name, const std::string& fallback);
// Before the run, so that a long run does not end in an unwritable path, or
// write one output over another or over a file it reads (`inputs`).
void check_outputs(const Options& o, std::vector<FileUse> inputs);
// The files a run reads, which no output may be written over.
std::vector<FileUse> inputs_of(const Options& o);
// A target that cannot be reached for want of a file is bad input.
void check_target(const Options& o);

}  // namespace hmcl::sim::hmcl_sim_app
