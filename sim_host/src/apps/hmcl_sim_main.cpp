// hmcl-sim: runs a scenario of the bench and writes what happened.
//   hmcl-sim [--scenario pv|as|svr|hr|as-step|svr-step|normotensive-70|hypertensive-70|lab-day | FILE.json] [--set key=value ...]
//            [--duration S] [--seed N] [--csv PATH] [--summary PATH] [--log PATH] [--plot PATH] [--quiet]
//            [--target host|qemu|serial:DEVICE[@BAUD]] [--image PATH] [--qemu-link semihosting|uart]
//            [--fit TARGETS --fit-output OUT.json]
// --target: who runs the controller. host (default): the core in this
// process. qemu: the firmware on an emulated Cortex-M7 (QEMU mps2-an500),
// in lockstep with the plant over its serial link. serial:DEVICE: the same
// with a board on a serial port. --image: the QEMU firmware image (default
// HMCL_QEMU_IMAGE, else the qemu preset's build); HMCL_QEMU names the QEMU
// program. --qemu-link: how the emulated board's link reaches QEMU, two FIFOs
// by semihosting (default, whole frames) or UART 0 (a byte at a time).
// --log: every frame that crossed the link (docs/formats.md, Logs).
// --fit: finds the settings that meet hemodynamic targets (docs/control.md
// §10) by closed-loop runs on the host, and writes them as a scenario file.
// Exit codes: 0 done, 2 bad input (message names the key or file; nothing is
// written), 3 the run failed (integration, or the target: missing, silent,
// faulted, a bad frame; an output or stdout could not be written; --fit: a
// target not reached, nothing written, is bad input too), 4 the plot
// could not be made, 5 the supervisor latched a fault.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "hmcl/sim/drive/link_log.hpp"
#include "hmcl/sim/drive/target_report.hpp"
#include "hmcl/sim/files/output_file.hpp"
#include "hmcl/sim/files/scratch_folder.hpp"
#include "hmcl/sim/run/plot.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/run/summary_printout.hpp"
#include "hmcl_sim_options.hpp"

#ifndef HMCL_DEFAULT_QEMU_IMAGE
#error "HMCL_DEFAULT_QEMU_IMAGE must name the qemu preset's lockstep firmware image"
#endif

