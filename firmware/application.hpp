// The control loop, written once against the HAL concepts and a Controller,
// so the same code runs on the board and on the host fakes.
//
// One iteration per control tick, in this order:
//   1. take the latest complete ADC scan (stale: all channels marked invalid)
//   2. controller step
//   3. write the valves - the controller's codes only while started and not
//      faulted, otherwise the board's safe state
//   4. queue this tick's frames (ValveCommand every tick, Telemetry every
//      telemetry_divider ticks, plus pending Hello / FaultRecord / acks) as
//      one batch; never waits: a busy link drops the batch and counts it
//   5. decode received bytes and act on Command and ConfigChunk frames
//   6. feed the watchdog, but only if no tick arrived while 1-5 ran
//      (otherwise: overrun, counted and flagged in the status word)
//
// The valves stay in the safe state from reset until a start command is
// accepted, and go back to it on stop or when the controller reports a fault.
//
// Configuration upload (controllers that AcceptsConfigBlob): ConfigChunk
// frames carry a config blob in order; each is answered by a ConfigAck. A
// complete blob is decoded and checked against the board, and only while
// stopped; a valid one replaces the configuration and resets the controller,
// an invalid one is refused with its named error and the old one stays.
//
// Without any valid configuration the application is locked in the safe
// state (lock_in_safe_state): the controller never runs, start is refused,
// and every frame reports the fault.
//
// Lockstep (ApplicationConfig::lockstep, the QEMU board): the host paces the
// loop instead of a tick. Every SensorSample frame received is one control
// period with that sample (steps 2-4 above); the ValveCommand answering it
// carries the SensorSample's sequence number, so the host can pair them, and
// every status word has the lockstep bit. Frames that answer a command or a
// chunk go out at once rather than with the next period's batch, since no
// period comes until the host sends the next sample. There is no tick, so
// no overrun or missed-tick accounting; the watchdog is fed once per period.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

#include "firmware/controller.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/hal/bench_channels.hpp"
#include "hmcl/hal/control_tick.hpp"
#include "hmcl/hal/cycle_counter.hpp"
#include "hmcl/hal/pressure_adc.hpp"
#include "hmcl/hal/serial_link.hpp"
#include "hmcl/hal/valve_driver.hpp"
#include "hmcl/hal/watchdog.hpp"
#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/io/sensor_sample.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/telemetry/stream_decoder.hpp"
#include "hmcl/units.hpp"

namespace hmcl::firmware {

struct ApplicationConfig {
  float control_period_s = 1.0e-3f;
  std::uint32_t telemetry_divider = 100;  // one Telemetry frame every N ticks; 0: none
  io::SensorCalibration<float> calibration{};  // for the gauge pressures in Telemetry
  telemetry::BoardId board_id = telemetry::BoardId::unknown;
  std::uint32_t firmware_version = 0;
  std::uint16_t config_crc = 0;          // of the configuration in effect (Hello, ConfigAck)
  std::uint16_t config_status_bits = 0;  // e.g. status_bits::kConfigFallback, sent in every status word
  config::BoardConstraints board_constraints{};  // what an uploaded configuration must agree with
  bool lockstep = false;  // samples arrive as SensorSample frames, one per period (see above)
};

// Fault code of an application locked in the safe state because it has no
// valid configuration. Bit 15: the supervisor's codes use the low bits
// (safety::faults).
inline constexpr std::uint16_t kNoValidConfigFaultCode = 1u << 15;

struct ApplicationCounters {
  std::uint32_t iterations = 0;
  std::uint32_t overruns = 0;        // a tick arrived before the iteration finished
  std::uint32_t missed_ticks = 0;    // ticks that passed with no iteration at all
  std::uint32_t stale_samples = 0;   // no new scan since the previous tick
  std::uint32_t batches_sent = 0;
  std::uint32_t frames_dropped = 0;  // ValveCommand/Telemetry frames lost to a busy link
  std::uint32_t acks_dropped = 0;    // acks lost because the ack queue was full
  std::uint32_t commands_received = 0;
  std::uint32_t unexpected_messages = 0;  // intact frames of a type the target does not take
  std::uint32_t receive_overruns = 0;     // as reported by the link
  std::uint32_t step_cycles_last = 0;
  std::uint32_t step_cycles_max = 0;
  std::uint32_t config_chunks_received = 0;
  std::uint32_t configs_applied = 0;
  std::uint32_t configs_rejected = 0;      // complete blobs refused (invalid or not for this board)
  std::uint32_t config_acks_dropped = 0;   // a ConfigAck replaced before it was sent
  std::uint32_t samples_received = 0;      // lockstep: SensorSample frames, i.e. periods run
};

template <hal::PressureAdc Adc, hal::ValveDriver Valves, hal::ControlTick Tick, hal::SerialLink Link,
          hal::Watchdog Dog, hal::CycleCounter Cycles, Controller Ctl>
class Application {
 public:
  struct Hardware {
    Adc& adc;
    Valves& valves;
    const Tick& tick;
    Link& link;
    Dog& watchdog;
    const Cycles& cycles;
  };

