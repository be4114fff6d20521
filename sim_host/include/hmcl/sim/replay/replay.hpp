// hmcl-replay: a link log (hmcl-sim --log, or frames recorded from a board)
// replayed through the same core the firmware runs (control::step<float>):
// the configuration from its ConfigChunks, each Command as it came, each
// SensorSample stepped, and — with `check` — each ValveCommand compared bit
// for bit (DAC codes, conductance bits, status, fault code) with what the
// core computed for the sample of the same sequence number.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace hmcl::sim {

struct ReplayOptions {
  bool check = false;                   // stop at the first difference or bad frame
  std::optional<std::string> csv_path;  // one row per replayed period
  // Decode the frames on a second thread, up to a thousand frames ahead of
  // the control steps (the same frames, reports and errors as on one
  // thread; on a machine with one core everything runs on the caller's).
  // Off by default: on the 2-core CI machine, shared, it is slower
  // (docs/performance.md, "Host: replay").
  bool pipelined = false;
};

struct ReplayReport {
  std::string log;
  std::uint64_t bytes = 0;
  std::uint64_t frames = 0;          // decoded
  std::uint64_t bad_frames = 0;      // did not decode (CRC, COBS, length, ...), or a reply missing or out of place
  std::string first_bad_frame;       // what and where, empty if none
  bool truncated = false;            // the log ends inside a frame or a period: the CSV is kept as .partial
  std::string board;                 // from the Hello frame
  std::uint16_t config_crc = 0;      // of the configuration replayed
  std::uint64_t config_uploads = 0;
  std::uint64_t commands = 0;
  std::uint64_t periods = 0;         // SensorSamples stepped
  std::uint64_t compared = 0;        // ValveCommands compared
  std::uint64_t mismatches = 0;
  std::string first_mismatch;        // names the period, sequence, byte offset and fields
  std::uint64_t fault_records = 0;
  std::uint64_t calibration_reports = 0;  // compared with the replayed core's (a difference is a mismatch)
  std::uint32_t step_cycles_median = 0, step_cycles_max = 0;  // as the target measured them (0 for host logs)
  double wall_time_s = 0.0;

  bool ok() const { return bad_frames == 0 && mismatches == 0; }
  nlohmann::json to_json() const;
};

// Thrown when the replay cannot be done or stops short:
// * `unreplayable` — the log cannot be replayed at all (unreadable, no
//   SensorSample, no configuration before the first one, a configuration
//   that cannot be assembled or does not decode), with or without `check`;
//   the first bad frame before it, if any, is named as its cause;
// * `bad_frame`, `difference` — with `check`, at the first bad frame or
//   difference in a log that has proved replayable (configured, its first
//   SensorSample reached);
// * `output` — the CSV could not be written.
// The CSV rows replayed so far, if any, are kept as <csv>.partial (the
// message says so); a replay that never reached a SensorSample writes none.
class ReplayError : public std::runtime_error {
 public:
  enum class Kind { unreplayable, bad_frame, difference, output };
  ReplayError(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

ReplayReport replay_log(const std::string& path, const ReplayOptions& options);
// The same for a log already in memory; `name` stands for its path in the
// report and the messages.
ReplayReport replay_bytes(std::span<const std::uint8_t> log, const std::string& name, const ReplayOptions& options);

// The report on stdout for a person: what was replayed, what differed.
void print_report(const ReplayReport& report);

}  // namespace hmcl::sim
