// hmcl-sim: runs a scenario of the bench and writes what happened.
//   hmcl-sim [--scenario pv|as|svr|hr|as-step|svr-step|normotensive-70|hypertensive-70 | FILE.json] [--set key=value ...]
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
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "command_line.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/sim/drive/link_log.hpp"
#include "hmcl/sim/drive/lockstep_drive.hpp"
#include "hmcl/sim/drive/target_link.hpp"
#include "hmcl/sim/files/output_file.hpp"
#include "hmcl/sim/fit/fit.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

#ifndef HMCL_TOOLS_DIR
#error "HMCL_TOOLS_DIR must name the folder of tools/plot_run.py"
#endif
#ifndef HMCL_DEFAULT_QEMU_IMAGE
#error "HMCL_DEFAULT_QEMU_IMAGE must name the qemu preset's lockstep firmware image"
#endif

extern char** environ;

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitRun = 3;
constexpr int kExitPlot = 4;
constexpr int kExitFaulted = 5;  // the supervisor latched a fault: the bench went to its safe state
constexpr int kExitCalibration = 6;  // the transducer calibration before the run failed: no run

struct Options {
  hmcl::sim::ScenarioRequest request;
  std::optional<std::string> csv, summary, log, plot, image;
  std::optional<hmcl::sim::QemuLink> qemu_link;
  std::optional<hmcl::sim::FitTargets> fit;
  std::optional<std::string> fit_output;
  hmcl::sim::TargetSpec target;
  std::string target_text = "host";
  hmcl::sim::LockstepTimeouts link_timeouts;
  bool quiet = false;
};

const char* kUsage =
    "usage: hmcl-sim [--scenario pv|as|svr|hr|as-step|svr-step|normotensive-70|hypertensive-70 | FILE.json] [--set key=value ...]\n"
    "                [--duration S] [--seed N] [--csv PATH] [--summary PATH] [--log PATH] [--plot PATH]\n"
    "                [--quiet] [--target host|qemu|serial:DEVICE[@BAUD]] [--image PATH]\n"
    "                [--qemu-link semihosting|uart]\n"
    "                [--fit name=value[,name=value...] --fit-output OUT.json]\n"
    "  --fit targets: heart_rate_bpm, co_l_min, map_mmhg, sbp_mmhg, dbp_mmhg, systolic_fraction\n";

// Bad input: exit 2 before any output exists. Only called before the run.
[[noreturn]] void input_error(const std::string& message) {
  std::cerr << "hmcl-sim: error: " << message << "\n";
  std::exit(kExitUsage);
}

[[noreturn]] void usage_error(const std::string& message) {
  std::cerr << "hmcl-sim: error: " << message << "\n" << kUsage;
  std::exit(kExitUsage);
}

double parse_seconds(const std::string& flag, const std::string& text) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !(v > 0.0) || !std::isfinite(v)) {
    usage_error(flag + " expects a positive, finite number of seconds, got '" + text + "'");
  }
  return v;
}

std::uint64_t parse_seed(const std::string& text) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || v > 4294967295ULL) {
    usage_error("--seed expects a whole number 0..4294967295, got '" + text + "'");
  }
  return v;
}