  static constexpr std::size_t kAckQueueCapacity = 4;
  static constexpr std::size_t kMaxReceiveBytesPerTick = 256;  // bounds the time spent decoding
  // Largest batch one tick can produce; the link must accept frames this big.
  static constexpr std::size_t kMaxBatchSize =
      telemetry::kFrameSizeOf<telemetry::Hello> + telemetry::kFrameSizeOf<telemetry::FaultRecord> +
      kAckQueueCapacity * telemetry::kFrameSizeOf<telemetry::CommandAck> +
      telemetry::kFrameSizeOf<telemetry::ConfigAck> + telemetry::kFrameSizeOf<telemetry::ValveCommand> +
      telemetry::kFrameSizeOf<telemetry::Telemetry>;
  static constexpr bool kAcceptsConfigUploads = AcceptsConfigBlob<Ctl>;

  Application(const Hardware& hardware, const typename Ctl::Config& controller_config,
              const ApplicationConfig& config)
      : hw_(hardware), controller_config_(controller_config), config_(config) {}

  // Before begin(): the configuration to run with instead of the one given to
  // the constructor, its CRC (Hello, ConfigAck) and its status bits (e.g.
  // kConfigFallback). See boot_configuration.hpp.
  void use_configuration(const typename Ctl::Config& controller_config, std::uint16_t config_crc,
                         std::uint16_t config_status_bits) {
    controller_config_ = controller_config;
    config_.config_crc = config_crc;
    config_.config_status_bits = config_status_bits;
    if constexpr (kAcceptsConfigUploads) config_.calibration = Ctl::sensor_calibration(controller_config_);
  }

  // Safe state, controller reset, Hello queued. Call once before the tick starts.
  void begin() {
    hw_.valves.enter_safe_state();
    Ctl::reset(state_, controller_config_);
    running_ = false;
    hello_pending_ = true;
    last_tick_ = hw_.tick.count();
    // A receiver that joined mid-stream, or holds stale bytes from before the
    // reset (a host that opened the port first, a glitch while the pins were
    // set up), is in step after a delimiter, so the Hello arrives whole.
    const std::uint8_t delimiter = telemetry::kFrameDelimiter;
    (void)hw_.link.try_send(std::span<const std::uint8_t>{&delimiter, 1});
  }

  // A fault record from the previous run, sent (reliably) from the next tick on.
  void report_fault(const telemetry::FaultRecord& record) {
    fault_message_ = record;
    fault_pending_ = true;
  }
  void note_watchdog_reset() { sticky_status_ |= telemetry::status_bits::kWatchdogResetSeen; }

  // For good (until reset): the controller is no longer stepped, the valves
  // are held safe, start and uploads are refused, and every ValveCommand and
  // Telemetry frame carries `fault_code` with fault_latched and safe_state.
  // For a board without a valid configuration (kNoValidConfigFaultCode).
  void lock_in_safe_state(std::uint16_t fault_code) {
    lockout_fault_code_ = fault_code == telemetry::kFaultCodeNone ? kNoValidConfigFaultCode : fault_code;
    running_ = false;
    hw_.valves.enter_safe_state();
  }
  bool locked_in_safe_state() const { return lockout_fault_code_ != telemetry::kFaultCodeNone; }

