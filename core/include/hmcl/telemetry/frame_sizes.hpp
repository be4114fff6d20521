// Sizes of frames on the wire (docs/formats.md, "Framing"): every receive
// and transmit buffer is sized by these constants.
#pragma once

#include <cstddef>

#include "hmcl/telemetry/cobs.hpp"
#include "hmcl/telemetry/frame_list.hpp"

namespace hmcl::telemetry {

inline constexpr std::size_t kHeaderSize = 6;  // version, type, sequence
inline constexpr std::size_t kCrcSize = 2;

// Frame before COBS: header, payload, CRC.
inline constexpr std::size_t kMaxUnstuffedFrameSize = kHeaderSize + kMaxPayloadSize + kCrcSize;
// Frame after COBS, without the delimiter: what a receiver buffers.
inline constexpr std::size_t kMaxStuffedFrameSize = cobs::max_encoded_size(kMaxUnstuffedFrameSize);
// Bytes on the wire, delimiter included: the buffer size encode() needs.
inline constexpr std::size_t kMaxFrameSize = kMaxStuffedFrameSize + 1;

// Exact wire size of a frame of type M. Frames shorter than 254 bytes
// before stuffing always stuff to one byte more, so the size is fixed.
template <WireMessage M>
inline constexpr std::size_t kFrameSizeOf =
    cobs::max_encoded_size(kHeaderSize + M::kPayloadSize + kCrcSize) + 1;

static_assert(kMaxUnstuffedFrameSize < 254, "every frame is a single COBS block");

}  // namespace hmcl::telemetry
