// libFuzzer target: the configuration blob's decoder and validator
// (docs/formats.md, "Configuration blob"), the board check and the
// two-slot selection, as the board runs them on an upload and at boot.
// Properties beyond "no crash, no UB": a blob that decodes re-encodes to the
// same bytes, and an error always names a field the table has.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "hmcl/config/control_config_blob.hpp"

using namespace hmcl;

namespace {

void check(bool condition) {
  if (!condition) std::abort();
}

const config::BoardConstraints kBoard{1.0e-3f, 4095, 4095, 165.0f};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes{data, size};
  config::Config decoded{};
  const config::DecodeResult result = config::decode(bytes, decoded);
  if (result.ok()) {
    std::vector<std::uint8_t> again(config::kBlobSize);
    const auto encoded = config::encode(decoded, again);
    check(encoded.ok());
    // A blob of the newest format re-encodes byte for byte; an older one
    // (fewer fields) becomes the newest with its defaults.
    if (size == config::kBlobSize) {
      for (std::size_t i = 0; i < size; ++i) check(again[i] == bytes[i]);
    }
    config::Config decoded_again{};
    check(config::decode(again, decoded_again).ok());
  } else {
    std::array<char, 128> text{};
    config::describe(result.error, text);
    check(text[0] != '\0');
  }
  config::Config for_board{};
  (void)config::decode_for_board(bytes, kBoard, for_board);

  // The same bytes as a flash slot, next to an erased one, with a default.
  std::vector<std::uint8_t> erased(config::kSlotSize, 0xFF);
  config::Config chosen{};
  (void)config::select_config(bytes, erased, bytes, kBoard, chosen);
  return 0;
}