  // Runs one iteration if a tick is pending; returns whether it did. In
  // lockstep: handles what the host sent, running one period per
  // SensorSample; returns whether any period ran.
  bool poll() {
    if (config_.lockstep) return poll_lockstep();
    const std::uint32_t tick_at_start = hw_.tick.count();
    if (tick_at_start == last_tick_) return false;
    counters_.missed_ticks += tick_at_start - last_tick_ - 1u;
    last_tick_ = tick_at_start;

    const std::uint32_t step_start = hw_.cycles.now();
    hal::PressureSample raw{};
    const bool fresh = hw_.adc.latest(raw);
    io::SensorSample sample{};
    sample.counts = raw.counts;
    sample.valid_mask = fresh ? raw.valid_mask : std::uint8_t{0};
    if (!fresh) ++counters_.stale_samples;
    run_period(sample, step_start, next_sequence_, false);

    handle_received_bytes();

    ++counters_.iterations;
    if (hw_.tick.count() == tick_at_start) {
      hw_.watchdog.feed();
    } else {
      ++counters_.overruns;
      sticky_status_ |= telemetry::status_bits::kOverrun;
    }
    return true;
  }

  bool running() const { return running_; }
  bool fault_report_pending() const { return fault_pending_; }
  const ApplicationCounters& counters() const { return counters_; }
  const telemetry::StreamCounters& receive_counters() const { return decoder_.counters(); }
  const typename Ctl::State& controller_state() const { return state_; }
  const typename Ctl::Config& controller_config() const { return controller_config_; }
  std::uint16_t config_crc() const { return config_.config_crc; }
  std::uint16_t config_status_bits() const { return config_.config_status_bits; }

 private:
  // Steps 2-4 for one sample: controller, valves, this period's frames. The
  // ValveCommand goes out with `valve_sequence` (the next of the target's
  // own in ADC mode, the sample's in lockstep).
  void run_period(const io::SensorSample& sample, std::uint32_t step_start, std::uint32_t valve_sequence,
                  bool echoes_sample) {
    const StepOutcome outcome = locked_in_safe_state() ? locked_step() : controller_step(sample);
    const std::uint32_t step_cycles = hw_.cycles.now() - step_start;
    counters_.step_cycles_last = step_cycles;
    counters_.step_cycles_max = std::max(counters_.step_cycles_max, step_cycles);
    cycles_max_since_telemetry_ = std::max(cycles_max_since_telemetry_, step_cycles);

    telemetry::ValveCommand valve_frame{};
    valve_frame.dac_codes = outcome.drive ? outcome.dac_codes : hw_.valves.safe_codes();
    // The conductances describe the codes sent: the controller's whenever the
    // valves got its codes (always while it drives; in the safe state when
    // its safe codes are the board's, as the core's are), otherwise unknown (0).
    if (valve_frame.dac_codes == outcome.dac_codes) valve_frame.conductance = outcome.conductances;
    valve_frame.status = status_word(outcome.status, outcome.drive);
    valve_frame.fault_code = outcome.fault_code;
    valve_frame.step_cycles = step_cycles;
    queue_batch(&valve_frame, valve_sequence, echoes_sample, sample);
  }

  bool poll_lockstep() {
    const std::uint32_t periods_before = counters_.samples_received;
    handle_received_bytes();
    // Answers (and the Hello at boot) go out now: the host waits for them
    // before it sends anything else.
    if (reliable_frames_pending()) queue_batch(nullptr, 0, false, io::SensorSample{});
    return counters_.samples_received != periods_before;
  }

  void handle_sensor_sample(const telemetry::SensorSample& frame, std::uint32_t sequence) {
    const std::uint32_t step_start = hw_.cycles.now();
    io::SensorSample sample{};
    sample.counts = frame.counts;
    sample.valid_mask = frame.channel_valid_mask;
    ++counters_.samples_received;
    run_period(sample, step_start, sequence, true);
    ++counters_.iterations;
    hw_.watchdog.feed();
  }

  bool reliable_frames_pending() const {
    return hello_pending_ || fault_pending_ || ack_count_ > 0 || config_ack_pending_;
  }

  // What one iteration did to the valves, whoever decided it.
  struct StepOutcome {
    bool drive = false;  // the controller's codes went to the valves
    hal::ValveCodes dac_codes{};
    std::array<float, layout::kGasValveCount> conductances{};
    std::uint16_t status = 0;
    std::uint16_t fault_code = telemetry::kFaultCodeNone;
  };