Options parse(int argc, char** argv) {
  Options o;
  hmcl::sim::ArgumentCursor args(argc, argv, usage_error, {"--set"});
  while (args.next()) {
    const std::string& arg = args.arg();
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage << std::flush;
      if (!std::cout) std::cerr << "hmcl-sim: error: cannot write to standard output\n";
      std::exit(std::cout ? 0 : kExitRun);
    } else if (arg == "--scenario") {
      o.request.name = args.value();
    } else if (arg == "--set") {
      o.request.overrides.push_back(args.value());
    } else if (arg == "--duration") {
      o.request.duration_s = parse_seconds(arg, args.value(true));
    } else if (arg == "--seed") {
      o.request.seed = parse_seed(args.value(true));
    } else if (arg == "--csv") {
      o.csv = args.value();
    } else if (arg == "--summary") {
      o.summary = args.value();
    } else if (arg == "--log") {
      o.log = args.value();
    } else if (arg == "--plot") {
      o.plot = args.value();
    } else if (arg == "--target") {
      o.target_text = args.value();
      try {
        o.target = hmcl::sim::parse_target(o.target_text);
      } catch (const std::invalid_argument& e) {
        usage_error(e.what());
      }
    } else if (arg == "--image") {
      o.image = args.value();
    } else if (arg == "--qemu-link") {
      try {
        o.qemu_link = hmcl::sim::parse_qemu_link(args.value());
      } catch (const std::invalid_argument& e) {
        usage_error(e.what());
      }
    } else if (arg == "--fit") {
      try {
        o.fit = hmcl::sim::parse_fit_targets(args.value(true));
      } catch (const std::invalid_argument& e) {
        usage_error(std::string("--fit: ") + e.what());
      }
    } else if (arg == "--fit-output") {
      o.fit_output = args.value();
    } else if (arg == "--quiet") {
      o.quiet = true;
    } else if (args.is_option()) {
      usage_error("unknown option '" + arg + "'");
    } else if (o.request.file) {
      usage_error("more than one scenario file given ('" + *o.request.file + "', '" + arg + "')");
    } else {
      o.request.file = arg;
    }
  }
  if (o.request.file && o.request.name) {
    usage_error("give a scenario file or --scenario NAME, not both ('" + *o.request.file + "', --scenario " +
                *o.request.name + ")");
  }
  if (o.fit && !o.fit_output) usage_error("--fit needs --fit-output OUT.json (where the fitted scenario goes)");
  if (o.fit_output && !o.fit) usage_error("--fit-output names the file --fit writes; give --fit TARGETS");
  if (o.fit) {
    // The fit's trials run on the host; the scenario it writes runs anywhere.
    for (const auto& [flag, given] : {std::pair{"--csv", bool(o.csv)}, std::pair{"--summary", bool(o.summary)},
                                      std::pair{"--log", bool(o.log)}, std::pair{"--plot", bool(o.plot)},
                                      std::pair{"--target", o.target.kind != hmcl::sim::TargetSpec::Kind::host}}) {
      if (given) usage_error(std::string(flag) + " does not go with --fit: run the scenario --fit writes with it");
    }
  }
  if (o.image && o.target.kind != hmcl::sim::TargetSpec::Kind::qemu) {
    usage_error("--image names the firmware for --target qemu; the target is " + o.target_text);
  }
  if (o.qemu_link && o.target.kind != hmcl::sim::TargetSpec::Kind::qemu) {
    usage_error("--qemu-link chooses the link for --target qemu; the target is " + o.target_text);
  }
  return o;
}

// Before the run, so that a long run does not end in an unwritable path, or
// write one output over another or over a file it reads (`inputs`).
void check_outputs(const Options& o, std::vector<hmcl::sim::FileUse> inputs) {
  std::vector<hmcl::sim::FileUse> uses = std::move(inputs);
  for (const auto& [flag, path] : {std::pair{"--csv", &o.csv}, std::pair{"--summary", &o.summary},
                                   std::pair{"--log", &o.log}, std::pair{"--plot", &o.plot},
                                   std::pair{"--fit-output", &o.fit_output}}) {
    if (!*path) continue;
    if (const auto problem = hmcl::sim::output_path_problem(**path)) input_error(std::string(flag) + " " + *problem);
    // Written in place (/dev/null, a FIFO), outputs may share a device.
    if (!hmcl::sim::output_destination(**path).in_place) uses.push_back({flag, hmcl::sim::output_file_names(**path)});
  }
  if (const auto problem = hmcl::sim::shared_file_problem(uses)) input_error(*problem);
}

