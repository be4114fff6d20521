// A byte link to the host (telemetry out, commands in). Never blocks.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>

namespace hmcl::hal {

// try_send(frame): takes the whole frame for transmission, or nothing and
//   returns false when the transmitter is still busy with an earlier one.
// receive(buffer): moves up to buffer.size() received bytes out; returns how
//   many.
// receive_overruns(): bytes lost before receive() could take them.
template <typename T>
concept SerialLink = requires(T& link, std::span<const std::uint8_t> frame,
                              std::span<std::uint8_t> buffer) {
  { link.try_send(frame) } -> std::same_as<bool>;
  { link.receive(buffer) } -> std::same_as<std::size_t>;
  { link.receive_overruns() } -> std::same_as<std::uint32_t>;
};

// Optional: transmit_room(), the bytes try_send() would take now. A link
// that says so lets a lockstep application stop reading requests while it
// could not send their replies (firmware/application.hpp, flow control).
template <typename T>
concept ReportsTransmitRoom = SerialLink<T> && requires(const T& link) {
  { link.transmit_room() } -> std::same_as<std::size_t>;
};

}  // namespace hmcl::hal
