// The replay of one log through the core, frame by frame (hmcl-replay,
// docs/formats.md "Logs"): configuration uploads and commands applied as the
// target applied them, each SensorSample stepped and its CSV row compared
// with the ValveCommand the log holds. Private to src/replay/: included by
// replay.cpp only, so its names keep that file's internal linkage.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdio>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "hmcl/calibration/calibration_frame.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/control/control_step.hpp"
#include "hmcl/safety/overrun_watch.hpp"
#include "hmcl/sim/files/output_file.hpp"
#include "hmcl/sim/plant/pressure_channels.hpp"
#include "hmcl/sim/replay/replay.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/units.hpp"

namespace hmcl::sim {
namespace {

namespace sb = telemetry::status_bits;

std::string hex(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%X", v);
  return text;
}

constexpr const char* kCsvHeader =
    "period,sequence,t_s,v_ref_ml,v_lv_estimate_ml,p1_estimate_mmhg,p_lv_gas_estimate_mmhg,p_lv_estimate_mmhg,"
    "p_ao_estimate_mmhg,p_la_estimate_mmhg,g1_code,g2_code,g3_code,g4_code,g5_code,g6_code,g7_code,status,fault_code,"
    "step_cycles,matches_log\n";

const char* board_name(telemetry::BoardId id) {
  switch (id) {
    case telemetry::BoardId::stm32f746g_disco: return "stm32f746g-disco";
    case telemetry::BoardId::qemu_mps2_an500: return "qemu-mps2-an500";
    case telemetry::BoardId::host_simulation: return "host-simulation";
    default: return "unknown";
  }
}


// The replay of one log, frame by frame. Each SensorSample is stepped as it
// comes; its CSV row is finished by the ValveCommand that answers it (or left
// with empty target columns if none does). The CSV is opened at the first
// row, so a log that never reaches a SensorSample leaves no file.
class Replayer {
 public:
  Replayer(const std::string& path, const ReplayOptions& options) : path_(path), options_(options) {
    report_.log = path;
  }

  void frame(const telemetry::Message& message, std::size_t offset) {
    ++report_.frames;
    const FrameAt where{offset};
    if (const auto* hello = message.get_if<telemetry::Hello>()) {
      report_.board = board_name(hello->board_id);
      from_target_ = hello->board_id != telemetry::BoardId::host_simulation;
    } else if (const auto* chunk = message.get_if<telemetry::ConfigChunk>()) {
      config_chunk(*chunk, where);
    } else if (const auto* command = message.get_if<telemetry::Command>()) {
      if (!configured_) cannot_replay(where + ": a Command before any configuration (is the log's start missing?)");
      (void)control::apply_command(state_, configuration_, command->command, command->value);
      ++report_.commands;
    } else if (const auto* sample = message.get_if<telemetry::SensorSample>()) {
      sensor_sample(*sample, message.sequence, offset, where);
    } else if (const auto* got = message.get_if<telemetry::ValveCommand>()) {
      valve_command(*got, message.sequence, where);
    } else if (message.get_if<telemetry::FaultRecord>()) {
      ++report_.fault_records;
    } else if (const auto* calibration = message.get_if<telemetry::CalibrationReport>()) {
      calibration_report(*calibration, where);
    }
  }


  // A frame that did not decode, or a reply missing or out of place. Until
  // the log has proved replayable (its first SensorSample reached) it is
  // only noted, so that a log that cannot be replayed is that (exit 2) with
  // or without --check, and names it as the likely cause.
  void bad_frame(const std::string& what) {
    ++report_.bad_frames;
    if (report_.first_bad_frame.empty()) report_.first_bad_frame = what;
    if (recent_bad_frame_.empty()) recent_bad_frame_ = what;
    if (options_.check && report_.periods != 0) fail(what, ReplayError::Kind::bad_frame);
  }

  void cut_off(const std::string& what) {
    report_.truncated = true;
    bad_frame(what);
  }

