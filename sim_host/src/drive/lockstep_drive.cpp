// The lockstep drive (lockstep_drive.hpp): the handshake with a target
// (Hello, the configuration upload, start), each period's sensor frame and
// the ValveCommand that answers it, the mirror core the frames are compared
// with, commands and link garbage from scenario events.
#include "hmcl/sim/drive/lockstep_drive.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdio>
#include <sstream>
#include <vector>

#include "hmcl/calibration/calibration_frame.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/sim/plant/pressure_channels.hpp"
#include "hmcl/sim/scenario/control_config.hpp"

namespace hmcl::sim {
namespace {

using std::chrono::milliseconds;
namespace sb = telemetry::status_bits;

std::string hex(std::uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%X", value);
  return text;
}

std::string describe_blob_error(const config::DecodeError& error) {
  std::array<char, 128> text{};
  const std::size_t n = config::describe(error, text);
  return std::string(text.data(), n);
}

// The mirror's valve frame, as the target's application makes it from the
// core's outputs (firmware/application.hpp): the codes, their conductances
// as f32, the status word with the lockstep bit.
telemetry::ValveCommand expected_frame(const control::ValveOutputs<float>& out) {
  telemetry::ValveCommand frame{};
  frame.dac_codes = out.dac_codes;
  for (int v = 0; v < layout::kGasValveCount; ++v) frame.conductance[static_cast<std::size_t>(v)] = out.conductances[v];
  frame.status = static_cast<std::uint16_t>(out.status | sb::kLockstep);
  frame.fault_code = out.fault_code;
  return frame;
}

// What the plant and the CSV take from the target's valve frame; what the
// controller knew is added by the caller.
DriveStep drive_step_from(const telemetry::ValveCommand& frame) {
  DriveStep d;
  d.drives_valve_codes = true;
  d.dac_codes = frame.dac_codes;
  for (int i = 0; i < layout::kGasValveCount; ++i) d.conductances[i] = double(frame.conductance[static_cast<std::size_t>(i)]);
  d.status = frame.status;
  d.fault_code = frame.fault_code;
  return d;
}

telemetry::SensorSample sensor_frame(const AdcSample& sample) {
  telemetry::SensorSample frame{};
  frame.counts = sample.counts;
  frame.channel_valid_mask = sample.valid_mask;
  return frame;
}

// One encoded frame on the stack (sent every period: no allocation).
struct WireFrame {
  std::array<std::uint8_t, telemetry::kMaxFrameSize> bytes;
  std::size_t size;
  std::span<const std::uint8_t> span() const { return {bytes.data(), size}; }
};

template <telemetry::WireMessage M>
WireFrame wire_bytes(const M& message, std::uint32_t sequence) {
  WireFrame wire;
  wire.size = telemetry::encode(message, sequence, wire.bytes).size;
  return wire;
}

// The chunks of a blob, in order.
std::vector<telemetry::ConfigChunk> chunks_of(const std::vector<std::uint8_t>& blob) {
  std::vector<telemetry::ConfigChunk> chunks;
  for (std::size_t offset = 0; offset < blob.size(); offset += telemetry::kConfigChunkDataSize) {
    chunks.push_back(telemetry::config_chunk_at(blob, offset));
  }
  return chunks;
}

}  // namespace

std::vector<std::uint8_t> configuration_blob(const Scenario& scenario, std::uint16_t* crc) {
  std::vector<std::uint8_t> blob(config::kBlobSize);
  const auto encoded = config::encode(control_config<float>(scenario), blob);
  if (!encoded.ok()) {
    throw ConfigError("", "the scenario's controller configuration does not make a valid configuration blob: " +
                              describe_blob_error(encoded.error));
  }
  if (crc) *crc = encoded.crc;
  return blob;
}

LockstepDrive::LockstepDrive(const Scenario& scenario, std::unique_ptr<ByteLink> link, LinkLogWriter* log,
                             LockstepTimeouts timeouts, ControllerDescription describe_controller)
    : link_(std::move(link)), log_(log), timeouts_(timeouts), describe_controller_(std::move(describe_controller)) {
  report_.target = link_->describe();
  report_.step_cycles.reserve(std::size_t(std::max(0L, scenario.period_count())));
  pending_wire_.reserve(telemetry::kMaxFrameSize);
  blob_ = configuration_blob(scenario, &blob_crc_);
  // The mirror runs the configuration the target will run: the blob, decoded.
  const auto decoded = config::decode(blob_, mirror_config_);
  if (!decoded.ok()) throw ConfigError("", "configuration blob does not decode: " + describe_blob_error(decoded.error));
  control::reset(mirror_state_, mirror_config_);
  wait_for_hello();
  upload_configuration();
}

template <telemetry::WireMessage M>
void LockstepDrive::send(const M& message, std::uint32_t* sequence_out) {
  const std::uint32_t sequence = next_sequence_++;
  const WireFrame wire = wire_bytes(message, sequence);
  try {
    link_->write(wire.span());
  } catch (const LinkError& e) {
    throw LinkError(std::string(e.what()) + " (while sending a " + M::kName + ", sequence " +
                    std::to_string(sequence) + ")");
  }
  if (log_) log_->record(wire.span());
  if (sequence_out) *sequence_out = sequence;
}

std::string LockstepDrive::Awaited::str() const {
  if (period < 0) return std::string(text);
  return "the ValveCommand of period " + std::to_string(period) + " (sample sequence " + std::to_string(sequence) + ")";
}

telemetry::Message LockstepDrive::receive(milliseconds timeout, const Awaited& waiting_for) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    while (unread_position_ < unread_.size()) {
      const std::uint8_t byte = unread_[unread_position_++];
      pending_wire_.push_back(byte);
      const telemetry::StreamEvent event = decoder_.push(byte);
      if (byte == telemetry::kFrameDelimiter || event.kind != telemetry::StreamEventKind::nothing_yet) {
        // (cleared, not swapped out: its capacity serves every frame)
        const std::size_t wire_size = pending_wire_.size();
        if (event.is_error()) {
          pending_wire_.clear();
          if (!hello_seen_) continue;  // a board's boot noise, or the delimiter it starts with
          throw LinkError(std::string("bad frame from the target while waiting for ") + waiting_for.str() + ": " +
                          telemetry::to_string(event.error) + " (" + std::to_string(wire_size) + " bytes)");
        }
        if (!event.has_message()) {
          pending_wire_.clear();
          continue;
        }
        const telemetry::Message& message = decoder_.message();
        if (log_) log_->record(pending_wire_);
        pending_wire_.clear();
        if (const auto* fault = message.get_if<telemetry::FaultRecord>()) {
          throw LinkError(std::string("the target faulted (") + telemetry::to_string(fault->fault_kind) + ", pc " +
                          hex(fault->pc) + ", lr " + hex(fault->lr) + ", cfsr " + hex(fault->cfsr) +
                          ") while waiting for " + waiting_for.str());
        }
        if (message.type == telemetry::MessageType::hello && hello_seen_) {
          throw LinkError("the target restarted (a second Hello) while waiting for " + waiting_for.str());
        }
        if (message.type == telemetry::MessageType::telemetry) {
          ++report_.telemetry_frames;
          continue;
        }

        return message;
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      throw LinkError("no " + waiting_for.str() + " from the target within " + std::to_string(timeout.count()) + " ms (" +
                      report_.target + ")");
    }
    unread_.resize(4096);
    unread_position_ = 0;
    std::size_t n = 0;
    try {
      n = link_->read(unread_, std::chrono::duration_cast<milliseconds>(deadline - now) + milliseconds(1));
    } catch (const LinkError& e) {
      throw LinkError(std::string(e.what()) + " (while waiting for " + waiting_for.str() + ")");
    }
    unread_.resize(n);
  }
}

