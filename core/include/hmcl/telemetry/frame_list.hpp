// The one list of the protocol's messages. Everything that exists once per
// message type (the WireMessage concept, the payload-size check,
// payload_size(), the largest payload, the decoded-message slots, the
// dispatch on a type byte) folds over AllFrames instead of naming the types
// again.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "hmcl/codec/little_endian.hpp"
#include "hmcl/telemetry/frame_types.hpp"
#include "hmcl/telemetry/message_type.hpp"

namespace hmcl::telemetry {

template <class... Frames>
struct FrameList {
  static constexpr std::size_t kCount = sizeof...(Frames);

  template <class M>
  static constexpr bool kContains = (std::is_same_v<M, Frames> || ...);

  // Instantiates T<Frames...>, e.g. a ::testing::Types of every message.
  template <template <class...> class T>
  using Apply = T<Frames...>;

  // Calls on_frame(std::type_identity<M>{}) for the listed M whose kType is
  // `type`; returns false, calling nothing, when no listed type has it.
  template <class OnFrame>
  static constexpr bool visit(MessageType type, OnFrame&& on_frame) {
    return ((type == Frames::kType && (on_frame(std::type_identity<Frames>{}), true)) || ...);
  }
};

using AllFrames = FrameList<SensorSample, ValveCommand, Telemetry, Command, CommandAck, FaultRecord, Hello,
                            ConfigChunk, ConfigAck, LinkStatus, CalibrationReport>;

template <class M>
concept WireMessage = AllFrames::kContains<M>;

namespace detail {

// Counts the bytes a message's field list puts on the wire.
template <WireMessage M>
constexpr std::size_t counted_payload_size() noexcept {
  std::array<std::uint8_t, 0> nothing{};
  codec::ByteWriter counter{nothing};
  const M message{};
  M::visit_fields(message, counter);
  return counter.size();
}

template <class... Frames>
constexpr bool payload_sizes_are_counted(FrameList<Frames...>) noexcept {
  return ((counted_payload_size<Frames>() == Frames::kPayloadSize) && ...);
}

template <class... Frames>
constexpr bool types_are_distinct(FrameList<Frames...>) noexcept {
  const std::array<MessageType, sizeof...(Frames)> types{Frames::kType...};
  for (std::size_t i = 0; i < types.size(); ++i) {
    for (std::size_t j = i + 1; j < types.size(); ++j) {
      if (types[i] == types[j]) return false;
    }
  }
  return true;
}

}  // namespace detail

static_assert(detail::payload_sizes_are_counted(AllFrames{}),
              "a message's kPayloadSize differs from the bytes its visit_fields puts on the wire");
static_assert(detail::types_are_distinct(AllFrames{}), "two messages share a MessageType");

// Payload size of a message type, 0 for a type this version does not know.
[[nodiscard]] constexpr std::size_t payload_size(MessageType type) noexcept {
  std::size_t size = 0;
  AllFrames::visit(type, [&](auto frame) { size = decltype(frame)::type::kPayloadSize; });
  return size;
}

[[nodiscard]] constexpr bool is_known(MessageType type) noexcept { return payload_size(type) != 0; }

[[nodiscard]] constexpr const char* to_string(MessageType type) noexcept {
  const char* name = "unknown message type";
  AllFrames::visit(type, [&](auto frame) { name = decltype(frame)::type::kName; });
  return name;
}

inline constexpr std::size_t kMaxPayloadSize =
    []<class... Frames>(FrameList<Frames...>) { return std::max({Frames::kPayloadSize...}); }(AllFrames{});

}  // namespace hmcl::telemetry
