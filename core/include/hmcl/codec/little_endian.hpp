// Little-endian byte packing, shared by the serial frames
// (telemetry/frames.hpp) and the configuration blob (config/): unsigned
// integers of 1, 2 and 4 bytes, floats as their IEEE-754 binary32 bits, enums
// over std::uint8_t as one byte, and std::arrays of those, element by
// element. Neither class ever touches memory outside its span: a write past
// the end is counted, not stored, and a read past the end yields zeros; both
// set overflowed(), so a size bug shows as a value, never as an overrun.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <type_traits>

namespace hmcl::codec {

static_assert(std::numeric_limits<float>::is_iec559 && sizeof(float) == 4,
              "floats travel as IEEE-754 binary32 bits");

// Enums travel as one byte; std::underlying_type is only asked of enums.
template <class T, bool = std::is_enum_v<T>>
inline constexpr bool kIsWireEnum = false;
template <class T>
inline constexpr bool kIsWireEnum<T, true> = std::is_same_v<std::underlying_type_t<T>, std::uint8_t>;

template <class T>
inline constexpr bool kIsWireScalar =
    std::is_same_v<T, std::uint8_t> || std::is_same_v<T, std::uint16_t> || std::is_same_v<T, std::int16_t> ||
    std::is_same_v<T, std::uint32_t> || std::is_same_v<T, float> || kIsWireEnum<T>;

template <class T>
inline constexpr bool kIsWireArray = false;
template <class T, std::size_t N>
inline constexpr bool kIsWireArray<std::array<T, N>> = kIsWireScalar<T>;

// Writes little-endian into `out`.
class ByteWriter {
 public:
  constexpr explicit ByteWriter(std::span<std::uint8_t> out) noexcept : out_{out} {}

  template <class T>
  constexpr void operator()(const T& value) noexcept {
    static_assert(kIsWireScalar<T> || kIsWireArray<T>, "type has no wire encoding");
    if constexpr (kIsWireArray<T>) {
      for (const auto& element : value) (*this)(element);
    } else if constexpr (std::is_enum_v<T>) {
      put(static_cast<std::uint8_t>(value));
    } else if constexpr (std::is_same_v<T, float>) {
      (*this)(std::bit_cast<std::uint32_t>(value));
    } else if constexpr (std::is_same_v<T, std::int16_t>) {
      (*this)(std::bit_cast<std::uint16_t>(value));  // two's complement
    } else {
      for (std::size_t i = 0; i < sizeof(T); ++i) put(static_cast<std::uint8_t>(value >> (8 * i)));
    }
  }

  [[nodiscard]] constexpr std::size_t size() const noexcept { return position_; }
  [[nodiscard]] constexpr bool overflowed() const noexcept { return position_ > out_.size(); }

 private:
  constexpr void put(std::uint8_t byte) noexcept {
    if (position_ < out_.size()) out_[position_] = byte;
    ++position_;
  }

  std::span<std::uint8_t> out_;
  std::size_t position_ = 0;
};

// Reads little-endian from `in`.
class ByteReader {
 public:
  constexpr explicit ByteReader(std::span<const std::uint8_t> in) noexcept : in_{in} {}

  template <class T>
  constexpr void operator()(T& value) noexcept {
    static_assert(kIsWireScalar<T> || kIsWireArray<T>, "type has no wire encoding");
    if constexpr (kIsWireArray<T>) {
      for (auto& element : value) (*this)(element);
    } else if constexpr (std::is_enum_v<T>) {
      value = static_cast<T>(get());  // any byte is kept: receivers judge unknown values
    } else if constexpr (std::is_same_v<T, float>) {
      std::uint32_t bits = 0;
      (*this)(bits);
      value = std::bit_cast<float>(bits);
    } else if constexpr (std::is_same_v<T, std::int16_t>) {
      std::uint16_t bits = 0;
      (*this)(bits);
      value = std::bit_cast<std::int16_t>(bits);
    } else {
      T assembled = 0;
      for (std::size_t i = 0; i < sizeof(T); ++i) {
        assembled = static_cast<T>(assembled | static_cast<T>(T{get()} << (8 * i)));
      }
      value = assembled;
    }
  }

  [[nodiscard]] constexpr std::size_t size() const noexcept { return position_; }
  [[nodiscard]] constexpr bool overflowed() const noexcept { return position_ > in_.size(); }

 private:
  constexpr std::uint8_t get() noexcept {
    const std::uint8_t byte = position_ < in_.size() ? in_[position_] : std::uint8_t{0};
    ++position_;
    return byte;
  }

  std::span<const std::uint8_t> in_;
  std::size_t position_ = 0;
};

}  // namespace hmcl::codec
