#include "hmcl/sim/lockstep_drive.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdio>
#include <sstream>

#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/sim/control_config.hpp"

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

DriveStep drive_step_from(const telemetry::ValveCommand& frame, const control::ControlState<float>& mirror,
                          const control::ControlConfig<float>& mirror_config) {
  DriveStep d;
  d.drives_valve_codes = true;
  d.dac_codes = frame.dac_codes;
  for (int i = 0; i < layout::kGasValveCount; ++i) d.conductances[i] = double(frame.conductance[static_cast<std::size_t>(i)]);
  d.status = frame.status;
  d.fault_code = frame.fault_code;
  describe_core_step(d, mirror, mirror_config);
  return d;
}

telemetry::SensorSample sensor_frame(const AdcSample& sample) {
  telemetry::SensorSample frame{};
  frame.counts = sample.counts;
  frame.channel_valid_mask = sample.valid_mask;
  return frame;
}

template <telemetry::WireMessage M>
std::vector<std::uint8_t> wire_bytes(const M& message, std::uint32_t sequence) {
  std::array<std::uint8_t, telemetry::kMaxFrameSize> wire{};
  const auto encoded = telemetry::encode(message, sequence, wire);
  return {wire.begin(), wire.begin() + static_cast<std::ptrdiff_t>(encoded.size)};
}

