// Configuration upload: ConfigChunk frames carry a config blob in order from
// offset 0 (which always starts over); each is answered by a ConfigAck. A
// complete blob is decoded and checked against the board; a valid one is
// handed to the application to apply, an invalid one is refused with its
// named error. Uploads are refused while the controller runs (the upload
// starts over) and while the application is locked in the safe state.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

#include "firmware/controller.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/telemetry/frames.hpp"

namespace hmcl::firmware {

// Whether the application takes a chunk now.
enum class UploadGate { open, running, locked_in_safe_state };

// For controllers that AcceptsConfigBlob: the staging buffer and the offset
// the next chunk must have.
template <Controller Ctl>
class ConfigUpload {
 public:
  // The ack's config_crc is the application's to fill. `apply(config, crc)`
  // is called with a decoded, valid configuration before the ack says applied.
  // `active` is the configuration in effect (AcceptsConfigBlob).
  template <typename Apply>
  telemetry::ConfigAck take(const telemetry::ConfigChunk& chunk, UploadGate gate,
                            const config::BoardConstraints& board, const typename Ctl::Config& active,
                            const Apply& apply) {
    using telemetry::ConfigResult;
    telemetry::ConfigAck ack{};
    auto answer = [&](ConfigResult result) {
      ack.result = result;
      ack.next_offset = static_cast<std::uint16_t>(next_offset_);
      return ack;
    };
    if (gate == UploadGate::locked_in_safe_state) return answer(ConfigResult::rejected_while_faulted);
    if (gate == UploadGate::running) {
      next_offset_ = 0;
      return answer(ConfigResult::rejected_while_running);
    }
    const std::size_t end = std::size_t{chunk.offset} + chunk.length;
    if (chunk.total_length != config::kBlobSize || chunk.length == 0 ||
        chunk.length > telemetry::kConfigChunkDataSize || end > config::kBlobSize) {
      return answer(ConfigResult::rejected_bad_length);
    }
    if (chunk.offset == 0) next_offset_ = 0;
    if (chunk.offset != next_offset_) return answer(ConfigResult::rejected_out_of_order);
    std::copy_n(chunk.data.begin(), chunk.length, bytes_.begin() + static_cast<std::ptrdiff_t>(chunk.offset));
    next_offset_ = end;
    if (end < config::kBlobSize) return answer(ConfigResult::chunk_stored);

    next_offset_ = 0;  // complete: the next upload starts over, whatever happens now
    typename Ctl::Config candidate{};
    const config::DecodeResult decoded =
        Ctl::decode_config(std::span<const std::uint8_t>{bytes_}, board, active, candidate);
    if (!decoded.ok()) {
      ack.blob_error = static_cast<std::uint8_t>(decoded.error.error);
      ack.field = static_cast<std::uint8_t>(decoded.error.field);
      ack.index = decoded.error.index;
      return answer(ConfigResult::rejected_invalid_blob);
    }
    apply(candidate, decoded.crc);
    return answer(ConfigResult::applied);
  }

  // The last complete blob; during apply(), the one being applied.
  std::span<const std::uint8_t> staged_blob() const { return bytes_; }

  // The CRC of a configuration the controller changed itself (a
  // calibration), as its blob would have: encoded in the staging buffer,
  // so an upload in progress starts over (none is taken meanwhile).
  std::uint16_t crc_of(const typename Ctl::Config& changed) {
    next_offset_ = 0;
    return Ctl::config_crc(changed, std::span<std::uint8_t>{bytes_});
  }

 private:
  std::array<std::uint8_t, config::kBlobSize> bytes_{};
  std::size_t next_offset_ = 0;
};

// Controllers without a blob configuration answer every chunk so.
struct NoConfigUpload {
  template <typename Config, typename Apply>
  telemetry::ConfigAck take(const telemetry::ConfigChunk&, UploadGate, const config::BoardConstraints&,
                            const Config&, const Apply&) {
    telemetry::ConfigAck ack{};
    ack.result = telemetry::ConfigResult::not_supported;
    return ack;
  }
};

// Only controllers that take uploads carry the staging buffer.
template <Controller Ctl>
using ConfigUploadFor = std::conditional_t<AcceptsConfigBlob<Ctl>, ConfigUpload<Ctl>, NoConfigUpload>;

}  // namespace hmcl::firmware