// Debian's python3-matplotlib lives with /usr/bin/python3, which another
// python3 earlier on PATH (pyenv, venv) may not see; HMCL_PYTHON names
// another (one program: it is not split into words).
std::string python_interpreter() {
  if (const char* env = std::getenv("HMCL_PYTHON"); env && *env) return env;
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

// Runs a program and waits for it: no shell, so a scenario name or a path is
// one argument whatever characters it holds. Its exit status; -1 if it could
// not be started or did not exit.
int run_program(const std::vector<std::string>& command) {
  std::vector<char*> argv;
  for (const auto& word : command) argv.push_back(const_cast<char*>(word.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A private folder for the plot's CSV when --csv is not given; removed with
// whatever is in it (a .partial after a failed run) on every way out of main.
class ScratchFolder {
 public:
  ScratchFolder() {
    std::error_code ec;
    const std::filesystem::path temp = std::filesystem::temp_directory_path(ec);
    if (ec) {
      problem_ = "no folder for temporary files ($TMPDIR): " + ec.message();
      return;
    }
    std::string name = (temp / "hmcl-sim-XXXXXX").string();
    if (::mkdtemp(name.data())) {
      path_ = name;
    } else {
      problem_ = "cannot make a folder in '" + temp.string() + "': " + std::strerror(errno);
    }
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  ~ScratchFolder() {
    std::error_code ignored;
    if (!path_.empty()) std::filesystem::remove_all(path_, ignored);
  }
  const std::string& path() const { return path_; }
  // Why there is no folder; empty if there is one.
  const std::string& problem() const { return problem_; }

 private:
  std::string path_, problem_;
};

// "FAULT at t = 6.050 s: sensor_implausible on p_ao_gas — " before the
// figures of a run the supervisor stopped; empty for one it did not.
std::string fault_mark(const hmcl::sim::RunSummary& r) {
  if (r.fault_code == 0) return "";
  char time[32];
  std::snprintf(time, sizeof time, "%.3f", r.first_fault_s);
  return "FAULT at t = " + std::string(time) + " s: " + r.fault_list() + " — ";
}

void print_summary(const hmcl::sim::Scenario& s, const hmcl::sim::RunSummary& r) {
  if (r.fault_code != 0) {
    std::printf("%sthe valves went to the safe state; the figures below are not of a controlled run\n",
                fault_mark(r).c_str());
  }
  std::printf("scenario %s: %d beats at %.0f bpm (R_AO %.0f, R_sys %.0f dyn·s/cm⁵)\n", s.name.c_str(), r.beats,
              r.hr_bpm, r.r_ao_dyn_s_cm5, r.r_sys_dyn_s_cm5);
  if (r.beats == 0) {
    std::printf("  no complete beat in the summary window: pressures, volumes and flows not measured\n");
  } else {
    std::printf("  P_LV %.1f / %.1f mmHg   P_AO %.1f / %.1f mmHg   P_LA mean %.1f mmHg\n", r.p_lv_max_mmhg,
                r.p_lv_min_mmhg, r.p_ao_max_mmhg, r.p_ao_min_mmhg, r.p_la_mean_mmhg);
    std::printf("  V_LV %.1f / %.1f ml   SV %.1f ml   CO %.2f L/min\n", r.v_lv_max_ml, r.v_lv_min_ml, r.sv_ml,
                r.co_l_min);
    // NaN figures (no valve cycle seen) print as "nan": not measured.
    std::printf("  beat: ejection %.0f ms (systolic %.0f %%)   isovolumic contraction %.0f ms, relaxation %.0f ms\n"
                "  peak aortic flow at %.0f %%, peak P_LV at %.0f %% of ejection   dP/dt %+.0f / %+.0f mmHg/s\n"
                "  means P_LV %.1f, P_AO %.1f (DBP + %.2f·PP), P_LA %.1f mmHg   regurgitation AO %.2f, mitral %.2f ml\n",
                r.ejection_ms, 100.0 * r.systolic_fraction, r.isovolumic_contraction_ms, r.isovolumic_relaxation_ms,
                r.peak_aortic_flow_percent_of_ejection, r.peak_p_lv_percent_of_ejection, r.dp_dt_max_mmhg_s,
                r.dp_dt_min_mmhg_s, r.p_lv_mean_mmhg, r.p_ao_mean_mmhg, r.p_ao_mean_pulse_fraction, r.p_la_mean_mmhg,
                r.aortic_regurgitant_volume_ml, r.mitral_regurgitant_volume_ml);
  }
  if (std::isfinite(r.r_ao_estimate_mean_dyn_s_cm5)) {
    std::printf("  R estimated (mean) / bench: R_AO %.1f / %.1f   R_sys %.0f / %.0f   R_mitral %.1f / %.1f dyn·s/cm⁵\n",
                r.r_ao_estimate_mean_dyn_s_cm5, r.r_ao_dyn_s_cm5, r.r_sys_estimate_mean_dyn_s_cm5, r.r_sys_dyn_s_cm5,
                r.r_mitral_estimate_mean_dyn_s_cm5, r.r_mitral_dyn_s_cm5);
  }
  if (r.calibration) {
    std::string offsets, spans;
    char cell[48];
    for (int ch = 0; ch < hmcl::layout::kPressureChannelCount; ++ch) {
      std::snprintf(cell, sizeof cell, "%s%s %+.2f", ch ? ", " : "", hmcl::sim::kPressureChannelNames[ch],
                    hmcl::units::pa_to_mmhg(r.calibration->offset_pa[ch]));
      offsets += cell;
      std::snprintf(cell, sizeof cell, "%s%s %+.2f", ch ? ", " : "", hmcl::sim::kPressureChannelNames[ch],
                    100.0 * r.calibration->span_error[ch]);
      spans += cell;
    }
    std::printf("  calibration (%.1f s, hold %.1f mmHg): offsets mmHg %s\n"
                "                spans %% %s\n",
                r.calibration->periods * s.control_period_s, hmcl::units::pa_to_mmhg(r.calibration->hold_gauge_pa),
                offsets.c_str(), spans.c_str());
  }
  if (r.model_disagreement_steps > 0) {
    std::printf("  model disagreement in %ld step%s: the estimator relearned the bench's resistances\n",
                r.model_disagreement_steps, r.model_disagreement_steps == 1 ? "" : "s");
  }
  if (r.rejected_samples_per_channel) {
    std::string rejected;  // "p_ao_gas 14000, p_ao 3": the channels with any
    for (std::size_t ch = 0; ch < r.rejected_samples_per_channel->size(); ++ch) {
      if (const auto n = (*r.rejected_samples_per_channel)[ch]; n != 0) {
        rejected += (rejected.empty() ? "" : ", ") + std::string(hmcl::sim::kPressureChannelNames[ch]) + " " +
                    std::to_string(n);
      }
    }
    if (!rejected.empty()) std::printf("  samples the innovation gate rejected: %s\n", rejected.c_str());
  }
  constexpr const char* kTanks[3] = {"LV", "AO", "LA"};
  for (int tank = 0; tank < 3; ++tank) {
    // The simulated bench itself, whatever the controller believed.
    if (r.tank_dry_periods[tank] > 0) {
      std::printf("  BENCH EVENT: the %s tank ran dry (true liquid under 1 ml) in %ld periods\n", kTanks[tank],
                  r.tank_dry_periods[tank]);
    }
    if (r.tank_full_periods[tank] > 0) {
      std::printf("  BENCH EVENT: the %s tank ran full (true gas space under 1 ml) in %ld periods\n", kTanks[tank],
                  r.tank_full_periods[tank]);
    }
  }
  if (std::isfinite(r.first_bench_event_s)) std::printf("  first bench event at t = %.3f s\n", r.first_bench_event_s);
  if (const auto limit = r.authority_limit()) {
    std::printf("  authority limit: %s %.0f %% of the summary beats — %s\n", limit->name, 100.0 * limit->fraction,
                limit->hint);
  }
  if (s.targets.any() && r.beats > 0) {
    std::string line;  // "co_l_min 5 (5.000), map_mmhg 100 (99.96)"
    for (int q = 0; q < hmcl::sim::kFitQuantityCount; ++q) {
      const auto quantity = static_cast<hmcl::sim::FitQuantity>(q);
      if (!s.targets[quantity]) continue;
      char cell[96];
      std::snprintf(cell, sizeof cell, "%s%s %g (%.4g)", line.empty() ? "" : ", ",
                    hmcl::sim::fit_quantity_name(quantity), *s.targets[quantity], hmcl::sim::achieved(r, quantity));
      line += cell;
    }
    std::printf("  targets (this run in brackets): %s\n", line.c_str());
  }
  if (std::isfinite(r.v_lv_tracking_rmse_ml)) {
    std::printf("  V_LV tracking RMSE %.3f ml   estimate RMSE %.3f ml (raw head difference %.1f ml)\n",
                r.v_lv_tracking_rmse_ml, r.v_lv_estimate_rmse_ml, r.v_lv_head_difference_rmse_ml);
  }
  // Below 10x (a target in lockstep) with a decimal: "0x" would say nothing.
  std::printf("  liquid drift %.3g ml   %.1f s simulated in %.2f s (%.*fx real time)\n", r.liquid_volume_drift_ml,
              r.sim_time_s, r.wall_time_s, r.real_time_factor < 10.0 ? 1 : 0, r.real_time_factor);
  for (const auto& w : r.sweep) {
    std::printf("  sweep %5.0f bpm: %s", w.hr_bpm, fault_mark(w).c_str());
    if (w.beats == 0) {
      std::printf("no complete beat\n");
      continue;
    }
    std::printf("SV %5.1f ml  CO %.2f L/min  P_LV %5.1f/%4.1f  P_AO %5.1f/%5.1f mmHg", w.sv_ml, w.co_l_min,
                w.p_lv_max_mmhg, w.p_lv_min_mmhg, w.p_ao_max_mmhg, w.p_ao_min_mmhg);
    if (const auto limit = w.authority_limit()) std::printf("  %s %.0f %%", limit->name, 100.0 * limit->fraction);
    std::printf("\n");
  }
}

std::string environment_or(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value && *value ? std::string(value) : fallback;
}

// HMCL_LINK_TIMEOUT_MS: how long to wait for the target's Hello and for
// each reply (defaults in LockstepTimeouts); for slow machines and tests.
hmcl::sim::LockstepTimeouts link_timeouts() {
  hmcl::sim::LockstepTimeouts timeouts;
  const std::string text = environment_or("HMCL_LINK_TIMEOUT_MS", "");
  if (text.empty()) return timeouts;
  long ms = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), ms);
  if (ec != std::errc() || end != text.data() + text.size() || ms <= 0) {
    usage_error("HMCL_LINK_TIMEOUT_MS must be a positive number of milliseconds, got '" + text + "'");
  }
  timeouts.hello = timeouts.reply = std::chrono::milliseconds(ms);
  return timeouts;
}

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

// Median and worst of the target's per-step instruction (or cycle) counts.
struct StepCycleStatistics {
  std::uint32_t median = 0, worst = 0;
  long worst_period = -1;
};
StepCycleStatistics step_cycle_statistics(std::vector<std::uint32_t> cycles) {
  StepCycleStatistics stats;
  if (cycles.empty()) return stats;
  const auto worst = std::max_element(cycles.begin(), cycles.end());
  stats.worst = *worst;
  stats.worst_period = worst - cycles.begin();
  std::nth_element(cycles.begin(), cycles.begin() + static_cast<std::ptrdiff_t>(cycles.size() / 2), cycles.end());
  stats.median = cycles[cycles.size() / 2];
  return stats;
}

nlohmann::json target_json(const Options& o, const hmcl::sim::LockstepReport& report) {
  const StepCycleStatistics stats = step_cycle_statistics(report.step_cycles);
  nlohmann::json j;
  j["kind"] = o.target_text;
  j["link"] = report.target;
  j["board_id"] = static_cast<int>(report.hello.board_id);
  j["periods"] = report.periods;
  j["periods_differing_from_host_core"] = report.mirror_mismatches;
  j["first_period_differing_from_host_core"] = report.first_mismatch;
  j["step_cycles_median"] = stats.median;
  j["step_cycles_max"] = stats.worst;
  j["step_cycles_max_period"] = stats.worst_period;
  return j;
}

void print_target_report(const Options& o, const hmcl::sim::LockstepReport& report) {
  const StepCycleStatistics stats = step_cycle_statistics(report.step_cycles);
  const char* unit = o.target.kind == hmcl::sim::TargetSpec::Kind::qemu ? "instructions" : "cycles";
  std::printf("  target %s: %ld periods in lockstep; step %s median %u, worst %u (period %ld)\n",
              o.target_text.c_str(), report.periods, unit, stats.median, stats.worst, stats.worst_period);
  if (report.mirror_mismatches == 0) {
    std::printf("  every valve frame equals the host float core's, bit for bit\n");
  } else {
    std::printf("  WARNING: %ld valve frames differ from the host float core's; first at period %ld:%s\n",
                report.mirror_mismatches, report.first_mismatch, report.first_mismatch_detail.c_str());
  }
}

// The files a run reads, which no output may be written over.
std::vector<hmcl::sim::FileUse> inputs_of(const Options& o) {
  const std::string shipped = hmcl::sim::scenario_directory() + "/";
  std::vector<hmcl::sim::FileUse> inputs{
      {"the scenario file", {o.request.file.value_or(shipped + o.request.name.value_or("pv") + ".json")}},
      {"the defaults file", {shipped + "defaults.json"}}};
  if (o.image) inputs.push_back({"the firmware image", {*o.image}});
  return inputs;
}

// A target that cannot be reached for want of a file is bad input: checked
// before anything is written. (A QEMU that is missing, or a target that does
// not answer, is a failed run.)
void check_target(const Options& o) {
  using Kind = hmcl::sim::TargetSpec::Kind;
  if (o.target.kind == Kind::qemu) {
    if (const auto problem = hmcl::sim::qemu_image_problem(*o.image)) input_error(*problem);
  }
  if (o.target.kind == Kind::serial && ::access(o.target.serial_device.c_str(), R_OK | W_OK) != 0) {
    input_error("--target " + o.target_text + ": serial port '" + o.target.serial_device +
                "': " + std::strerror(errno));
  }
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
  std::optional<ScratchFolder> scratch;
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
      if (target_report) j["target"] = target_json(o, *target_report);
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
    print_summary(scenario, summary);
    if (target_report) print_target_report(o, *target_report);
  }

  int status = 0;
  if (o.plot) {
    std::vector<std::string> command{python_interpreter(), HMCL_TOOLS_DIR "/plot_run.py", "--csv=" + *csv,
                                     "--out=" + *o.plot, "--title=" + scenario.name};
    if (o.quiet) command.push_back("--quiet");
    if (o.summary) command.push_back("--summary=" + *o.summary);
    if (scenario.targets.any()) {
      const std::string targets_path = scratch->path() + "/targets.json";
      std::ofstream(targets_path) << hmcl::sim::targets_object(scenario.targets).dump();
      command.push_back("--targets=" + targets_path);
    }
    std::fflush(stdout);  // our lines before the plot's
    if (run_program(command) != 0) {
      std::string shown;
      for (const auto& word : command) shown += (shown.empty() ? "" : " ") + word;
      std::cerr << "hmcl-sim: error: the plot could not be made (" << shown << ")\n";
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