  ReplayReport finish(std::size_t bytes, double wall_time_s) {
    report_.bytes = bytes;
    if (report_.periods == 0) {
      cannot_replay(bytes == 0 ? "the log is empty" : "no SensorSample frames: nothing was replayed");
    }
    if (pending_) {
      const auto offset = pending_->offset;
      const bool explained = bad_frame_since_last_exchange();
      end_unanswered_period();
      if (!explained) {
        cut_off("the log ends after the SensorSample at byte " + std::to_string(offset) +
                ", before its ValveCommand: truncated");
      }
    }
    report_.wall_time_s = wall_time_s;
    if (!cycles_.empty()) {
      std::vector<std::uint32_t> sorted = cycles_;
      std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
      report_.step_cycles_median = sorted[sorted.size() / 2];
      report_.step_cycles_max = *std::max_element(cycles_.begin(), cycles_.end());
    }
    // A log cut short replays to rows cut short: left uncommitted, kept as .partial.
    const bool written = !csv_ || (!std::ferror(csv_->get()) && (report_.truncated || csv_->commit()));
    if (!written) fail("cannot write CSV '" + csv_->path() + "' (disk full?)", ReplayError::Kind::output);
    return report_;
  }

 private:
  struct Pending {
    std::uint32_t sequence;
    std::size_t offset;
    control::ValveOutputs<float> out;
  };

  // Stops the replay; the pending row is finished first, so that what is
  // kept as .partial holds whole rows.
  [[noreturn]] void fail(const std::string& message, ReplayError::Kind kind) {
    std::string text = path_ + ": " + message;
    if (csv_) {
      if (pending_) end_unanswered_period();
      // (a FIFO or device is written in place: there is no .partial)
      if (csv_->partial_path() != csv_->path()) text += "\n  the rows replayed so far are kept in " + csv_->partial_path();
    }
    throw ReplayError(kind, text);
  }

  // The log cannot be replayed. A bad frame shortly before (since the last
  // SensorSample or the start of the upload) is the likely cause — a damaged
  // ConfigChunk makes the next one look out of order — so it is named first.
  [[noreturn]] void cannot_replay(const std::string& what) {
    fail(recent_bad_frame_.empty() ? what : recent_bad_frame_ + "; after it the log cannot be replayed: " + what,
         ReplayError::Kind::unreplayable);
  }

  // Whether a bad frame came since the last SensorSample or ValveCommand: a
  // reply missing or out of place is then most likely that frame, already counted.
  bool bad_frame_since_last_exchange() const { return report_.bad_frames != bad_frames_at_last_exchange_; }

  // Names a frame in messages; the text is only made when one is.
  struct FrameAt {
    std::size_t offset;
    friend std::string operator+(const FrameAt& at, const char* text) {
      return "frame at byte " + std::to_string(at.offset) + text;
    }
  };

  // The target's report of a calibration that ended: the replayed core's
  // calibration must have ended the same, bit for bit.
  void calibration_report(const telemetry::CalibrationReport& got, const FrameAt& where) {
    ++report_.calibration_reports;
    const telemetry::CalibrationReport want = calibration::report_frame(state_.calibration.report());
    if (state_.calibration.report().phase != calibration::Phase::idle && wire(got) == wire(want)) return;
    ++report_.mismatches;
    if (report_.first_mismatch.empty()) {
      report_.first_mismatch = where + ": the CalibrationReport (" +
                               calibration_failure_text(calibration::report_from_frame(got)) +
                               ") differs from the core's replay (" +
                               (state_.calibration.report().phase == calibration::Phase::idle
                                    ? std::string("no calibration")
                                    : calibration_failure_text(calibration::report_from_frame(want))) +
                               "), or their offsets and spans differ";
    }
    if (options_.check) fail(report_.first_mismatch, ReplayError::Kind::difference);
  }

  static std::vector<std::uint8_t> wire(const telemetry::CalibrationReport& r) {
    std::array<std::uint8_t, telemetry::kMaxFrameSize> bytes{};
    const auto encoded = telemetry::encode(r, 0, bytes);
    return {bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(encoded.size)};
  }

  void config_chunk(const telemetry::ConfigChunk& chunk, const FrameAt& where) {
    // The firmware refuses such a chunk (rejected_bad_length) and stores nothing; so does the replay. Its
    // `length` is a byte off the wire: trusted, it would copy past the end of `data`.
    if (chunk.length == 0 || chunk.length > telemetry::kConfigChunkDataSize ||
        std::size_t{chunk.offset} + chunk.length > chunk.total_length) {
      bad_frame(where + ": ConfigChunk at offset " + std::to_string(chunk.offset) + " says it holds " +
                std::to_string(chunk.length) + " bytes of a " + std::to_string(chunk.total_length) +
                "-byte configuration; a chunk holds 1 to " + std::to_string(telemetry::kConfigChunkDataSize) +
                ", within the configuration");
      return;
    }
    if (chunk.offset == 0) {
      blob_.clear();
      recent_bad_frame_.clear();
    }
    if (chunk.offset != blob_.size()) {
      cannot_replay(where + ": ConfigChunk at offset " + std::to_string(chunk.offset) + " does not follow the " +
                    std::to_string(blob_.size()) + " configuration bytes before it");
    }
    blob_.insert(blob_.end(), chunk.data.begin(), chunk.data.begin() + chunk.length);
    if (blob_.size() != chunk.total_length) return;
    const auto decoded = config::decode(blob_, configuration_);
    if (!decoded.ok()) {
      std::array<char, 128> text{};
      config::describe(decoded.error, text);
      cannot_replay(where + ": the uploaded configuration does not decode: " + text.data());
    }
    // As the target applies it: the state starts over, the latched faults
    // and the last calibration's report stay (control::reconfigure).
    control::reconfigure(state_, configuration_);
    configured_ = true;
    ++report_.config_uploads;
    report_.config_crc = decoded.crc;
  }