template <telemetry::WireMessage M>
M LockstepDrive::receive_reply(const Awaited& waiting_for, std::uint32_t* sequence_out) {
  const telemetry::Message message = receive(timeouts_.reply, waiting_for);
  const M* reply = message.get_if<M>();
  if (!reply) {
    throw LinkError(std::string("the target sent a ") + telemetry::to_string(message.type) + " frame (sequence " +
                    std::to_string(message.sequence) + ") while " + waiting_for.str() + " was due");
  }
  if (sequence_out) *sequence_out = message.sequence;
  return *reply;
}

void LockstepDrive::wait_for_hello() {
  const telemetry::Message message = receive(timeouts_.hello, "Hello");
  const auto* hello = message.get_if<telemetry::Hello>();
  if (!hello) {
    throw LinkError(std::string("the target's first frame is a ") + telemetry::to_string(message.type) +
                    ", not a Hello");
  }
  if (hello->protocol_version != telemetry::kProtocolVersion) {
    throw LinkError("the target speaks protocol version " + std::to_string(hello->protocol_version) + ", this host " +
                    std::to_string(telemetry::kProtocolVersion));
  }
  hello_seen_ = true;
  report_.hello = *hello;
}

void LockstepDrive::upload_configuration() {
  for (const telemetry::ConfigChunk& chunk : chunks_of(blob_)) {
    send(chunk);
    const std::string awaited = "the ConfigAck of the chunk at offset " + std::to_string(chunk.offset);
    const auto ack = receive_reply<telemetry::ConfigAck>(awaited);
    const bool last = std::size_t{chunk.offset} + chunk.length == blob_.size();
    const auto expected = last ? telemetry::ConfigResult::applied : telemetry::ConfigResult::chunk_stored;
    if (ack.result != expected) {
      std::string reason = telemetry::to_string(ack.result);
      if (ack.result == telemetry::ConfigResult::rejected_invalid_blob) {
        reason += ": " + describe_blob_error({static_cast<config::BlobError>(ack.blob_error),
                                             static_cast<config::Field>(ack.field), ack.index});
      }
      if (report_.hello.board_id == telemetry::BoardId::host_simulation &&
          ack.result == telemetry::ConfigResult::rejected_invalid_blob) {
        reason += " (a host simulation's double core takes only the blob of its own scenario)";
      }
      throw LinkError("the target refused the configuration (chunk at offset " + std::to_string(chunk.offset) +
                      "): " + reason);
    }
    if (last && ack.config_crc != blob_crc_) {
      throw LinkError("the target applied a configuration with CRC " + hex(ack.config_crc) + ", not the uploaded " +
                      hex(blob_crc_));
    }
  }
}

