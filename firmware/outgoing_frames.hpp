// What the application sends, one batch per period. The reliable frames
// (Hello, FaultRecord, CommandAcks, ConfigAck, LinkStatus) stay queued until
// a batch carrying them is taken by the link; a period's ValveCommand and
// Telemetry go with that batch or are dropped and counted, since the next
// period sends newer ones.
//
// Sequence numbers count frames (docs/formats.md, "Flow control and
// accounting"): the target's own count advances once for every frame the
// link took and once for every frame dropped for good (a ValveCommand or
// Telemetry of a refused batch, an ack pushed out of the queue). A reliable
// frame of a refused batch stays queued and takes its number when it is
// sent. So a gap in the numbers a host receives is exactly the frames the
// target dropped plus those lost on the wire. A ValveCommand that echoes a
// lockstep SensorSample's number takes none of the target's own.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hmcl/hal/serial_link.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::firmware {

class OutgoingFrames {
 public:
  static constexpr std::size_t kAckQueueCapacity = 4;
  // Largest batch one period can produce; the link must accept frames this big.
  static constexpr std::size_t kMaxBatchSize =
      telemetry::kFrameSizeOf<telemetry::Hello> + telemetry::kFrameSizeOf<telemetry::FaultRecord> +
      kAckQueueCapacity * telemetry::kFrameSizeOf<telemetry::CommandAck> +
      telemetry::kFrameSizeOf<telemetry::ConfigAck> + telemetry::kFrameSizeOf<telemetry::LinkStatus> +
      telemetry::kFrameSizeOf<telemetry::ValveCommand> + telemetry::kFrameSizeOf<telemetry::Telemetry>;

  // A period's own frames; without a ValveCommand the batch carries only the
  // reliable frames.
  struct PeriodFrames {
    const telemetry::ValveCommand* valve_command = nullptr;
    bool echoes_sample = false;        // the ValveCommand goes out with `sample_sequence`
    std::uint32_t sample_sequence = 0;
    const telemetry::Telemetry* telemetry = nullptr;  // when due
  };

  struct SendResult {
    bool sent = false;  // there was a batch, and the link took it
    std::uint32_t valve_commands_dropped = 0;  // lost to a busy link
    std::uint32_t telemetry_dropped = 0;
  };

  void queue_hello() { hello_pending_ = true; }
  void queue_fault_record(const telemetry::FaultRecord& record) {
    fault_record_ = record;
    fault_pending_ = true;
  }
  // Keeps the newest: a full queue drops its oldest ack, which takes a
  // sequence number as a lost frame. Returns whether it did. (The
  // application stops decoding while the queue is full, so this happens
  // only to a caller that does not.)
  bool queue_command_ack(const telemetry::CommandAck& ack) {
    const bool drops_oldest = ack_count_ == kAckQueueCapacity;
    if (drops_oldest) {
      std::copy(acks_.begin() + 1, acks_.end(), acks_.begin());
      --ack_count_;
      ++next_sequence_;
    }
    acks_[ack_count_++] = ack;
    return drops_oldest;
  }
  // One ConfigAck is pending at a time: a host sends the next chunk after the
  // ack of the previous one. A newer ack replaces an unsent one; returns
  // whether it did.
  bool queue_config_ack(const telemetry::ConfigAck& ack) {
    const bool replaces_unsent = config_ack_pending_;
    if (replaces_unsent) ++next_sequence_;  // the replaced one is a lost frame
    config_ack_ = ack;
    config_ack_pending_ = true;
    return replaces_unsent;
  }

  // The link counters' snapshot, made when the batch carrying it is built.
  void queue_link_status() { link_status_pending_ = true; }

  // One CalibrationReport at a time: a calibration takes seconds.
  void queue_calibration_report(const telemetry::CalibrationReport& report) {
    calibration_report_ = report;
    calibration_report_pending_ = true;
  }

  bool reliable_frames_pending() const {
    return hello_pending_ || fault_pending_ || ack_count_ > 0 || config_ack_pending_ || link_status_pending_ ||
           calibration_report_pending_;
  }
  bool command_ack_queue_full() const { return ack_count_ == kAckQueueCapacity; }
  bool config_ack_pending() const { return config_ack_pending_; }
  bool fault_record_pending() const { return fault_pending_; }