namespace {

using namespace hmcl::sim::hmcl_sim_app;

// The drive for one run on the chosen target; nullptr: run_scenario's own.
std::unique_ptr<hmcl::sim::Drive> make_target_drive(const Options& o, const hmcl::sim::Scenario& s,
                                                    hmcl::sim::LinkLogWriter* log) {
  using Kind = hmcl::sim::TargetSpec::Kind;
  switch (o.target.kind) {
    case Kind::host:
      return log ? hmcl::sim::make_logged_host_drive(s, *log) : nullptr;
    case Kind::qemu: {
      hmcl::sim::QemuOptions qemu;
      qemu.program = environment_or("HMCL_QEMU", qemu.program);
      qemu.image = *o.image;
      qemu.link = o.qemu_link.value_or(qemu.link);
      return std::make_unique<hmcl::sim::LockstepDrive>(s, hmcl::sim::start_qemu(qemu), log, o.link_timeouts);
    }
    case Kind::serial:
      return std::make_unique<hmcl::sim::LockstepDrive>(
          s, hmcl::sim::open_serial_port(o.target.serial_device, o.target.serial_baud), log, o.link_timeouts);
  }
  return nullptr;
}

// How messages name the main run and each sweep run.
std::string main_run_name(const hmcl::sim::Scenario& s) {
  return "the run at " + hmcl::sim::format_number(s.heart_rate_bpm) + " bpm";
}
std::string sweep_run_name(const hmcl::sim::Scenario& s, std::size_t i) {
  return "the sweep run at " + hmcl::sim::format_number(s.sweep_heart_rates_bpm[i]) + " bpm";
}

// The main run and each sweep run, with their names in messages.
template <typename Visit>
void for_each_run(const hmcl::sim::Scenario& s, const hmcl::sim::RunSummary& summary, Visit visit) {
  visit(main_run_name(s), summary);
  for (std::size_t i = 0; i < summary.sweep.size(); ++i) visit(sweep_run_name(s, i), summary.sweep[i]);
}

// --fit: the trials, one line each, then the scenario file; a target not
// reached is bad input (exit 2) and writes nothing.
int run_fit(const Options& o, const hmcl::sim::Scenario& scenario) {
  std::string name = std::filesystem::path(*o.fit_output).stem().string();
  if (name.empty()) name = "fitted";
  hmcl::sim::FitOutcome outcome;
  try {
    // What the fit started from, as the command gave it.
    std::string start = o.request.file ? "'" + *o.request.file + "'" : "scenario '" + scenario.name + "'";
    for (const auto& assignment : o.request.overrides) start += " --set " + assignment;
    outcome = hmcl::sim::fit_scenario(scenario, *o.fit, name, start, [&](const std::string& line) {
      if (!o.quiet) std::printf("%s\n", line.c_str());
    });
  } catch (const hmcl::sim::ConfigError& e) {
    input_error(e.what());
  } catch (const std::exception& e) {  // RunError: a trial could not be integrated
    std::cerr << "hmcl-sim: --fit: run failed: " << e.what() << "\nhmcl-sim: nothing written\n";
    return kExitRun;
  }
  if (!outcome.reached) {
    std::cerr << "hmcl-sim: --fit: target not reached: " << outcome.failure << "\nhmcl-sim: nothing written to '"
              << *o.fit_output << "'\n";
    return kExitUsage;
  }
  try {
    hmcl::sim::write_file_atomically(*o.fit_output, outcome.scenario_file.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "hmcl-sim: error: " << e.what() << "\n";
    return kExitRun;
  }
  if (!o.quiet) {
    std::printf("fit reached in %d runs (%.2f s): wrote %s\n", outcome.runs, outcome.wall_time_s,
                o.fit_output->c_str());
  }
  if (const auto limit = outcome.final_trial.summary.authority_limit()) {
    std::cerr << "hmcl-sim: warning: the fitted scenario meets its targets but is " << limit->name << " in "
              << std::lround(100.0 * limit->fraction) << " % of the summary beats: " << limit->hint << "\n";
  }
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::cerr << "hmcl-sim: error: cannot write to standard output (disk full?)\n";
    return kExitRun;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o = parse(argc, argv);
  o.link_timeouts = link_timeouts();
  if (o.target.kind == hmcl::sim::TargetSpec::Kind::qemu && !o.image) {
    o.image = environment_or("HMCL_QEMU_IMAGE", HMCL_DEFAULT_QEMU_IMAGE);
  }
  check_outputs(o, inputs_of(o));

  hmcl::sim::Scenario scenario;
  std::vector<hmcl::sim::Scenario> sweep_runs;
  try {
    scenario = hmcl::sim::load_scenario(o.request);
    for (double bpm : scenario.sweep_heart_rates_bpm) sweep_runs.push_back(scenario.at_heart_rate(bpm));
  } catch (const hmcl::sim::ConfigError& e) {
    input_error(e.what());
  }
  const bool on_target = o.target.kind != hmcl::sim::TargetSpec::Kind::host;
  if ((o.log || on_target) && scenario.drive != hmcl::sim::DriveKind::closed_loop) {
    input_error((on_target ? "--target " + o.target_text : std::string("--log")) +
                " needs the closed-loop drive (key 'drive' is open_loop: there is no controller on a link)");
  }
  for (const auto& e : scenario.events) {
    if (e.kind == hmcl::sim::ScenarioEvent::Kind::link_garbage && !(o.log || on_target)) {
      input_error("key '" + e.name + ".set' = 'fault.link_garbage_bytes' needs a link to write on: --log (the " +
                  "host core behind the firmware's link) or --target qemu");
    }
    const bool serial = o.target.kind == hmcl::sim::TargetSpec::Kind::serial;
    if (e.kind == hmcl::sim::ScenarioEvent::Kind::step_load && (serial || !(o.log || on_target))) {
      input_error("key '" + e.name + ".set' = 'fault.step_load_instructions' needs a target with the step-load " +
                  "test hook: --target qemu (the emulated board) or --log (the firmware's application on the host); " +
                  (serial ? "a real board has none" : "without either there is no application to load"));
    }
  }
  if (o.fit) return run_fit(o, scenario);
  // A target runs the float core whatever core_scalar says (docs/firmware.md).
  check_target(o);

  // The plot needs a CSV; without --csv one is written to a scratch folder,
  // as are the scenario's targets for the plot to mark.
  std::optional<std::string> csv = o.csv;
  std::optional<hmcl::sim::ScratchFolder> scratch;
  if (o.plot && (!csv || scenario.targets.any())) {
    scratch.emplace();
    if (!scratch->problem().empty()) {
      std::cerr << "hmcl-sim: error: no scratch folder for the plot's CSV: " << scratch->problem() << "\n";
      return kExitRun;
    }
    if (!csv) csv = scratch->path() + "/run.csv";
  }

  hmcl::sim::RunSummary summary;
  std::optional<hmcl::sim::LockstepReport> target_report;
  std::string failing_run;  // named when a failure could be in one of several runs
  try {
    // The CSV and the log record the main run, but are committed only once
    // every sweep run is done too: a run that fails leaves them as .partial.
    std::optional<hmcl::sim::LinkLogWriter> log;
    if (o.log) log.emplace(*o.log);
    hmcl::sim::OutputFile csv_file(csv);
    const auto run_on_target = [&](const hmcl::sim::Scenario& s, const hmcl::sim::RunOutputs& outputs,
                                   hmcl::sim::LinkLogWriter* run_log, bool keep_report) {
      const auto drive = make_target_drive(o, s, run_log);
      if (!drive) return hmcl::sim::run_scenario(s, outputs);
      const hmcl::sim::RunSummary result = hmcl::sim::run_scenario(s, outputs, *drive);
      if (const auto* report = drive->target_report(); report && keep_report) target_report = *report;
      return result;
    };
    if (!sweep_runs.empty()) failing_run = main_run_name(scenario);
    summary = run_on_target(scenario, {std::nullopt, o.quiet, &csv_file}, log ? &*log : nullptr, true);
    for (std::size_t i = 0; i < sweep_runs.size(); ++i) {
      failing_run = sweep_run_name(scenario, i);
      summary.sweep.push_back(run_on_target(sweep_runs[i], {std::nullopt, true}, nullptr, false));
    }
    failing_run.clear();
    std::string summary_text;
    if (o.summary) {
      nlohmann::json j = summary.to_json();
      j["scenario"] = scenario.name;
      j["seed"] = scenario.seed;
      j["control_period_s"] = scenario.control_period_s;
      if (target_report) j["target"] = hmcl::sim::target_json(o.target_text, *target_report);
      summary_text = j.dump(2) + "\n";
    }
    if (!csv_file.commit()) throw hmcl::sim::RunError("cannot write CSV '" + *csv + "' (disk full?)");
    if (log) log->commit();
    // Last, so that a summary is there only when everything else is whole.
    if (o.summary) hmcl::sim::write_file_atomically(*o.summary, summary_text);
  } catch (const hmcl::sim::CalibrationFailed& e) {
    std::cerr << "hmcl-sim: " << (failing_run.empty() ? "" : failing_run + ": ") << e.what()
              << "\nhmcl-sim: no run was made; the controller keeps its configuration\n";
    return kExitCalibration;
  } catch (const std::exception& e) {  // RunError, LinkError, and any other failure of the run
    std::cerr << "hmcl-sim: run failed" << (failing_run.empty() ? "" : " in " + failing_run) << ": " << e.what()
              << "\n";
    for (const auto& kept : {o.csv, o.log, o.summary}) {
      if (!kept) continue;
      const std::string partial = hmcl::sim::output_destination(*kept).path + ".partial";
      std::error_code ec;
      if (std::filesystem::exists(partial, ec)) std::cerr << "hmcl-sim: what was recorded is kept in " << partial << "\n";
    }
    return kExitRun;
  }
  if (!o.quiet) {
    hmcl::sim::print_summary(scenario, summary);
    if (target_report) hmcl::sim::print_target_report(o.target_text, o.target.kind, *target_report);
  }

  int status = 0;
  if (o.plot) {
    hmcl::sim::PlotRequest plot{*csv, *o.plot, scenario.name, o.quiet, o.summary, std::nullopt};
    if (scenario.targets.any()) {
      plot.targets = scratch->path() + "/targets.json";
      std::ofstream(*plot.targets) << hmcl::sim::targets_object(scenario.targets).dump();
    }
    std::fflush(stdout);  // our lines before the plot's
    if (const auto failed = hmcl::sim::make_plot(plot)) {
      std::cerr << "hmcl-sim: error: the plot could not be made (" << *failed << ")\n";
      status = kExitPlot;
    }
  }
  std::string faulted;  // "the run at 60 bpm (overpressure), ..."
  for_each_run(scenario, summary, [&](const std::string& run, const hmcl::sim::RunSummary& r) {
    if (r.fault_code != 0) {
      faulted += (faulted.empty() ? "" : ", ") + run + " (" + r.fault_list() + ")";
    } else if (r.beats < scenario.summary_beats) {  // the scenario was checked to hold enough, but for stops
      std::cerr << "hmcl-sim: warning: the summary of " << run << " covers " << r.beats
                << " complete beats, fewer than summary_beats = " << scenario.summary_beats
                << ": a stop event ended them\n";
    }
  });
  if (!faulted.empty()) {
    std::cerr << "hmcl-sim: the supervisor latched a fault in " << faulted << ": see fault_code in the summary\n";
    if (status == 0) status = kExitFaulted;
  }
  // The summary printed to a full disk or a closed file is a failed output too.
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::cerr << "hmcl-sim: error: cannot write to standard output (disk full?)\n";
    return kExitRun;
  }
  return status;
}