  void sensor_sample(const telemetry::SensorSample& sample, std::uint32_t sequence, std::size_t offset,
                     const FrameAt& where) {
    if (!configured_) cannot_replay(where + ": a SensorSample before any configuration (is the log's start missing?)");
    // The log has proved replayable: --check stops at a bad frame noted before.
    if (options_.check && report_.bad_frames != 0) fail(report_.first_bad_frame, ReplayError::Kind::bad_frame);
    if (pending_) {
      const bool explained = bad_frame_since_last_exchange();
      end_unanswered_period();
      if (!explained) bad_frame(where + ": a SensorSample before the ValveCommand of the previous one");
    }
    io::SensorSample in;
    in.counts = sample.counts;
    in.valid_mask = sample.channel_valid_mask;
    pending_ = Pending{sequence, offset, control::step(state_, configuration_, in)};
    control::take_calibration(state_, configuration_);  // as the target does after the period
    if (options_.csv_path) start_row(sequence);
    ++report_.periods;
    recent_bad_frame_.clear();
    bad_frames_at_last_exchange_ = report_.bad_frames;
  }

  void valve_command(const telemetry::ValveCommand& got, std::uint32_t sequence, const FrameAt& where) {
    if (!pending_) {
      if (!bad_frame_since_last_exchange()) bad_frame(where + ": a ValveCommand that answers no SensorSample");
      bad_frames_at_last_exchange_ = report_.bad_frames;
      return;
    }
    const auto& want = pending_->out;
    // An application in lockstep sets the lockstep bit; the core does not know it is in lockstep.
    // Whether the log's was is the first ValveCommand's to say: a target's and a host
    // run's logs have the bit, host logs written before the host ran the application not.
    if (!lockstep_known_) {
      lockstep_ = (got.status & sb::kLockstep) != 0;
      lockstep_known_ = true;
    }
    // So does overrun: the target's step was late (its application's, not the core's).
    const bool late = (got.status & sb::kOverrun) != 0;
    const auto status =
        static_cast<std::uint16_t>(want.status | (lockstep_ ? sb::kLockstep : 0u) | (late ? sb::kOverrun : 0u));
    bool matches = sequence == pending_->sequence && got.dac_codes == want.dac_codes && got.status == status &&
                   got.fault_code == want.fault_code;
    for (std::size_t v = 0; v < layout::kGasValveCount; ++v) {
      matches = matches && std::bit_cast<std::uint32_t>(got.conductance[v]) ==
                               std::bit_cast<std::uint32_t>(float(want.conductances[int(v)]));
    }
    ++report_.compared;
    if (got.step_cycles != 0) cycles_.push_back(got.step_cycles);
    end_row(&got, matches);
    if (!matches) difference(got, sequence, status);
    pending_.reset();
    // Late steps close together latched the target's overrun fault after this frame.
    control::follow_target_timing(state_, overruns_, late);
    bad_frames_at_last_exchange_ = report_.bad_frames;
    if (!matches && options_.check) fail(report_.first_mismatch, ReplayError::Kind::difference);
  }

