// A decoded message of any type: what decode() returns and encode(Message)
// re-sends.
#pragma once

#include <cstdint>

#include "hmcl/telemetry/frame_list.hpp"
#include "hmcl/telemetry/message_type.hpp"

namespace hmcl::telemetry {

namespace detail {
template <class M>
struct PayloadSlot {
  M value{};
};
template <class... Frames>
struct PayloadSlots : PayloadSlot<Frames>... {};
}  // namespace detail

// One slot per message type rather than a union: no lifetime rules to get
// wrong, and the extra ~130 bytes are nothing next to the clarity. The slot
// that Message::type names is the one that holds the message.
struct Payloads : AllFrames::Apply<detail::PayloadSlots> {
  template <WireMessage M>
  [[nodiscard]] constexpr const M& get() const noexcept {
    return static_cast<const detail::PayloadSlot<M>&>(*this).value;
  }
  template <WireMessage M>
  [[nodiscard]] constexpr M& get() noexcept {
    return static_cast<detail::PayloadSlot<M>&>(*this).value;
  }
};

struct Message {
  MessageType type{};  // 0 (no known type) until a message is stored
  std::uint32_t sequence = 0;
  Payloads payload{};

  // The payload if this message is an M, else nullptr.
  template <WireMessage M>
  [[nodiscard]] constexpr const M* get_if() const noexcept {
    return type == M::kType ? &payload.get<M>() : nullptr;
  }
  template <WireMessage M>
  [[nodiscard]] constexpr M* get_if() noexcept {
    return type == M::kType ? &payload.get<M>() : nullptr;
  }

  template <WireMessage M>
  [[nodiscard]] static constexpr Message from(const M& message, std::uint32_t sequence) noexcept {
    Message result{};
    result.type = M::kType;
    result.sequence = sequence;
    result.payload.get<M>() = message;
    return result;
  }
};

}  // namespace hmcl::telemetry
