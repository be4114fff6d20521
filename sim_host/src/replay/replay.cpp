// Reading a link log for the replay (replay_log, replay_bytes): the file cut
// into frames at each 0x00, decoded on one thread or on a second one into a
// ring, each frame handed in order to the Replayer (replayer.hpp); and the
// report as JSON.
#include "hmcl/sim/replay/replay.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>
#include <vector>

#include "hmcl/calibration/calibration_frame.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/control/control_step.hpp"
#include "hmcl/safety/overrun_watch.hpp"
#include "hmcl/sim/files/output_file.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/units.hpp"
#include "replayer.hpp"

namespace hmcl::sim {

nlohmann::json ReplayReport::to_json() const {
  return {{"log", log},
          {"bytes", bytes},
          {"frames", frames},
          {"bad_frames", bad_frames},
          {"first_bad_frame", first_bad_frame},
          {"truncated", truncated},
          {"board", board},
          {"config_crc", config_crc},
          {"config_uploads", config_uploads},
          {"commands", commands},
          {"periods", periods},
          {"compared", compared},
          {"mismatches", mismatches},
          {"first_mismatch", first_mismatch},
          {"fault_records", fault_records}, {"calibration_reports", calibration_reports},
          {"step_cycles_median", step_cycles_median},
          {"step_cycles_max", step_cycles_max},
          {"wall_time_s", wall_time_s},
          {"frames_per_s", wall_time_s > 0 ? double(frames) / wall_time_s : 0.0},
          {"periods_per_s", wall_time_s > 0 ? double(periods) / wall_time_s : 0.0}};
}

namespace {

// Frame by frame, as the firmware's StreamDecoder would see them, but cut
// at each 0x00 with memchr rather than byte by byte: a file is all there.
// `on_frame(offset, bytes)` gets each non-empty frame without its 0x00 and
// returns false to stop; `on_cut_off(offset)` the start of a last frame
// that has no delimiter.
template <typename OnFrame, typename OnCutOff>
void for_each_frame(std::span<const std::uint8_t> log, OnFrame&& on_frame, OnCutOff&& on_cut_off) {
  const std::uint8_t* const begin = log.data();
  const std::uint8_t* const end = begin + log.size();
  const std::uint8_t* frame = begin;
  while (frame != end) {
    const auto* delimiter = static_cast<const std::uint8_t*>(std::memchr(frame, telemetry::kFrameDelimiter, std::size_t(end - frame)));
    const auto offset = std::size_t(frame - begin);
    if (delimiter == nullptr) {
      on_cut_off(offset);
      return;
    }
    if (delimiter != frame) {  // (an empty frame is a sender's resynchronising 0x00, not damage)
      if (!on_frame(offset, std::span<const std::uint8_t>{frame, delimiter})) return;
    }
    frame = delimiter + 1;
  }
}

void cut_off(Replayer& replayer, std::size_t offset, std::size_t log_size) {
  replayer.cut_off("the log ends inside a frame (bytes " + std::to_string(offset) + " to " +
                   std::to_string(log_size) + " have no 0x00 delimiter): truncated");
}

void deliver(const telemetry::DecodeResult& decoded, std::size_t offset, Replayer& replayer) {
  if (decoded.ok()) {
    replayer.frame(decoded.message, offset);
  } else {
    replayer.bad_frame("frame at byte " + std::to_string(offset) + " does not decode: " +
                       telemetry::to_string(decoded.error));
  }
}

void replay_on_one_thread(std::span<const std::uint8_t> log, Replayer& replayer) {
  for_each_frame(
      log,
      [&](std::size_t offset, std::span<const std::uint8_t> frame) {
        deliver(telemetry::decode(frame), offset, replayer);
        return true;
      },
      [&](std::size_t offset) { cut_off(replayer, offset, log.size()); });
}

// The decoding on a second thread, into a ring that the replayer empties in
// order on the caller's thread (so its errors are thrown there, as without
// the pipeline). One producer, one consumer; each publishes its position
// every kBatch frames, so the two cores do not trade the ring's cache lines
// at every frame. A side that has to wait sleeps (std::atomic::wait) rather
// than spin, the machine being shared, and says how far the other must get
// before waking it (the decoder, much the faster, waits for half the ring),
// so that a wake-up, a system call, comes once per many frames. The
// decoder's position carries kDone once it has decoded the whole log; the
// replayer's is set to kStopped if it stops early, which wakes the decoder.
void replay_pipelined(std::span<const std::uint8_t> log, Replayer& replayer) {
  constexpr std::size_t kRing = 1024, kBatch = 32;
  constexpr std::size_t kDone = std::size_t{1} << (std::numeric_limits<std::size_t>::digits - 1);
  constexpr std::size_t kStopped = std::numeric_limits<std::size_t>::max();
  constexpr std::size_t kNoCutOff = std::numeric_limits<std::size_t>::max();
  constexpr std::size_t kNobody = 0;  // (a waiter always wants a position above 0)
  struct Slot {
    std::size_t offset;
    telemetry::DecodeResult decoded;
  };
  std::vector<Slot> ring(kRing);
  std::atomic<std::size_t> produced{0}, consumed{0};
  // The position the sleeping side waits for, kNobody when it is awake.
  std::atomic<std::size_t> decoder_wants{kNobody}, replayer_wants{kNobody};
  std::size_t cut_off_at = kNoCutOff;  // written before kDone is published, read after it is seen
  // Publishes a position; wakes the other side if it waits for no more than that.
  auto publish = [](std::atomic<std::size_t>& position, std::size_t value, std::atomic<std::size_t>& wants) {
    position.store(value, std::memory_order_seq_cst);
    const std::size_t wanted = wants.load(std::memory_order_seq_cst);
    if (wanted != kNobody && (value & ~kDone) + ((value & kDone) ? kRing : 0) >= wanted) position.notify_one();
  };
  // Sleeps until `position` (as loaded) reaches `wanted`, or `done` says to stop waiting.
  auto await = [](std::atomic<std::size_t>& position, std::size_t wanted, std::atomic<std::size_t>& wants,
                  auto done) {
    wants.store(wanted, std::memory_order_seq_cst);
    for (;;) {
      const std::size_t now = position.load(std::memory_order_seq_cst);
      if (done(now)) break;
      position.wait(now, std::memory_order_seq_cst);
    }
    wants.store(kNobody, std::memory_order_seq_cst);
  };
  std::thread decoder([&] {
    std::size_t n = 0, free_until = kRing;
    bool stopped = false;
    for_each_frame(
        log,
        [&](std::size_t offset, std::span<const std::uint8_t> frame) {
          if (n == free_until) {
            publish(produced, n, replayer_wants);
            await(consumed, n - kRing / 2, decoder_wants,
                  [&](std::size_t c) { return c == kStopped || c + kRing / 2 >= n; });
            const std::size_t c = consumed.load(std::memory_order_acquire);
            if (c == kStopped) {
              stopped = true;
              return false;
            }
            free_until = c + kRing;
          }
          Slot& slot = ring[n % kRing];
          slot.offset = offset;
          slot.decoded = telemetry::decode(frame);
          if (++n % kBatch == 0) publish(produced, n, replayer_wants);
          return true;
        },
        [&](std::size_t offset) { cut_off_at = offset; });
    if (!stopped) publish(produced, n | kDone, replayer_wants);
  });
  // Stop and join the decoder however the replay ends (a ReplayError included).
  struct Join {
    std::thread& thread;
    std::atomic<std::size_t>& consumed;
    ~Join() {
      consumed.store(kStopped, std::memory_order_seq_cst);
      consumed.notify_one();
      thread.join();
    }
  } join{decoder, consumed};
  std::size_t n = 0, available = 0;
  for (;;) {
    if (n == available) {
      publish(consumed, n, decoder_wants);
      std::size_t raw = produced.load(std::memory_order_acquire);
      if ((raw & ~kDone) == n && (raw & kDone) == 0) {
        await(produced, n + 1, replayer_wants, [&](std::size_t p) { return (p & ~kDone) > n || (p & kDone) != 0; });
        raw = produced.load(std::memory_order_acquire);
      }
      available = raw & ~kDone;
      if (available == n) {
        if (cut_off_at != kNoCutOff) cut_off(replayer, cut_off_at, log.size());
        return;
      }
    }
    const Slot& slot = ring[n % kRing];
    deliver(slot.decoded, slot.offset, replayer);
    if (++n % kBatch == 0) publish(consumed, n, decoder_wants);
  }
}

}  // namespace

ReplayReport replay_log(const std::string& path, const ReplayOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReplayError(ReplayError::Kind::unreplayable, "cannot open log '" + path + "'");
  std::error_code size_error;
  const auto size = std::filesystem::file_size(path, size_error);
  if (size_error) throw ReplayError(ReplayError::Kind::unreplayable, "cannot read log '" + path + "': not a file");
  std::vector<std::uint8_t> bytes(size);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size))) {
    throw ReplayError(ReplayError::Kind::unreplayable, "cannot read log '" + path + "'");
  }
  return replay_bytes(bytes, path, options);
}

ReplayReport replay_bytes(std::span<const std::uint8_t> log, const std::string& name, const ReplayOptions& options) {
  Replayer replayer(name, options);
  const auto started = std::chrono::steady_clock::now();
  if (options.pipelined && std::thread::hardware_concurrency() >= 2) {
    replay_pipelined(log, replayer);
  } else {
    replay_on_one_thread(log, replayer);
  }
  const double wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return replayer.finish(log.size(), wall_time_s);
}

}  // namespace hmcl::sim