void LockstepDrive::start_run(long period_index) {
  telemetry::Command start{};
  start.command = telemetry::CommandCode::start;
  send(start);
  const auto ack = receive_reply<telemetry::CommandAck>("the CommandAck of start");
  if (ack.command != telemetry::CommandCode::start || ack.result != telemetry::CommandResult::ok) {
    throw LinkError(std::string("the target refused start after period ") + std::to_string(period_index) + ": " +
                    telemetry::to_string(ack.result));
  }
  if (!describe_controller_) control::apply_command(mirror_state_, mirror_config_, telemetry::CommandCode::start, 0.0f);
}

telemetry::CommandResult LockstepDrive::command(telemetry::CommandCode code, float value) {
  telemetry::Command frame{};
  frame.command = code;
  frame.value = value;
  send(frame);
  const std::string awaited = std::string("the CommandAck of ") + telemetry::to_string(code);
  const auto ack = receive_reply<telemetry::CommandAck>(awaited);
  if (ack.command != code) {
    throw LinkError(std::string("the target acknowledged ") + telemetry::to_string(ack.command) + " instead of " +
                    telemetry::to_string(code));
  }
  if (!describe_controller_) (void)control::apply_command(mirror_state_, mirror_config_, code, value);
  return ack.result;
}

void LockstepDrive::compare_with_mirror(long k, const telemetry::ValveCommand& target,
                                        const control::ValveOutputs<float>& mirror) {
  const telemetry::ValveCommand expected = expected_frame(mirror);
  std::ostringstream difference;
  for (std::size_t v = 0; v < layout::kGasValveCount; ++v) {
    if (target.dac_codes[v] != expected.dac_codes[v]) {
      difference << " g" << v + 1 << " code " << target.dac_codes[v] << " vs " << expected.dac_codes[v] << ";";
    }
    const auto target_bits = std::bit_cast<std::uint32_t>(target.conductance[v]);
    const auto expected_bits = std::bit_cast<std::uint32_t>(expected.conductance[v]);
    if (target_bits != expected_bits) {
      difference << " g" << v + 1 << " conductance bits " << hex(target_bits) << " vs " << hex(expected_bits) << ";";
    }
  }
  // The target may also say config_fallback (it runs its built-in default)
  // and overrun (its step was late: the application's, not the core's).
  if ((target.status & ~(sb::kConfigFallback | sb::kOverrun)) != expected.status) {
    difference << " status " << hex(target.status) << " vs " << hex(expected.status) << ";";
  }
  if (target.fault_code != expected.fault_code) {
    difference << " fault_code " << hex(target.fault_code) << " vs " << hex(expected.fault_code) << ";";
  }
  const std::string text = difference.str();
  if (text.empty()) return;
  if (report_.first_mismatch < 0) {
    report_.first_mismatch = k;
    report_.first_mismatch_detail = "target vs host core:" + text;
  }
  ++report_.mirror_mismatches;
}