  StepOutcome controller_step(const io::SensorSample& sample) {
    const auto outputs = Ctl::step(state_, controller_config_, sample);
    const bool controller_fault = outputs.fault_code != telemetry::kFaultCodeNone;
    const bool controller_wants_safe_state =
        controller_fault || (outputs.status & telemetry::status_bits::kSafeState) != 0;
    if (controller_fault) running_ = false;  // a fault ends the run; a new start is needed
    StepOutcome outcome{};
    outcome.drive = running_ && !controller_wants_safe_state;
    if (outcome.drive) {
      hw_.valves.write(outputs.dac_codes);
    } else {
      hw_.valves.enter_safe_state();
    }
    outcome.dac_codes = outputs.dac_codes;
    for (std::size_t v = 0; v < layout::kGasValveCount; ++v) {
      outcome.conductances[v] = static_cast<float>(outputs.conductances[static_cast<int>(v)]);
    }
    outcome.status = outputs.status;
    outcome.fault_code = outputs.fault_code;
    last_fault_code_ = outputs.fault_code;
    return outcome;
  }

  StepOutcome locked_step() {
    hw_.valves.enter_safe_state();
    StepOutcome outcome{};
    outcome.status = telemetry::status_bits::kFaultLatched;
    outcome.fault_code = lockout_fault_code_;
    last_fault_code_ = lockout_fault_code_;
    return outcome;
  }

  std::uint16_t status_word(std::uint16_t controller_status, bool drive) const {
    std::uint16_t status = static_cast<std::uint16_t>(controller_status | sticky_status_ | config_.config_status_bits);
    if (config_.lockstep) status |= telemetry::status_bits::kLockstep;
    status = static_cast<std::uint16_t>(status & ~telemetry::status_bits::kRunning);
    if (drive) status |= telemetry::status_bits::kRunning;
    else status |= telemetry::status_bits::kSafeState;
    return status;
  }

  telemetry::Telemetry telemetry_message(const io::SensorSample& sample, std::uint16_t status) const {
    telemetry::Telemetry message{};
    message.time_s = static_cast<float>(counters_.iterations) * config_.control_period_s;
    auto gauge_mmhg = [&](layout::PressureChannel channel) {
      const auto index = static_cast<int>(channel);
      const float pa = config_.calibration.gauge_pa(index, sample.counts[static_cast<std::size_t>(index)]);
      return units::pa_to_mmhg(pa);
    };
    message.p1_mmhg = gauge_mmhg(layout::kBalancePressure);
    message.p_lv_mmhg = gauge_mmhg(layout::kLvPressure);
    message.p_lv_gas_mmhg = gauge_mmhg(layout::kLvGasPressure);
    message.p_ao_mmhg = gauge_mmhg(layout::kAoPressure);
    message.p_la_mmhg = gauge_mmhg(layout::kLaPressure);
    message.status = status;
    message.step_cycles_max = cycles_max_since_telemetry_;
    if constexpr (FillsTelemetry<Ctl>) {
      if (!locked_in_safe_state()) Ctl::fill_telemetry(state_, controller_config_, message);
    }
    message.fault_code = last_fault_code_;
    return message;
  }

  template <telemetry::WireMessage M>
  bool append(const M& message, std::span<std::uint8_t> batch, std::size_t& used) {
    if (!append_as(message, next_sequence_, batch, used)) return false;
    ++next_sequence_;
    return true;
  }
  // A frame with a given sequence number, which the own count does not see.
  template <telemetry::WireMessage M>
  bool append_as(const M& message, std::uint32_t sequence, std::span<std::uint8_t> batch, std::size_t& used) {
    const auto result = telemetry::encode(message, sequence, batch.subspan(used));
    if (!result.ok()) return false;
    used += result.size;
    return true;
  }

  // One batch to the link: pending reliable frames, then (if given) this
  // period's ValveCommand and, when due, a Telemetry frame.
  void queue_batch(const telemetry::ValveCommand* valve_frame, std::uint32_t valve_sequence, bool echoes_sample,
                   const io::SensorSample& sample) {
    std::array<std::uint8_t, kMaxBatchSize> batch{};
    std::size_t used = 0;
    // Reliable frames first; they stay pending until a batch carrying them is taken.
    const bool carries_hello = hello_pending_ && append(hello_message(), batch, used);
    const bool carries_fault = fault_pending_ && append(fault_message_, batch, used);
    std::size_t acks_carried = 0;
    while (acks_carried < ack_count_ && append(acks_[acks_carried], batch, used)) ++acks_carried;
    const bool carries_config_ack = config_ack_pending_ && append(config_ack_, batch, used);

    std::uint32_t droppable = 0;
    bool telemetry_due = false;
    if (valve_frame != nullptr) {
      const bool appended = echoes_sample ? append_as(*valve_frame, valve_sequence, batch, used)
                                          : append(*valve_frame, batch, used);
      droppable = appended ? 1u : 0u;
      telemetry_due = config_.telemetry_divider != 0 && ticks_since_telemetry_ + 1u >= config_.telemetry_divider;
      if (telemetry_due) {
        ticks_since_telemetry_ = 0;
        if (append(telemetry_message(sample, valve_frame->status), batch, used)) ++droppable;
      } else {
        ++ticks_since_telemetry_;
      }
    }
    if (used == 0) return;

    if (hw_.link.try_send(std::span<const std::uint8_t>{batch}.first(used))) {
      ++counters_.batches_sent;
      if (carries_hello) hello_pending_ = false;
      if (carries_fault) fault_pending_ = false;
      if (carries_config_ack) config_ack_pending_ = false;
      std::copy(acks_.begin() + static_cast<std::ptrdiff_t>(acks_carried), acks_.begin() + static_cast<std::ptrdiff_t>(ack_count_), acks_.begin());
      ack_count_ -= acks_carried;
      sticky_status_ = static_cast<std::uint16_t>(sticky_status_ & ~telemetry::status_bits::kOverrun);
      if (telemetry_due) cycles_max_since_telemetry_ = 0;
    } else {
      counters_.frames_dropped += droppable;
    }
  }

