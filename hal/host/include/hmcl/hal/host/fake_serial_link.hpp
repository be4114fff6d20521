// Host stand-in for the serial link: byte queues both ways. The test can make
// the transmitter look busy to exercise the drop path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "hmcl/hal/serial_link.hpp"

namespace hmcl::hal::host {

class FakeSerialLink {
 public:
  // --- SerialLink ---
  bool try_send(std::span<const std::uint8_t> frame) {
    if (transmitter_busy_) return false;
    if (as_stream_) {
      sent_stream_.insert(sent_stream_.end(), frame.begin(), frame.end());
    } else {
      sent_frames_.emplace_back(frame.begin(), frame.end());
    }
    return true;
  }
  std::size_t receive(std::span<std::uint8_t> buffer) {
    std::size_t n = 0;
    while (n < buffer.size() && !rx_.empty()) {
      buffer[n++] = rx_.front();
      rx_.pop_front();
    }
    return n;
  }
  std::uint32_t receive_overruns() const { return receive_overruns_; }

  // --- test side ---
  void set_transmitter_busy(bool busy) { transmitter_busy_ = busy; }
  void inject(std::span<const std::uint8_t> bytes) { rx_.insert(rx_.end(), bytes.begin(), bytes.end()); }
  void inject_overrun(std::uint32_t lost_bytes) { receive_overruns_ += lost_bytes; }
  std::size_t pending_rx() const { return rx_.size(); }
  const std::vector<std::vector<std::uint8_t>>& sent_frames() const { return sent_frames_; }
  // Collect what is sent as one byte stream instead of frame by frame: no
  // allocation per frame once the stream has grown (a lockstep run's
  // in-process target sends one frame per period).
  void collect_as_stream() { as_stream_ = true; }
  const std::vector<std::uint8_t>& sent_stream() const { return sent_stream_; }
  void clear_sent() {
    sent_frames_.clear();
    sent_stream_.clear();  // (keeps its capacity)
  }

 private:
  bool transmitter_busy_ = false;
  std::deque<std::uint8_t> rx_;
  std::vector<std::vector<std::uint8_t>> sent_frames_;
  bool as_stream_ = false;
  std::vector<std::uint8_t> sent_stream_;
  std::uint32_t receive_overruns_ = 0;
};

static_assert(SerialLink<FakeSerialLink>);

}  // namespace hmcl::hal::host