  // Counts a ValveCommand that differs; the first is described field by field.
  void difference(const telemetry::ValveCommand& got, std::uint32_t sequence, std::uint16_t status) {
    ++report_.mismatches;
    if (!report_.first_mismatch.empty()) return;
    const auto& want = pending_->out;
    std::ostringstream differences;
    if (sequence != pending_->sequence) differences << " sequence " << sequence << ";";
    for (std::size_t v = 0; v < layout::kGasValveCount; ++v) {
      if (got.dac_codes[v] != want.dac_codes[v]) {
        differences << " g" << v + 1 << " code " << got.dac_codes[v] << " (replayed " << want.dac_codes[v] << ");";
      }
      const auto logged = std::bit_cast<std::uint32_t>(got.conductance[v]);
      const auto replayed = std::bit_cast<std::uint32_t>(float(want.conductances[int(v)]));
      if (logged != replayed) {
        differences << " g" << v + 1 << " conductance bits " << hex(logged) << " (replayed " << hex(replayed) << ");";
      }
    }
    if (got.status != status) differences << " status " << hex(got.status) << " (replayed " << hex(status) << ");";
    if (got.fault_code != want.fault_code) {
      differences << " fault_code " << hex(got.fault_code) << " (replayed " << hex(want.fault_code) << ");";
    }
    report_.first_mismatch = "period " + std::to_string(report_.periods - 1) + " (SensorSample sequence " +
                             std::to_string(pending_->sequence) + " at byte " + std::to_string(pending_->offset) +
                             ") differs from the core's replay:" + differences.str();
    if (!from_target_) {
      report_.first_mismatch +=
          " (a host log replays bit for bit only if it was recorded with the float core: "
          "hmcl-sim --set core_scalar=float --log ...)";
    }
  }

  void start_row(std::uint32_t sequence) {
    if (!csv_) {
      csv_.emplace(options_.csv_path);
      if (csv_->failed()) {
        csv_.reset();
        fail("cannot write CSV '" + *options_.csv_path + "'", ReplayError::Kind::output);
      }
      std::fputs(kCsvHeader, csv_->get());
    }
    const auto& r = state_.report;
    const auto& o = pending_->out;
    const double atmosphere_pa = double(configuration_.bench.atmospheric_pressure_pa);
    auto gauge_mmhg = [&](int channel) {
      return units::pa_to_mmhg(double(r.estimated_pressures_pa[channel]) - atmosphere_pa);
    };
    const double v_ref_ml =
        (o.status & sb::kRunning) ? units::m3_to_ml(double(r.v_ref_m3)) : std::numeric_limits<double>::quiet_NaN();
    std::fprintf(csv_->get(), "%llu,%u,%.6f,%.6g,%.6f,%.5f,%.5f,%.5f,%.5f,%.5f,%u,%u,%u,%u,%u,%u,%u,%u,%u,",
                 static_cast<unsigned long long>(report_.periods), sequence,
                 double(report_.periods) * double(configuration_.control_period_s), v_ref_ml,
                 units::m3_to_ml(double(r.estimate[model::kLvLiquidVolume])), gauge_mmhg(model::kBalancePressure),
                 gauge_mmhg(model::kLvGasPressure), gauge_mmhg(model::kLvPressure), gauge_mmhg(model::kAoPressure),
                 gauge_mmhg(model::kLaPressure), o.dac_codes[0], o.dac_codes[1], o.dac_codes[2], o.dac_codes[3],
                 o.dac_codes[4], o.dac_codes[5], o.dac_codes[6], o.status, o.fault_code);
  }

  // Finishes the pending period's row: the target's step cycles and whether
  // its ValveCommand matched, or empty fields if it sent none.
  void end_row(const telemetry::ValveCommand* got, bool matches = false) {
    if (!csv_) return;
    if (got) {
      std::fprintf(csv_->get(), "%u,%d\n", got->step_cycles, matches ? 1 : 0);
    } else {
      std::fputs(",\n", csv_->get());
    }
  }

  // The pending SensorSample got no ValveCommand: its row ends with the target's columns empty.
  void end_unanswered_period() {
    end_row(nullptr);
    pending_.reset();
  }

  std::string path_;
  ReplayOptions options_;
  std::optional<OutputFile> csv_;  // from the first row on: whole, or kept as .partial
  ReplayReport report_;
  std::vector<std::uint8_t> blob_;
  config::Config configuration_{};
  control::ControlState<float> state_{};
  bool configured_ = false;
  bool from_target_ = false;
  bool lockstep_known_ = false;  // from the first ValveCommand on
  bool lockstep_ = false;
  std::string recent_bad_frame_;  // the first since the last SensorSample or the upload's start
  std::uint64_t bad_frames_at_last_exchange_ = 0;
  std::vector<std::uint32_t> cycles_;
  safety::OverrunWatch overruns_{};  // the target's late steps, from its frames' overrun bit
  std::optional<Pending> pending_;
};

}  // namespace
}  // namespace hmcl::sim
