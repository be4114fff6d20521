// What the application sends, one batch per period. The reliable frames
// (Hello, FaultRecord, CommandAcks, ConfigAck) stay queued until a batch
// carrying them is taken by the link; a period's ValveCommand and Telemetry
// go with that batch or are dropped, since the next period sends newer ones.
// Each frame takes the next of the target's own sequence numbers, except a
// ValveCommand that echoes a lockstep SensorSample's.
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
      telemetry::kFrameSizeOf<telemetry::ConfigAck> + telemetry::kFrameSizeOf<telemetry::ValveCommand> +
      telemetry::kFrameSizeOf<telemetry::Telemetry>;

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
    std::uint32_t frames_dropped = 0;  // ValveCommand/Telemetry frames lost to a busy link
  };

  void queue_hello() { hello_pending_ = true; }
  void queue_fault_record(const telemetry::FaultRecord& record) {
    fault_record_ = record;
    fault_pending_ = true;
  }
  // Keeps the newest: a full queue drops its oldest ack. Returns whether it did.
  bool queue_command_ack(const telemetry::CommandAck& ack) {
    const bool drops_oldest = ack_count_ == kAckQueueCapacity;
    if (drops_oldest) {
      std::copy(acks_.begin() + 1, acks_.end(), acks_.begin());
      --ack_count_;
    }
    acks_[ack_count_++] = ack;
    return drops_oldest;
  }
  // One ConfigAck is pending at a time: a host sends the next chunk after the
  // ack of the previous one. A newer ack replaces an unsent one; returns
  // whether it did.
  bool queue_config_ack(const telemetry::ConfigAck& ack) {
    const bool replaces_unsent = config_ack_pending_;
    config_ack_ = ack;
    config_ack_pending_ = true;
    return replaces_unsent;
  }

  // One CalibrationReport at a time: a calibration takes seconds.
  void queue_calibration_report(const telemetry::CalibrationReport& report) {
    calibration_report_ = report;
    calibration_report_pending_ = true;
  }

  bool reliable_frames_pending() const {
    return hello_pending_ || fault_pending_ || ack_count_ > 0 || config_ack_pending_ || calibration_report_pending_;
  }
  bool fault_record_pending() const { return fault_pending_; }

  // One batch to the link, never waiting: the reliable frames first, then the
  // period's. `hello` makes the Hello when one is pending, so that it says
  // the configuration in effect when it is sent. Not inlined: the loop has
  // two call sites, and a copy of the encoders in each costs flash.
  template <hal::SerialLink Link, typename MakeHello>
  [[gnu::noinline]] SendResult send(Link& link, const PeriodFrames& period, const MakeHello& hello) {
    std::array<std::uint8_t, kMaxBatchSize> batch{};
    // Numbers go to the frames appended, sent or not: a host sees a dropped
    // batch as a gap in the sequence.
    Batch out{batch, next_sequence_};
    const bool carries_hello = hello_pending_ && out.append(hello());
    const bool carries_fault = fault_pending_ && out.append(fault_record_);
    std::size_t acks_carried = 0;
    while (acks_carried < ack_count_ && out.append(acks_[acks_carried])) ++acks_carried;
    const bool carries_config_ack = config_ack_pending_ && out.append(config_ack_);
    const bool carries_calibration = calibration_report_pending_ && out.append(calibration_report_);

    std::uint32_t droppable = 0;
    if (period.valve_command != nullptr) {
      const bool appended = period.echoes_sample ? out.append_as(*period.valve_command, period.sample_sequence)
                                                 : out.append(*period.valve_command);
      if (appended) ++droppable;
      if (period.telemetry != nullptr && out.append(*period.telemetry)) ++droppable;
    }
    next_sequence_ = out.next_sequence;
    SendResult result{};
    if (out.used == 0) return result;
    result.sent = link.try_send(std::span<const std::uint8_t>{batch}.first(out.used));
    if (!result.sent) {
      result.frames_dropped = droppable;
      return result;
    }
    if (carries_hello) hello_pending_ = false;
    if (carries_fault) fault_pending_ = false;
    if (carries_config_ack) config_ack_pending_ = false;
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
  bool calibration_report_pending_ = false;
  telemetry::CalibrationReport calibration_report_{};
};

}  // namespace hmcl::firmware
