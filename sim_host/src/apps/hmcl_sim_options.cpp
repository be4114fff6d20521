// hmcl-sim's options read and checked (hmcl_sim_options.hpp).
#include "hmcl_sim_options.hpp"

#include <unistd.h>

#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <utility>

namespace hmcl::sim::hmcl_sim_app {
namespace {

const char* kUsage =
    "usage: hmcl-sim [--scenario pv|as|svr|hr|as-step|svr-step|normotensive-70|hypertensive-70|lab-day | FILE.json] [--set key=value ...]\n"
    "                [--duration S] [--seed N] [--csv PATH] [--summary PATH] [--log PATH] [--plot PATH]\n"
    "                [--quiet] [--target host|qemu|serial:DEVICE[@BAUD]] [--image PATH]\n"
    "                [--qemu-link semihosting|uart]\n"
    "                [--fit name=value[,name=value...] --fit-output OUT.json]\n"
    "  --fit targets: heart_rate_bpm, co_l_min, map_mmhg, sbp_mmhg, dbp_mmhg, systolic_fraction\n";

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

}  // namespace

[[noreturn]] void input_error(const std::string& message) {
  std::cerr << "hmcl-sim: error: " << message << "\n";
  std::exit(kExitUsage);
}

Options parse(int argc, char** argv) {
  Options o;
  ArgumentCursor args(argc, argv, usage_error, {"--set"});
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
        o.target = parse_target(o.target_text);
      } catch (const std::invalid_argument& e) {
        usage_error(e.what());
      }
    } else if (arg == "--image") {
      o.image = args.value();
    } else if (arg == "--qemu-link") {
      try {
        o.qemu_link = parse_qemu_link(args.value());
      } catch (const std::invalid_argument& e) {
        usage_error(e.what());
      }
    } else if (arg == "--fit") {
      try {
        o.fit = parse_fit_targets(args.value(true));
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
                                      std::pair{"--target", o.target.kind != TargetSpec::Kind::host}}) {
      if (given) usage_error(std::string(flag) + " does not go with --fit: run the scenario --fit writes with it");
    }
  }
  if (o.image && o.target.kind != TargetSpec::Kind::qemu) {
    usage_error("--image names the firmware for --target qemu; the target is " + o.target_text);
  }
  if (o.qemu_link && o.target.kind != TargetSpec::Kind::qemu) {
    usage_error("--qemu-link chooses the link for --target qemu; the target is " + o.target_text);
  }
  return o;
}

// Before the run, so that a long run does not end in an unwritable path, or
// write one output over another or over a file it reads (`inputs`).
void check_outputs(const Options& o, std::vector<FileUse> inputs) {
  std::vector<FileUse> uses = std::move(inputs);
  for (const auto& [flag, path] : {std::pair{"--csv", &o.csv}, std::pair{"--summary", &o.summary},
                                   std::pair{"--log", &o.log}, std::pair{"--plot", &o.plot},
                                   std::pair{"--fit-output", &o.fit_output}}) {
    if (!*path) continue;
    if (const auto problem = output_path_problem(**path)) input_error(std::string(flag) + " " + *problem);
    // Written in place (/dev/null, a FIFO), outputs may share a device.
    if (!output_destination(**path).in_place) uses.push_back({flag, output_file_names(**path)});
  }
  if (const auto problem = shared_file_problem(uses)) input_error(*problem);
}

std::string environment_or(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value && *value ? std::string(value) : fallback;
}

// HMCL_LINK_TIMEOUT_MS: how long to wait for the target's Hello and for
// each reply (defaults in LockstepTimeouts); for slow machines and tests.
LockstepTimeouts link_timeouts() {
  LockstepTimeouts timeouts;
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

// The files a run reads, which no output may be written over.
std::vector<FileUse> inputs_of(const Options& o) {
  const std::string shipped = scenario_directory() + "/";
  std::vector<FileUse> inputs{
      {"the scenario file", {o.request.file.value_or(shipped + o.request.name.value_or("pv") + ".json")}},
      {"the defaults file", {shipped + "defaults.json"}}};
  if (o.image) inputs.push_back({"the firmware image", {*o.image}});
  return inputs;
}

// A target that cannot be reached for want of a file is bad input: checked
// before anything is written. (A QEMU that is missing, or a target that does
// not answer, is a failed run.)
void check_target(const Options& o) {
  using Kind = TargetSpec::Kind;
  if (o.target.kind == Kind::qemu) {
    if (const auto problem = qemu_image_problem(*o.image)) input_error(*problem);
  }
  if (o.target.kind == Kind::serial && ::access(o.target.serial_device.c_str(), R_OK | W_OK) != 0) {
    input_error("--target " + o.target_text + ": serial port '" + o.target.serial_device +
                "': " + std::strerror(errno));
  }
}

}  // namespace hmcl::sim::hmcl_sim_app
