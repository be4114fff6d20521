// Unit tests of the core that run on the emulated Cortex-M7 (QEMU
// mps2-an500), built with the firmware's compiler and flags, so they test
// what the board runs rather than what the host compiler makes of it. A small
// assert-style runner: each test is a function, each check that fails prints
// its file, line and expression over UART 0 (QEMU's -serial), and the image
// exits through semihosting with status 0 if every check held, 1 otherwise.
// Built twice (firmware/mps2/CMakeLists.txt): as is, and with
// HMCL_TARGET_TESTS_WITH_FAILING_CHECK, which adds one check that must fail,
// so the tests show that a failure on the target does reach ctest.
//
// Inputs pass through opaque() so the compiler cannot fold a check at
// compile time: the arithmetic must happen on the target.
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/core_controller.hpp"
#include "hmcl/boards/qemu_mps2_an500/board.hpp"
#include "hmcl/boards/qemu_mps2_an500/peripherals.hpp"
#include "hmcl/boards/stm32f746g_disco/default_config_blob.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/control/control_step.hpp"
#include "hmcl/mps2/polled_text.hpp"
#include "hmcl/mps2/semihosting.hpp"
#include "hmcl/mps2/systick.hpp"
#include "hmcl/telemetry/cobs.hpp"
#include "hmcl/telemetry/crc16.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/telemetry/stream_decoder.hpp"

