// Flood test of the lockstep firmware under QEMU (docs/formats.md, "Flow
// control and accounting"): FRAMES frames, SensorSamples and pings mixed,
// written back to back without waiting for a single reply, then one last
// ping whose ack and LinkStatus close the count. Passes when
//   - every sample was run (LinkStatus samples_received = samples sent) and
//     ValveCommands received + valve_commands_dropped = samples sent, the
//     ValveCommands echoing the samples' numbers in order;
//   - CommandAcks received + command_acks_dropped = commands sent;
//   - the gaps in the target's own sequence numbers = the frames it counted
//     as dropped;
//   - nothing arrived broken either way.
// usage: hmcl-link-flood IMAGE FRAMES [semihosting|uart]   (the board's link, semihosting
//        by default; QEMU: $HMCL_QEMU, else qemu-system-arm)
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "frame_link.hpp"

namespace {

using namespace hmcl;
using Clock = std::chrono::steady_clock;

// Everything the target sends, decoded on a thread of its own so that the
// host never stops reading while it floods.
class Receiver {
 public:
  explicit Receiver(sim::ByteLink& link) : reader_(link), thread_([this] { run(); }) {}
  ~Receiver() {
    stop_ = true;
    thread_.join();
  }
  std::vector<telemetry::Message> messages() {
    std::lock_guard lock(mutex_);
    return messages_;
  }
  std::uint32_t errors() const { return decode_errors_; }
  std::string failure() {
    std::lock_guard lock(mutex_);
    return failure_;
  }

 private:
  void run() {
    try {
      while (!stop_) {
        auto message = reader_.next(std::chrono::milliseconds(50));
        decode_errors_ = reader_.decode_errors();
        if (!message) continue;
        std::lock_guard lock(mutex_);
        messages_.push_back(std::move(*message));
      }
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      failure_ = e.what();
    }
  }

  qemu_tests::FrameReader reader_;
  std::mutex mutex_;
  std::vector<telemetry::Message> messages_;
  std::string failure_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint32_t> decode_errors_{0};  // the reader's count, for the main thread
  std::thread thread_;
};

int fail(const std::string& why) {
  std::printf("FAIL: %s\n", why.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::printf("usage: hmcl-link-flood IMAGE FRAMES [semihosting|uart]\n");
    return 2;
  }
  const std::size_t frames = std::strtoul(argv[2], nullptr, 10);
  try {
    const auto link = qemu_tests::start_board(argv[1], argc == 4 ? argv[3] : "");
    Receiver receiver{*link};
    const auto wait_until = [&](auto done, std::chrono::seconds within) {
      const auto deadline = Clock::now() + within;
      while (!done(receiver.messages())) {
        if (!receiver.failure().empty() || Clock::now() > deadline) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      return true;
    };
    if (!wait_until([](const auto& m) { return !m.empty(); }, std::chrono::seconds(10))) {
      return fail("no Hello from the target in 10 s " + receiver.failure());
    }

    // The flood: two samples, then a ping, over and over.
    std::vector<std::uint8_t> flood;
    std::vector<std::uint32_t> sample_sequences;
    std::uint32_t commands = 0, host_sequence = 5000;
    for (std::size_t i = 0; i < frames; ++i) {
      if (i % 3 == 2) {
        telemetry::Command ping{};
        ping.command = telemetry::CommandCode::ping;
        ping.value = static_cast<float>(i);
        qemu_tests::append_frame(flood, ping, host_sequence++);
        ++commands;
      } else {
        telemetry::SensorSample sample{};
        for (std::size_t c = 0; c < sample.counts.size(); ++c) sample.counts[c] = static_cast<std::uint16_t>(300 + 40 * c);
        sample.channel_valid_mask = 0x7F;
        sample_sequences.push_back(host_sequence);
        qemu_tests::append_frame(flood, sample, host_sequence++);
      }
    }
    telemetry::Command last{};
    last.command = telemetry::CommandCode::ping;
    last.value = -1.0f;
    qemu_tests::append_frame(flood, last, host_sequence++);
    ++commands;

    const auto started = Clock::now();
    link->write(flood);
    const auto closed = [](const std::vector<telemetry::Message>& messages) {
      bool last_ack = false;
      for (const auto& message : messages) {
        const auto* ack = message.get_if<telemetry::CommandAck>();
        if (ack != nullptr && ack->value == -1.0f) last_ack = true;
        if (last_ack && message.get_if<telemetry::LinkStatus>() != nullptr) return true;
      }
      return false;
    };
    if (!wait_until(closed, std::chrono::seconds(300))) {
      return fail("the last ping's ack and LinkStatus did not arrive " + receiver.failure());
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
    const auto messages = receiver.messages();

    std::vector<std::uint32_t> answered;
    std::uint32_t acks = 0, own_gaps = 0, own_frames = 0;
    bool first_own = true;
    std::uint32_t previous_own = 0;
    telemetry::LinkStatus status{};
    for (const auto& message : messages) {
      if (message.get_if<telemetry::ValveCommand>() != nullptr) {
        answered.push_back(message.sequence);
        continue;
      }
      if (message.get_if<telemetry::CommandAck>() != nullptr) ++acks;
      if (const auto* s = message.get_if<telemetry::LinkStatus>()) status = *s;
      if (!first_own) own_gaps += message.sequence - previous_own - 1;
      previous_own = message.sequence;
      first_own = false;
      ++own_frames;
    }
    const auto samples = static_cast<std::uint32_t>(sample_sequences.size());
    std::printf("%zu frames (%u samples, %u commands) in %.2f s: %zu ValveCommands, %u acks, %u own-numbered "
                "frames; target counted: valve_commands_dropped %u, command_acks_dropped %u, config_acks_dropped "
                "%u, receive_bytes_lost %u, frame_errors %u, samples_received %u, commands_received %u; own gaps "
                "%u; host decode errors %u\n",
                frames + 1, samples, commands, seconds, answered.size(), acks, own_frames,
                status.valve_commands_dropped, status.command_acks_dropped, status.config_acks_dropped,
                status.receive_bytes_lost, status.frame_errors, status.samples_received, status.commands_received,
                own_gaps, receiver.errors());

    if (status.samples_received != samples) return fail("a step was lost: not every sample ran");
    if (answered.size() + status.valve_commands_dropped != samples)
      return fail("ValveCommands received + counted drops != samples sent");
    if (status.valve_commands_dropped == 0 && answered != sample_sequences)
      return fail("the ValveCommands do not echo the samples' numbers in order");
    if (acks + status.command_acks_dropped != commands) return fail("acks received + counted drops != commands sent");
    if (status.commands_received != commands) return fail("the target did not take every command");
    if (own_gaps != status.command_acks_dropped + status.config_acks_dropped)
      return fail("the gaps in the target's own numbers are not the frames it counted as dropped");
    if (status.frame_errors != 0 || status.receive_bytes_lost != 0 || receiver.errors() != 0)
      return fail("frames arrived broken");
    std::printf("PASS\n");
    return 0;
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}