  // One batch to the link, never waiting: the reliable frames first, then the
  // period's. `hello` and `link_status` make those frames when pending, so
  // that they say what holds when they are sent. Not inlined: the loop has
  // two call sites, and a copy of the encoders in each costs flash.
  template <hal::SerialLink Link, typename MakeHello, typename MakeLinkStatus>
  [[gnu::noinline]] SendResult send(Link& link, const PeriodFrames& period, const MakeHello& hello,
                                    const MakeLinkStatus& link_status) {
    std::array<std::uint8_t, kMaxBatchSize> batch{};
    Batch out{batch, next_sequence_};
    const bool carries_hello = hello_pending_ && out.append(hello());
    const bool carries_fault = fault_pending_ && out.append(fault_record_);
    std::size_t acks_carried = 0;
    while (acks_carried < ack_count_ && out.append(acks_[acks_carried])) ++acks_carried;
    const bool carries_config_ack = config_ack_pending_ && out.append(config_ack_);
    const bool carries_calibration = calibration_report_pending_ && out.append(calibration_report_);
    const bool carries_link_status = link_status_pending_ && out.append(link_status());
    const std::uint32_t reliable_numbers = out.next_sequence - next_sequence_;

    // Every period's ValveCommand and Telemetry is counted, sent or dropped;
    // one left out of a batch (never, with kMaxBatchSize) is dropped too.
    SendResult result{};
    bool valve_command_left_out = false, telemetry_left_out = false;
    if (period.valve_command != nullptr) {
      const bool echoed = period.echoes_sample;
      valve_command_left_out = echoed ? !out.append_as(*period.valve_command, period.sample_sequence)
                                      : !out.append(*period.valve_command);
      if (valve_command_left_out && !echoed) ++out.next_sequence;  // a lost frame all the same
      if (period.telemetry != nullptr) {
        telemetry_left_out = !out.append(*period.telemetry);
        if (telemetry_left_out) ++out.next_sequence;
      }
    }
    result.sent = out.used != 0 && link.try_send(std::span<const std::uint8_t>{batch}.first(out.used));
    if (!result.sent) {
      // The reliable frames go again with a later batch and take their
      // numbers then; the period's frames are lost and keep theirs.
      next_sequence_ = out.next_sequence - reliable_numbers;
      result.valve_commands_dropped = period.valve_command != nullptr ? 1 : 0;
      result.telemetry_dropped = period.valve_command != nullptr && period.telemetry != nullptr ? 1 : 0;
      return result;
    }
    result.valve_commands_dropped = valve_command_left_out ? 1 : 0;
    result.telemetry_dropped = telemetry_left_out ? 1 : 0;
    next_sequence_ = out.next_sequence;
    if (carries_hello) hello_pending_ = false;
    if (carries_fault) fault_pending_ = false;
    if (carries_config_ack) config_ack_pending_ = false;
    if (carries_link_status) link_status_pending_ = false;
    if (carries_calibration) calibration_report_pending_ = false;
    std::copy(acks_.begin() + static_cast<std::ptrdiff_t>(acks_carried),
              acks_.begin() + static_cast<std::ptrdiff_t>(ack_count_), acks_.begin());
    ack_count_ -= acks_carried;
    return result;
  }

 private:
  // Frames encoded one after the other into a batch; a frame that does not
  // fit is left out and takes no sequence number.
  struct Batch {
    std::span<std::uint8_t> bytes;
    std::uint32_t next_sequence;
    std::size_t used = 0;

    template <telemetry::WireMessage M>
    bool append(const M& message) {
      if (!append_as(message, next_sequence)) return false;
      ++next_sequence;
      return true;
    }
    template <telemetry::WireMessage M>
    bool append_as(const M& message, std::uint32_t sequence) {
      const auto encoded = telemetry::encode(message, sequence, bytes.subspan(used));
      if (!encoded.ok()) return false;
      used += encoded.size;
      return true;
    }
  };

  std::uint32_t next_sequence_ = 0;
  bool hello_pending_ = false;
  bool fault_pending_ = false;
  telemetry::FaultRecord fault_record_{};
  std::array<telemetry::CommandAck, kAckQueueCapacity> acks_{};
  std::size_t ack_count_ = 0;
  bool config_ack_pending_ = false;
  telemetry::ConfigAck config_ack_{};
  bool link_status_pending_ = false;
  bool calibration_report_pending_ = false;
  telemetry::CalibrationReport calibration_report_{};
};

}  // namespace hmcl::firmware