// The chunks of a blob, in order.
std::vector<telemetry::ConfigChunk> chunks_of(const std::vector<std::uint8_t>& blob) {
  std::vector<telemetry::ConfigChunk> chunks;
  for (std::size_t offset = 0; offset < blob.size(); offset += telemetry::kConfigChunkDataSize) {
    telemetry::ConfigChunk chunk{};
    chunk.total_length = static_cast<std::uint16_t>(blob.size());
    chunk.offset = static_cast<std::uint16_t>(offset);
    chunk.length = static_cast<std::uint8_t>(std::min(telemetry::kConfigChunkDataSize, blob.size() - offset));
    std::copy_n(blob.begin() + static_cast<std::ptrdiff_t>(offset), chunk.length, chunk.data.begin());
    chunks.push_back(chunk);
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
                             LockstepTimeouts timeouts)
    : link_(std::move(link)), log_(log), timeouts_(timeouts) {
  report_.target = link_->describe();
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
  const auto wire = wire_bytes(message, sequence);
  link_->write(wire);
  if (log_) log_->record(wire);
  if (sequence_out) *sequence_out = sequence;
}

telemetry::Message LockstepDrive::receive(milliseconds timeout, const std::string& waiting_for) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    while (unread_position_ < unread_.size()) {
      const std::uint8_t byte = unread_[unread_position_++];
      pending_wire_.push_back(byte);
      const telemetry::StreamEvent event = decoder_.push(byte);
      if (byte == telemetry::kFrameDelimiter || event.kind != telemetry::StreamEventKind::nothing_yet) {
        std::vector<std::uint8_t> wire;
        wire.swap(pending_wire_);
        if (event.is_error()) {
          if (!hello_seen_) continue;  // a board's boot noise, or the delimiter it starts with
          throw LinkError(std::string("bad frame from the target while waiting for ") + waiting_for + ": " +
                          telemetry::to_string(event.error) + " (" + std::to_string(wire.size()) + " bytes)");
        }
        if (!event.has_message()) continue;
        const telemetry::Message& message = decoder_.message();
        if (log_) log_->record(wire);
        if (const auto* fault = message.get_if<telemetry::FaultRecord>()) {
          throw LinkError(std::string("the target faulted (") + telemetry::to_string(fault->fault_kind) + ", pc " +
                          hex(fault->pc) + ", lr " + hex(fault->lr) + ", cfsr " + hex(fault->cfsr) +
                          ") while waiting for " + waiting_for);
        }
        if (message.type == telemetry::MessageType::hello && hello_seen_) {
          throw LinkError("the target restarted (a second Hello) while waiting for " + waiting_for);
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
      throw LinkError("no " + waiting_for + " from the target within " + std::to_string(timeout.count()) + " ms (" +
                      report_.target + ")");
    }
    unread_.resize(4096);
    unread_position_ = 0;
    std::size_t n = 0;
    try {
      n = link_->read(unread_, std::chrono::duration_cast<milliseconds>(deadline - now) + milliseconds(1));
    } catch (const LinkError& e) {
      throw LinkError(std::string(e.what()) + " (while waiting for " + waiting_for + ")");
    }
    unread_.resize(n);
  }
}

template <telemetry::WireMessage M>
M LockstepDrive::receive_reply(const std::string& waiting_for, std::uint32_t* sequence_out) {
  const telemetry::Message message = receive(timeouts_.reply, waiting_for);
  const M* reply = message.get_if<M>();
  if (!reply) {
    throw LinkError(std::string("the target sent a ") + telemetry::to_string(message.type) + " frame (sequence " +
                    std::to_string(message.sequence) + ") while " + waiting_for + " was due");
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
    const auto ack = receive_reply<telemetry::ConfigAck>("the ConfigAck of the chunk at offset " +
                                                         std::to_string(chunk.offset));
    const bool last = std::size_t{chunk.offset} + chunk.length == blob_.size();
    const auto expected = last ? telemetry::ConfigResult::applied : telemetry::ConfigResult::chunk_stored;
    if (ack.result != expected) {
      std::string reason = telemetry::to_string(ack.result);
      if (ack.result == telemetry::ConfigResult::rejected_invalid_blob) {
        reason += ": " + describe_blob_error({static_cast<config::BlobError>(ack.blob_error),
                                             static_cast<config::Field>(ack.field), ack.index});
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
  control::apply_command(mirror_state_, mirror_config_, telemetry::CommandCode::start, 0.0f);
}

telemetry::CommandResult LockstepDrive::command(telemetry::CommandCode code, float value) {
  telemetry::Command frame{};
  frame.command = code;
  frame.value = value;
  send(frame);
  const auto ack = receive_reply<telemetry::CommandAck>(std::string("the CommandAck of ") + telemetry::to_string(code));
  if (ack.command != code) {
    throw LinkError(std::string("the target acknowledged ") + telemetry::to_string(ack.command) + " instead of " +
                    telemetry::to_string(code));
  }
  (void)control::apply_command(mirror_state_, mirror_config_, code, value);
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
  // The target may also say config_fallback (it runs its built-in default).
  if ((target.status & ~sb::kConfigFallback) != expected.status) {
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

DriveStep LockstepDrive::step(long k, const AdcSample& sample) {
  std::uint32_t sample_sequence = 0;
  send(sensor_frame(sample), &sample_sequence);
  std::uint32_t reply_sequence = 0;
  const auto frame = receive_reply<telemetry::ValveCommand>(
      "the ValveCommand of period " + std::to_string(k) + " (sample sequence " + std::to_string(sample_sequence) + ")",
      &reply_sequence);
  if (reply_sequence != sample_sequence) {
    throw LinkError("the ValveCommand of period " + std::to_string(k) + " has the wrong sequence: expected " +
                    std::to_string(sample_sequence) + " (the SensorSample's), got " + std::to_string(reply_sequence));
  }
  io::SensorSample in;
  in.counts = sample.counts;
  in.valid_mask = sample.valid_mask;
  const auto mirror = control::step(mirror_state_, mirror_config_, in);
  compare_with_mirror(k, frame, mirror);
  report_.step_cycles.push_back(frame.step_cycles);
  ++report_.periods;
  DriveStep d = drive_step_from(frame, mirror_state_, mirror_config_);
  if (k == 0) start_run(k);  // the EKF has started on this first sample; now the run can
  return d;
}

// ----------------------------------------------------------------- --target host --log

namespace {

class LoggedHostDrive final : public Drive {
 public:
  LoggedHostDrive(const Scenario& scenario, LinkLogWriter& log) : inner_(make_closed_loop_drive(scenario)), log_(log) {
    std::uint16_t crc = 0;
    const auto blob = configuration_blob(scenario, &crc);
    telemetry::Hello hello{};
    hello.firmware_version = telemetry::make_firmware_version(HMCL_VERSION_MAJOR, HMCL_VERSION_MINOR, HMCL_VERSION_PATCH);
    hello.config_crc = crc;
    hello.board_id = telemetry::BoardId::host_simulation;
    log_.record(hello, target_sequence_++);
    for (const telemetry::ConfigChunk& chunk : chunks_of(blob)) {
      log_.record(chunk, host_sequence_++);
      telemetry::ConfigAck ack{};
      const std::size_t end = std::size_t{chunk.offset} + chunk.length;
      ack.result = end == blob.size() ? telemetry::ConfigResult::applied : telemetry::ConfigResult::chunk_stored;
      ack.next_offset = static_cast<std::uint16_t>(end == blob.size() ? 0 : end);
      ack.config_crc = crc;
      log_.record(ack, target_sequence_++);
    }
  }

  DriveStep step(long k, const AdcSample& sample) override {
    const std::uint32_t sample_sequence = host_sequence_++;
    log_.record(sensor_frame(sample), sample_sequence);
    DriveStep d = inner_->step(k, sample);
    telemetry::ValveCommand frame{};
    frame.dac_codes = d.dac_codes;
    for (int v = 0; v < layout::kGasValveCount; ++v) frame.conductance[static_cast<std::size_t>(v)] = float(d.conductances[v]);
    frame.status = static_cast<std::uint16_t>(d.status);
    frame.fault_code = static_cast<std::uint16_t>(d.fault_code);
    log_.record(frame, sample_sequence);  // echoes the sample, as a lockstep target does
    if (k == 0) {  // the closed-loop drive starts the run after its first step
      telemetry::Command start{};
      start.command = telemetry::CommandCode::start;
      log_.record(start, host_sequence_++);
      telemetry::CommandAck ack{};
      ack.command = telemetry::CommandCode::start;
      ack.result = telemetry::CommandResult::ok;
      ack.value = 1.0f;  // what control::apply_command answers to start
      log_.record(ack, target_sequence_++);
    }
    return d;
  }

  telemetry::CommandResult command(telemetry::CommandCode code, float value) override {
    telemetry::Command frame{};
    frame.command = code;
    frame.value = value;
    log_.record(frame, host_sequence_++);
    const telemetry::CommandResult result = inner_->command(code, value);
    telemetry::CommandAck ack{};
    ack.command = code;
    ack.result = result;
    ack.value = value;  // the core's value in effect is not visible through Drive; the request is
    log_.record(ack, target_sequence_++);
    return result;
  }

 private:
  std::unique_ptr<Drive> inner_;
  LinkLogWriter& log_;
  std::uint32_t host_sequence_ = 0;
  std::uint32_t target_sequence_ = 0;
};

}  // namespace

std::unique_ptr<Drive> make_logged_host_drive(const Scenario& scenario, LinkLogWriter& log) {
  return std::make_unique<LoggedHostDrive>(scenario, log);
}

}  // namespace hmcl::sim