namespace {

using namespace hmcl;
namespace board = boards::qemu_mps2_an500;
using Uart = board::Uart0;

// ------------------------------------------------------------------ output
using Text = mps2::PolledText<Uart>;

// ------------------------------------------------------------------ runner
struct Runner {
  std::uint32_t passed = 0;
  std::uint32_t failed = 0;
  bool current_failed = false;
};
Runner g_runner;

void check(bool condition, const char* expression, const char* file, int line) {
  if (condition) return;
  g_runner.current_failed = true;
  Text::put("  check failed: ");
  Text::put(file);
  Text::put(":");
  Text::put_unsigned(static_cast<std::uint32_t>(line));
  Text::put(": ");
  Text::put(expression);
  Text::put("\n");
}
#define HMCL_CHECK(condition) check((condition), #condition, __FILE__, __LINE__)

void run(const char* name, void (*test)()) {
  g_runner.current_failed = false;
  Text::put("[ RUN  ] ");
  Text::put(name);
  Text::put("\n");
  test();
  Text::put(g_runner.current_failed ? "[ FAIL ] " : "[  OK  ] ");
  Text::put(name);
  Text::put("\n");
  if (g_runner.current_failed) ++g_runner.failed;
  else ++g_runner.passed;
}

template <typename T>
T opaque(T value) {
  asm volatile("" : "+m"(value));
  return value;
}

template <std::size_t N>
std::array<std::uint8_t, N> opaque_bytes(const std::array<std::uint8_t, N>& bytes) {
  std::array<std::uint8_t, N> copy{};
  for (std::size_t i = 0; i < N; ++i) copy[i] = opaque(bytes[i]);
  return copy;
}

// ------------------------------------------------------------------ tests
constexpr std::array<std::uint8_t, 9> kCheckString{'1', '2', '3', '4', '5', '6', '7', '8', '9'};

void crc16_check_value() {
  HMCL_CHECK(telemetry::crc16::compute(opaque_bytes(kCheckString)) == 0x29B1);
}

void cobs_round_trip_removes_every_zero() {
  const auto input = opaque_bytes(std::array<std::uint8_t, 8>{0, 1, 0, 0, 2, 3, 0, 4});
  std::array<std::uint8_t, 16> stuffed{};
  const auto encoded = telemetry::cobs::encode(input, stuffed);
  HMCL_CHECK(encoded.ok());
  for (std::size_t i = 0; i < encoded.size; ++i) HMCL_CHECK(stuffed[i] != 0);
  std::array<std::uint8_t, 16> unstuffed{};
  const auto decoded = telemetry::cobs::decode(std::span<const std::uint8_t>{stuffed}.first(encoded.size), unstuffed);
  HMCL_CHECK(decoded.ok() && decoded.size == input.size());
  for (std::size_t i = 0; i < input.size(); ++i) HMCL_CHECK(unstuffed[i] == input[i]);
}

// The worked example of docs/formats.md: set_heart_rate_bpm 72, sequence 258.
void command_frame_matches_the_worked_example() {
  telemetry::Command command{};
  command.command = telemetry::CommandCode::set_heart_rate_bpm;
  command.value = opaque(72.0f);
  std::array<std::uint8_t, telemetry::kMaxFrameSize> wire{};
  const auto encoded = telemetry::encode(command, opaque(std::uint32_t{258}), wire);
  constexpr std::array<std::uint8_t, 15> kExpected{0x05, 0x02, 0x04, 0x02, 0x01, 0x01, 0x02, 0x03,
                                                   0x01, 0x05, 0x90, 0x42, 0x82, 0xc6, 0x00};
  HMCL_CHECK(encoded.ok() && encoded.size == kExpected.size());
  for (std::size_t i = 0; i < kExpected.size(); ++i) HMCL_CHECK(wire[i] == kExpected[i]);
}

void stream_decoder_resynchronises_after_garbage() {
  telemetry::StreamDecoder decoder;
  for (const std::uint8_t byte : opaque_bytes(std::array<std::uint8_t, 5>{0x13, 0x37, 0xFF, 0x02, 0x00})) {
    (void)decoder.push(byte);
  }
  HMCL_CHECK(decoder.counters().total_errors() == 1);
  telemetry::SensorSample sample{};
  sample.counts = {1, 2, 3, 4, 5, 6, 4095};
  sample.channel_valid_mask = 0x7F;
  std::array<std::uint8_t, telemetry::kMaxFrameSize> wire{};
  const auto encoded = telemetry::encode(sample, 77, wire);
  bool decoded = false;
  for (std::size_t i = 0; i < encoded.size; ++i) decoded = decoder.push(opaque(wire[i])).has_message() || decoded;
  HMCL_CHECK(decoded);
  const auto* received = decoder.message().get_if<telemetry::SensorSample>();
  HMCL_CHECK(received != nullptr && decoder.message().sequence == 77);
  HMCL_CHECK(received != nullptr && received->counts[6] == 4095 && received->channel_valid_mask == 0x7F);
}

void default_config_blob_decodes_for_the_board() {
  const auto blob = opaque_bytes(boards::stm32f746g_disco::kDefaultConfigBlob);
  config::Config decoded{};
  const auto result = config::decode_for_board(blob, board::kConfigConstraints, decoded);
  HMCL_CHECK(result.ok());
  HMCL_CHECK(result.crc == boards::stm32f746g_disco::kDefaultConfigBlobCrc);
  HMCL_CHECK(decoded.control_period_s == board::kControlPeriodS);
}

void corrupted_config_blob_is_refused_with_its_reason() {
  auto blob = opaque_bytes(boards::stm32f746g_disco::kDefaultConfigBlob);
  blob[100] ^= 0x04;
  config::Config decoded{};
  const auto result = config::decode_for_board(blob, board::kConfigConstraints, decoded);
  HMCL_CHECK(!result.ok() && result.error.error == config::BlobError::crc_mismatch);
}

// With -ffp-contract=off, a*b + c rounds the product first. Here the exact
// product is 1 + 2^-11 + 2^-24, which rounds to 1 + 2^-11 (a tie, to even),
// so the sum is 0; a fused multiply-add (VFMA) would give 2^-24. Host and
// target agree bit for bit only if neither contracts.
void multiply_add_is_not_fused() {
  const float a = opaque(1.0f + 0x1p-12f);
  const float c = opaque(-(1.0f + 0x1p-11f));
  const float result = a * a + c;
  HMCL_CHECK(std::bit_cast<std::uint32_t>(result) == 0u);
}

// The control step on a still bench: the EKF starts on the first sample,
// the valves stay safe until start, start is taken, and the outputs are codes
// in range with conductances that are finite and not negative.
void control_step_starts_and_drives_the_valves() {
  const auto blob = opaque_bytes(boards::stm32f746g_disco::kDefaultConfigBlob);
  static config::Config configuration{};  // static: 1.2 KiB, kept off the 8 KiB stack
  static control::ControlState<float> state{};
  HMCL_CHECK(config::decode_for_board(blob, board::kConfigConstraints, configuration).ok());
  control::reset(state, configuration);
  io::SensorSample sample{};
  // The pv scenario's bench at rest (gauge mmHg, 300 mmHg = 4095 counts):
  // P1 160, LV gas 13, LV 19, AO gas 80, AO 83, LA gas 5, LA 9.
  sample.counts = {opaque(std::uint16_t{2184}), 177, 259, 1092, 1133, 68, 123};
  sample.valid_mask = layout::kAllChannelsMask;
  const auto first = control::step(state, configuration, sample);
  HMCL_CHECK(state.ekf.initialized());
  HMCL_CHECK((first.status & telemetry::status_bits::kSafeState) != 0);
  HMCL_CHECK(first.dac_codes == board::kSafeValveCodes);
  const auto reply = control::apply_command(state, configuration, telemetry::CommandCode::start, 0.0f);
  HMCL_CHECK(reply.result == telemetry::CommandResult::ok);
  const auto still = sample.counts;
  for (int k = 0; k < 50; ++k) {
    // The codes flicker as a converter's with noise do (one that repeats a
    // code for long is a frozen channel: sensor_missing).
    for (std::size_t ch = 0; ch < still.size(); ++ch) sample.counts[ch] = static_cast<std::uint16_t>(still[ch] + (k & 1));
    const auto out = control::step(state, configuration, sample);
    for (int v = 0; v < layout::kGasValveCount; ++v) {
      HMCL_CHECK(out.dac_codes[static_cast<std::size_t>(v)] <= 4095);
      const float g = out.conductances[v];
      HMCL_CHECK(g == g && g >= 0.0f && g <= configuration.valves[static_cast<std::size_t>(v)].max_conductance_kg_per_pa_s);
    }
  }
  HMCL_CHECK(state.running);
}

// The instruction counter under -icount shift=7: two stretches that differ
// by exactly 1000 instructions (the `nop`s) read exactly 1000 apart, and
// the same stretch reads the same count every time. (Each count is its own
// function so the nops do not push its literal pool out of reach.)
template <int Nops>
[[gnu::noinline]] std::uint32_t instructions_for_nops(const board::InstructionCounter& counter) {
  const std::uint32_t before = counter.now();
  asm volatile(".rept %c0 \n nop \n .endr" : : "i"(Nops));
  return counter.now() - before;
}
void systick_counts_instructions_exactly() {
  board::InstructionCounter::start();
  const board::InstructionCounter counter;
  (void)counter.now();
  const std::uint32_t short_run = instructions_for_nops<1000>(counter);
  const std::uint32_t long_run = instructions_for_nops<2000>(counter);
  HMCL_CHECK(long_run - short_run == 1000);
  HMCL_CHECK(short_run >= 1000 && short_run < 1100);
  for (int repeat = 0; repeat < 10; ++repeat) HMCL_CHECK(instructions_for_nops<1000>(counter) == short_run);
}

#ifdef HMCL_TARGET_TESTS_WITH_FAILING_CHECK
// Deliberately wrong (the check value is 0x29B1): this image must fail.
void deliberately_failing_check() {
  HMCL_CHECK(telemetry::crc16::compute(opaque_bytes(kCheckString)) == 0x29B2);
}
#endif

}  // namespace