void LockstepDrive::compare_calibration_with_mirror(long k) {
  std::string difference;
  if (!expected_calibration_) {
    difference = " the target ended a calibration the host core had not;";
  } else {
    const WireFrame target = wire_bytes(*target_calibration_, 0), expected = wire_bytes(*expected_calibration_, 0);
    if (!std::ranges::equal(target.span(), expected.span())) {
      difference = " CalibrationReport: " + calibration_failure_text(calibration::report_from_frame(*target_calibration_)) +
                   " vs " + calibration_failure_text(calibration::report_from_frame(*expected_calibration_)) +
                   " (or their offsets and spans differ);";
    }
  }
  if (difference.empty()) return;
  if (report_.first_mismatch < 0) {
    report_.first_mismatch = k;
    report_.first_mismatch_detail = "target vs host core:" + difference;
  }
  ++report_.mirror_mismatches;
}

std::optional<calibration::CalibrationReport<double>> LockstepDrive::calibration_report() const {
  if (!target_calibration_) return std::nullopt;
  // With a mirror, its report: the target's frame was compared with it (a
  // difference is a mismatch), and it has what the frame leaves out.
  if (!describe_controller_) return report_in_double(mirror_state_.calibration.report());
  return calibration::report_from_frame(*target_calibration_);
}

bool LockstepDrive::inject_link_garbage(std::size_t bytes) {
  std::vector<std::uint8_t> noise(bytes + 1, telemetry::kFrameDelimiter);
  std::uint32_t x = 0x9E3779B9u ^ static_cast<std::uint32_t>(report_.garbage_bytes_sent + 1);  // xorshift32
  for (std::size_t i = 0; i < bytes; ++i) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    noise[i] = static_cast<std::uint8_t>(x);
  }
  try {
    link_->write(noise);
  } catch (const LinkError& e) {
    throw LinkError(std::string(e.what()) + " (while sending " + std::to_string(bytes) + " bytes of link garbage)");
  }
  report_.garbage_bytes_sent += static_cast<long>(bytes);
  return true;
}

DriveStep LockstepDrive::step(long k, const AdcSample& sample) {
  std::uint32_t sample_sequence = 0;
  send(sensor_frame(sample), &sample_sequence);
  std::uint32_t reply_sequence = 0;
  const auto frame = receive_reply<telemetry::ValveCommand>(Awaited::valve_command(k, sample_sequence), &reply_sequence);
  if (reply_sequence != sample_sequence) {
    throw LinkError("the ValveCommand of period " + std::to_string(k) + " has the wrong sequence: expected " +
                    std::to_string(sample_sequence) + " (the SensorSample's), got " + std::to_string(reply_sequence));
  }
  report_.step_cycles.push_back(frame.step_cycles);
  ++report_.periods;
  DriveStep d = drive_step_from(frame);
  if (describe_controller_) {
    describe_controller_(d);
  } else {
    io::SensorSample in;
    in.counts = sample.counts;
    in.valid_mask = sample.valid_mask;
    const bool mirror_was_calibrating = mirror_state_.calibration.active();
    const auto mirror = control::step(mirror_state_, mirror_config_, in);
    compare_with_mirror(k, frame, mirror);
    // Late steps latch on the target after its frame; the mirror follows.
    control::follow_target_timing(mirror_state_, mirror_overruns_, (frame.status & sb::kOverrun) != 0);
    if (mirror_was_calibrating && !mirror_state_.calibration.active()) {
      expected_calibration_ = calibration::report_frame(mirror_state_.calibration.report());
      control::take_calibration(mirror_state_, mirror_config_);
    }
    describe_core_step(d, mirror_state_, mirror_config_);
  }
  // A calibration that ended in this period: its report follows the
  // ValveCommand (the target sends it after the period's frames).
  const bool calibrating = (frame.status & sb::kCalibrating) != 0;
  if (target_was_calibrating_ && !calibrating) {
    target_calibration_ = receive_reply<telemetry::CalibrationReport>("the CalibrationReport of period " +
                                                                     std::to_string(k));
    if (!describe_controller_) compare_calibration_with_mirror(k);
  }
  target_was_calibrating_ = calibrating;
  if (k == 0) start_run(k);  // the EKF has started on this first sample; now the run can
  return d;
}

}  // namespace hmcl::sim