  telemetry::Hello hello_message() const {
    telemetry::Hello hello{};
    hello.firmware_version = config_.firmware_version;
    hello.config_crc = config_.config_crc;
    hello.board_id = config_.board_id;
    return hello;
  }

  void handle_received_bytes() {
    std::array<std::uint8_t, 64> chunk{};
    std::size_t budget = kMaxReceiveBytesPerTick;
    while (budget > 0) {
      const std::size_t n = hw_.link.receive(std::span<std::uint8_t>{chunk}.first(std::min(budget, chunk.size())));
      if (n == 0) break;
      budget -= n;
      for (std::size_t i = 0; i < n; ++i) {
        const telemetry::StreamEvent event = decoder_.push(chunk[i]);
        if (!event.has_message()) continue;
        const telemetry::Message& message = decoder_.message();
        if (const auto* command = message.template get_if<telemetry::Command>()) {
          handle_command(*command);
        } else if (const auto* chunk = message.template get_if<telemetry::ConfigChunk>()) {
          handle_config_chunk(*chunk);
        } else if (const auto* sensor_frame = message.template get_if<telemetry::SensorSample>();
                   sensor_frame != nullptr && config_.lockstep) {
          handle_sensor_sample(*sensor_frame, message.sequence);
        } else {
          ++counters_.unexpected_messages;
        }
      }
    }
    counters_.receive_overruns = hw_.link.receive_overruns();
  }

  void handle_command(const telemetry::Command& command) {
    ++counters_.commands_received;
    telemetry::CommandAck ack{};
    ack.command = command.command;
    if (locked_in_safe_state()) {
      // Nothing reaches a controller without a configuration.
      const bool harmless = command.command == telemetry::CommandCode::stop ||
                            command.command == telemetry::CommandCode::ping;
      ack.result = harmless ? telemetry::CommandResult::ok : telemetry::CommandResult::rejected_while_faulted;
      ack.value = command.command == telemetry::CommandCode::ping ? command.value : 0.0f;
      queue_command_ack(ack);
      return;
    }
    const auto reply = Ctl::apply_command(state_, controller_config_, command.command, command.value);
    ack.result = reply.result;
    ack.value = reply.value_in_effect;
    if (command.command == telemetry::CommandCode::start && reply.result == telemetry::CommandResult::ok) {
      running_ = true;
    }
    if (command.command == telemetry::CommandCode::stop) {
      running_ = false;  // honoured whatever the controller answers
      ack.result = telemetry::CommandResult::ok;
    }
    queue_command_ack(ack);
  }

  void queue_command_ack(const telemetry::CommandAck& ack) {
    if (ack_count_ == kAckQueueCapacity) {  // keep the newest: drop the oldest
      std::copy(acks_.begin() + 1, acks_.end(), acks_.begin());
      --ack_count_;
      ++counters_.acks_dropped;
    }
    acks_[ack_count_++] = ack;
  }

  // One ConfigAck is pending at a time: a host sends the next chunk after
  // the ack of the previous one. A newer ack replaces an unsent one (counted).
  void queue_config_ack(const telemetry::ConfigAck& ack) {
    if (config_ack_pending_) ++counters_.config_acks_dropped;
    config_ack_ = ack;
    config_ack_pending_ = true;
  }

