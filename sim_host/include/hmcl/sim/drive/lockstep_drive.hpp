// Firmware in the loop: a sim::Drive whose controller is a target running
// the firmware (under QEMU, or a board on a serial port), in lockstep with
// the plant over the serial protocol (docs/formats.md, "Lockstep").
//
// At construction: wait for the target's Hello, upload the scenario's
// configuration (sim::control_config<float>, as a config blob in ConfigChunk
// frames, each acknowledged), check it was applied. Then each period: send
// the sensor frame (the ADC counts of the sim's sensor model), wait for the
// ValveCommand that echoes its sequence number, hand its DAC codes to the
// plant. After the first period (the core's EKF starts on the first sample
// and only then takes `start`) send `start` and wait for its ack.
//
// The protocol carries only the valve frame each period, so what the CSV and
// the summary need from inside the controller (estimate, V_ref, beat) comes
// from a copy of the same core on the host, fed the same frames: the mirror.
// Its valve frames are compared with the target's, bit for bit, every period;
// the report says how many differed and the first. A caller that can see
// inside the target (an application in the same process) describes the
// controller itself instead, and there is no mirror.
//
// Everything that goes wrong is a LinkError naming the period: no Hello in
// time, a frame that fails to decode (CRC, COBS, length...), a reply with
// the wrong sequence, a refused chunk or command, a fault record, the target
// going silent or away. Nothing here waits without a timeout.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hmcl/control/control_step.hpp"
#include "hmcl/safety/overrun_watch.hpp"
#include "hmcl/sim/drive/drive.hpp"
#include "hmcl/sim/drive/link_log.hpp"
#include "hmcl/sim/drive/target_link.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/telemetry/stream_decoder.hpp"

namespace hmcl::sim {

struct LockstepTimeouts {
  std::chrono::milliseconds hello{10'000};  // QEMU boots in well under a second
  std::chrono::milliseconds reply{5'000};   // one ack or valve frame
};

struct LockstepReport {
  std::string target;  // ByteLink::describe()
  telemetry::Hello hello{};
  long periods = 0;
  long mirror_mismatches = 0;   // periods whose valve frame differs from the host core's
  long first_mismatch = -1;     // period index, -1 if none
  std::string first_mismatch_detail;
  long telemetry_frames = 0;
  long garbage_bytes_sent = 0;  // fault.link_garbage_bytes
  std::vector<std::uint32_t> step_cycles;  // ValveCommand.step_cycles, one per period
};

class LockstepDrive final : public Drive {
 public:
  // Adds to a period's DriveStep (the target's valve frame) what the
  // controller knew after the step: describe_core_step on its state.
  using ControllerDescription = std::function<void(DriveStep&)>;

  // Without `describe_controller`, the mirror describes the controller.
  LockstepDrive(const Scenario& scenario, std::unique_ptr<ByteLink> link, LinkLogWriter* log,
                LockstepTimeouts timeouts = {}, ControllerDescription describe_controller = {});
  DriveStep step(long period_index, const AdcSample& sample) override;
  // A scenario event's command: sent as a Command frame, its CommandAck
  // awaited; the mirror takes it too. Returns the target's answer.
  telemetry::CommandResult command(telemetry::CommandCode code, float value) override;
  const LockstepReport* target_report() const override { return &report_; }
  // Noise, then a frame delimiter, so that the next frame arrives whole:
  // the target must drop it as frame errors and act on none of it. Not in
  // the log (it is no frame).
  bool inject_link_garbage(std::size_t bytes) override;
  // The target's last calibration: the mirror's report when there is a
  // mirror (the target's frame equals it bit for bit, or the run says it
  // differs), else what the target's CalibrationReport frame says.
  std::optional<calibration::CalibrationReport<double>> calibration_report() const override;

 private:
  void compare_calibration_with_mirror(long k);
  void wait_for_hello();
  void upload_configuration();
  void start_run(long period_index);
  template <telemetry::WireMessage M>
  void send(const M& message, std::uint32_t* sequence_out = nullptr);
  // The next intact frame from the target; throws on any frame error (after
  // the Hello), on a fault record, on a restart and when `timeout` passes.
  // What a receive waits for, for its error messages: a text, or a period's
  // ValveCommand, whose text is only built if one is needed (not every period).
  struct Awaited {
    Awaited(const char* what) : text(what) {}
    Awaited(const std::string& what) : text(what) {}
    static Awaited valve_command(long period, std::uint32_t sequence) {
      Awaited a("");
      a.period = period;
      a.sequence = sequence;
      return a;
    }
    std::string str() const;
    std::string_view text;
    long period = -1;
    std::uint32_t sequence = 0;
  };
  telemetry::Message receive(std::chrono::milliseconds timeout, const Awaited& waiting_for);
  template <telemetry::WireMessage M>
  M receive_reply(const Awaited& waiting_for, std::uint32_t* sequence_out = nullptr);
  void compare_with_mirror(long period_index, const telemetry::ValveCommand& target,
                           const control::ValveOutputs<float>& mirror);

  std::unique_ptr<ByteLink> link_;
  LinkLogWriter* log_;
  LockstepTimeouts timeouts_;
  ControllerDescription describe_controller_;
  std::vector<std::uint8_t> blob_;
  std::uint16_t blob_crc_ = 0;
  control::ControlConfig<float> mirror_config_{};
  control::ControlState<float> mirror_state_{};
  safety::OverrunWatch mirror_overruns_{};  // the target's late steps, from its frames' overrun bit
  std::optional<telemetry::CalibrationReport> target_calibration_;    // the last the target sent
  std::optional<telemetry::CalibrationReport> expected_calibration_;  // the mirror's, when it ended
  bool target_was_calibrating_ = false;  // the last ValveCommand's status said calibrating
  telemetry::StreamDecoder decoder_{};
  std::vector<std::uint8_t> pending_wire_;  // bytes of the frame being received, for the log
  std::vector<std::uint8_t> unread_;        // received but not yet decoded
  std::size_t unread_position_ = 0;
  bool hello_seen_ = false;
  std::uint32_t next_sequence_ = 0;
  LockstepReport report_;
};

// --target host with --log: the firmware's Application (firmware/application.hpp)
// in lockstep on the host fakes, in this process, with the core in the
// scenario's scalar type, driven as QEMU is: the log holds the frames the
// application sends (its Hello says board host_simulation; every
// ValveCommand has the lockstep bit; step_cycles 0). The double core takes
// only the blob of its own configuration (configuration_blob()) and keeps
// its double numbers. The CSV and the summary are those of the run without
// --log.
std::unique_ptr<Drive> make_logged_host_drive(const Scenario& scenario, LinkLogWriter& log);

// That drive's far end alone: the Application with the scenario's core, as
// a ByteLink that answers at once (for tests of what it takes and refuses).
std::unique_ptr<ByteLink> make_in_process_target(const Scenario& scenario);

// The scenario's configuration as a blob (what both drives upload or log).
// Throws ConfigError if the configuration does not make a valid blob.
std::vector<std::uint8_t> configuration_blob(const Scenario& scenario, std::uint16_t* crc = nullptr);

}  // namespace hmcl::sim
