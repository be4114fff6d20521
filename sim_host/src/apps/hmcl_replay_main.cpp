// hmcl-replay: replays a link log through the float core the firmware runs.
//   hmcl-replay LOG [--check] [--csv PATH] [--summary PATH] [--quiet] [--pipelined]
// LOG is what hmcl-sim --log wrote, or the frames a board sent and received
// recorded raw from its UART (docs/formats.md, "Logs"). --csv: one row per
// period with the replayed estimate and commands; --summary: the report as
// JSON. --check: stop at the first frame that does not decode or the first
// ValveCommand that is not, bit for bit, what the core computes.
// Exit codes (docs/formats.md, "Replay"): 0 every frame decoded and every
// ValveCommand matched; 1 a bad frame, a cut-off end or a difference in a log
// that replays (the message names the period, the sequence number and the
// byte offset; the CSV of a log cut off, or of a replay --check stopped, is
// kept as .partial); 2 bad usage, or a log that cannot be replayed (nothing
// named as complete is written); 4 an output could not be written.
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "command_line.hpp"
#include "hmcl/sim/replay/replay.hpp"

namespace {

constexpr int kExitDifferent = 1;
constexpr int kExitUsage = 2;
constexpr int kExitWrite = 4;

const char* kUsage = "usage: hmcl-replay LOG [--check] [--csv PATH] [--summary PATH] [--quiet] [--pipelined]\n";

[[noreturn]] void usage_error(const std::string& message) {
  std::cerr << "hmcl-replay: error: " << message << "\n" << kUsage;
  std::exit(kExitUsage);
}

struct Options {
  std::optional<std::string> log, summary;
  hmcl::sim::ReplayOptions replay;
  bool quiet = false;
};

// Every output must be writable and no file may be two of them, or the log
// itself, before anything is written.
void check_files(const Options& o) {
  using hmcl::sim::FileUse;
  std::vector<FileUse> uses{{"the log", {*o.log}}};
  if (o.replay.csv_path) uses.push_back({"--csv", hmcl::sim::output_file_names(*o.replay.csv_path)});
  if (o.summary) uses.push_back({"--summary", hmcl::sim::output_file_names(*o.summary)});
  for (std::size_t i = 1; i < uses.size(); ++i) {
    if (const auto problem = hmcl::sim::output_path_problem(uses[i].paths.front())) {
      usage_error(uses[i].option + " " + *problem);
    }
  }
  if (const auto problem = hmcl::sim::shared_file_problem(uses)) usage_error(*problem);
}

Options parse(int argc, char** argv) {
  Options o;
  hmcl::sim::ArgumentCursor args(argc, argv, usage_error);
  while (args.next()) {
    const std::string& arg = args.arg();
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(std::fflush(stdout) == 0 ? 0 : kExitWrite);
    } else if (arg == "--check") {
      o.replay.check = true;
    } else if (arg == "--csv") {
      o.replay.csv_path = args.value();
    } else if (arg == "--summary") {
      o.summary = args.value();
    } else if (arg == "--quiet") {
      o.quiet = true;
    } else if (arg == "--pipelined") {
      o.replay.pipelined = true;
    } else if (args.is_option()) {
      usage_error("unknown option '" + arg + "'");
    } else if (o.log) {
      usage_error("more than one log given ('" + *o.log + "', '" + arg + "')");
    } else {
      o.log = arg;
    }
  }
  if (!o.log) usage_error("no log given");
  check_files(o);
  return o;
}

int exit_code(hmcl::sim::ReplayError::Kind kind) {
  using Kind = hmcl::sim::ReplayError::Kind;
  switch (kind) {
    case Kind::unreplayable: return kExitUsage;
    case Kind::output: return kExitWrite;
    case Kind::bad_frame:
    case Kind::difference: return kExitDifferent;
  }
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  hmcl::sim::ReplayReport report;
  try {
    report = hmcl::sim::replay_log(*o.log, o.replay);
  } catch (const hmcl::sim::ReplayError& e) {
    std::cerr << "hmcl-replay: " << e.what() << "\n";
    return exit_code(e.kind());
  }
  if (o.summary) {
    try {
      hmcl::sim::write_file_atomically(*o.summary, report.to_json().dump(2) + "\n");
    } catch (const std::runtime_error& e) {
      std::cerr << "hmcl-replay: error: " << e.what() << "\n";
      return kExitWrite;
    }
  }
  if (!o.quiet) hmcl::sim::print_report(report);
  int status = 0;
  if (!report.ok()) {
    if (o.quiet) {
      const std::string& first = report.first_bad_frame.empty() ? report.first_mismatch : report.first_bad_frame;
      std::cerr << "hmcl-replay: " << report.log << ": " << first << "\n";
    }
    if (report.truncated && o.replay.csv_path) {
      std::cerr << "hmcl-replay: the log is cut off: its rows are kept in " << *o.replay.csv_path << ".partial\n";
    }
    status = kExitDifferent;
  }
  // A report that did not reach its reader (a full disk, a closed pipe) is an error too.
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::cerr << "hmcl-replay: error: cannot write the report to standard output\n";
    return kExitWrite;
  }
  return status;
}