  void handle_config_chunk(const telemetry::ConfigChunk& chunk) {
    ++counters_.config_chunks_received;
    telemetry::ConfigAck ack{};
    if constexpr (kAcceptsConfigUploads) {
      ack = take_config_chunk(chunk);
    } else {
      ack.result = telemetry::ConfigResult::not_supported;
    }
    ack.config_crc = config_.config_crc;
    queue_config_ack(ack);
  }

  // The upload state machine: chunks in order from offset 0 (which always
  // starts over) until the blob is complete, then decode, check, apply.
  telemetry::ConfigAck take_config_chunk(const telemetry::ConfigChunk& chunk)
    requires kAcceptsConfigUploads
  {
    using telemetry::ConfigResult;
    telemetry::ConfigAck ack{};
    auto answer = [&](ConfigResult result) {
      ack.result = result;
      ack.next_offset = static_cast<std::uint16_t>(upload_.next_offset);
      return ack;
    };
    if (locked_in_safe_state()) return answer(ConfigResult::rejected_while_faulted);
    if (running_) {
      upload_.next_offset = 0;
      return answer(ConfigResult::rejected_while_running);
    }
    const std::size_t end = std::size_t{chunk.offset} + chunk.length;
    if (chunk.total_length != config::kBlobSize || chunk.length == 0 ||
        chunk.length > telemetry::kConfigChunkDataSize || end > config::kBlobSize) {
      return answer(ConfigResult::rejected_bad_length);
    }
    if (chunk.offset == 0) upload_.next_offset = 0;
    if (chunk.offset != upload_.next_offset) return answer(ConfigResult::rejected_out_of_order);
    std::copy_n(chunk.data.begin(), chunk.length, upload_.bytes.begin() + static_cast<std::ptrdiff_t>(chunk.offset));
    upload_.next_offset = end;
    if (end < config::kBlobSize) return answer(ConfigResult::chunk_stored);

    upload_.next_offset = 0;  // complete: the next upload starts over, whatever happens now
    typename Ctl::Config candidate{};
    const config::DecodeResult decoded =
        Ctl::decode_config(std::span<const std::uint8_t>{upload_.bytes}, config_.board_constraints, candidate);
    if (!decoded.ok()) {
      ++counters_.configs_rejected;
      ack.blob_error = static_cast<std::uint8_t>(decoded.error.error);
      ack.field = static_cast<std::uint8_t>(decoded.error.field);
      ack.index = decoded.error.index;
      return answer(ConfigResult::rejected_invalid_blob);
    }
    controller_config_ = candidate;
    Ctl::reset(state_, controller_config_);
    config_.config_crc = decoded.crc;
    config_.calibration = Ctl::sensor_calibration(controller_config_);
    // Whatever the configuration came from, it is no longer the fallback.
    config_.config_status_bits =
        static_cast<std::uint16_t>(config_.config_status_bits & ~telemetry::status_bits::kConfigFallback);
    ++counters_.configs_applied;
    return answer(ConfigResult::applied);
  }

  Hardware hw_;
  typename Ctl::Config controller_config_;
  ApplicationConfig config_;
  typename Ctl::State state_{};

  // Only controllers that take uploads carry the staging buffer.
  struct ConfigUpload {
    std::array<std::uint8_t, config::kBlobSize> bytes{};
    std::size_t next_offset = 0;
  };
  struct NoConfigUpload {};

  bool running_ = false;
  std::uint16_t lockout_fault_code_ = telemetry::kFaultCodeNone;
  std::uint16_t last_fault_code_ = telemetry::kFaultCodeNone;
  std::uint32_t last_tick_ = 0;
  std::uint16_t sticky_status_ = 0;
  std::uint32_t ticks_since_telemetry_ = 0;
  std::uint32_t cycles_max_since_telemetry_ = 0;
  std::uint32_t next_sequence_ = 0;

  bool hello_pending_ = false;
  bool fault_pending_ = false;
  telemetry::FaultRecord fault_message_{};
  std::array<telemetry::CommandAck, kAckQueueCapacity> acks_{};
  std::size_t ack_count_ = 0;
  bool config_ack_pending_ = false;
  telemetry::ConfigAck config_ack_{};
  [[no_unique_address]] std::conditional_t<kAcceptsConfigUploads, ConfigUpload, NoConfigUpload> upload_{};

  telemetry::StreamDecoder decoder_{};
  ApplicationCounters counters_{};
};

}  // namespace hmcl::firmware