int main() {
  Uart::BAUDDIV::write(Uart::divider_for(mps2::kSystemClockHz, board::kLinkBaud));
  Uart::CTRL::write(mps2::uart_ctrl::tx_enable);
  Text::put("hmcl core unit tests on the target (QEMU mps2-an500, Cortex-M7)\n");
  run("Crc16.CheckValue", crc16_check_value);
  run("Cobs.RoundTripRemovesEveryZero", cobs_round_trip_removes_every_zero);
  run("Frames.CommandMatchesTheWorkedExample", command_frame_matches_the_worked_example);
  run("StreamDecoder.ResynchronisesAfterGarbage", stream_decoder_resynchronises_after_garbage);
  run("ConfigBlob.DefaultDecodesForTheBoard", default_config_blob_decodes_for_the_board);
  run("ConfigBlob.CorruptedBlobIsRefusedWithItsReason", corrupted_config_blob_is_refused_with_its_reason);
  run("Float.MultiplyAddIsNotFused", multiply_add_is_not_fused);
  run("ControlStep.StartsAndDrivesTheValves", control_step_starts_and_drives_the_valves);
  run("SysTick.CountsInstructionsExactly", systick_counts_instructions_exactly);
#ifdef HMCL_TARGET_TESTS_WITH_FAILING_CHECK
  run("Harness.DeliberatelyFailingCheck", deliberately_failing_check);
#endif
  Text::put("target unit tests: ");
  Text::put_unsigned(g_runner.passed);
  Text::put(" passed, ");
  Text::put_unsigned(g_runner.failed);
  Text::put(" failed\n");
  mps2::semihosting::exit(g_runner.failed == 0);
}
