// The control loop, written once against the HAL concepts and a Controller,
// so the same code runs on the board and on the host fakes.
//
// One iteration per control tick, in this order:
//   1. take the latest complete ADC scan (stale: all channels marked invalid)
//   2. controller step
//   3. write the valves - the controller's codes only while started and not
//      faulted, otherwise the board's safe state (with the vents the
//      controller holds shut, controller.hpp HoldsVents)
//   4. queue this tick's frames (ValveCommand every tick, Telemetry every
//      telemetry_divider ticks, plus pending Hello / FaultRecord / acks) as
//      one batch; never waits: a busy link drops the batch and counts it
//   5. decode received bytes and act on Command and ConfigChunk frames,
//      pausing (flow control) while a reply could not be queued
//   6. feed the watchdog, but only if no tick arrived while 1-5 ran
//      (otherwise: overrun, counted and flagged in the status word;
//      safety::kOverrunsToLatch late periods — overruns or missed ticks —
//      within the last safety::kOverrunWindowPeriods latch the controller's
//      `overrun` fault: safety/overrun_watch.hpp)
//
// The valves stay in the safe state from reset until a start command is
// accepted, and go back to it on stop or when the controller reports a fault.
//
// The pieces it composes, one concern each: TickPacing (tick_pacing.hpp),
// OutgoingFrames, the batch and its queue of reliable frames
// (outgoing_frames.hpp), TelemetryReport (telemetry_report.hpp) and
// ConfigUpload (config_upload.hpp). Whether a run is on is the controller's
// own state (Controller::running).
//
// Configuration upload (controllers that AcceptsConfigBlob, config_upload.hpp):
// a valid blob, taken only while stopped, replaces the configuration and
// resets the controller; an invalid one is refused and the old one stays.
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
// no missed-tick accounting, and the watchdog is fed once per period; a step
// is late when its cycle count passes ApplicationConfig::step_deadline_cycles
// (the emulated board's: the reference board's period), and late steps
// count, flag and latch as the tick loop's overruns do.
//
// Test hook (ApplicationConfig::step_load, the emulated board only): the
// test_step_load command makes every step that many instructions longer,
// inside its timed window, so a late step can be produced on the target
// (docs/safety.md). Without the hook the command is unknown_command.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include "firmware/config_store.hpp"
#include "firmware/config_upload.hpp"
#include "firmware/controller.hpp"
#include "firmware/lockout_fault_codes.hpp"
#include "firmware/outgoing_frames.hpp"
#include "firmware/telemetry_report.hpp"
#include "firmware/tick_pacing.hpp"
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
#include "hmcl/model/bench_topology.hpp"
#include "hmcl/safety/overrun_watch.hpp"
#include "hmcl/safety/supervisor.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/telemetry/stream_decoder.hpp"

namespace hmcl::firmware {

// The emulated board's test hook (see above): spends `instructions` more.
struct StepLoad {
  void (*spend)(void* context, std::uint32_t instructions) = nullptr;
  void* context = nullptr;
};

// The largest test_step_load a board takes (instructions per step).
inline constexpr float kMaxStepLoadInstructions = 1.0e6f;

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
  std::uint32_t step_deadline_cycles = 0;  // lockstep: a step past this many cycles is late; 0: never
  StepLoad step_load{};                    // the test hook; none on a real board
};

struct ApplicationCounters {
  std::uint32_t iterations = 0;
  std::uint32_t overruns = 0;        // a tick arrived before the iteration finished (lockstep: a step past its deadline)
  std::uint32_t missed_ticks = 0;    // ticks that passed with no iteration at all
  std::uint32_t stale_samples = 0;   // no new scan since the previous tick
  std::uint32_t batches_sent = 0;
  std::uint32_t frames_dropped = 0;  // ValveCommand/Telemetry frames lost to a busy link (the two below)
  std::uint32_t valve_commands_dropped = 0;
  std::uint32_t telemetry_dropped = 0;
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
  std::uint32_t configs_persisted = 0;     // save_config commands that wrote a flash slot
  std::uint32_t config_persist_failures = 0;  // ... whose write failed (the previous slot stays in effect at boot)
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

  static constexpr std::size_t kMaxReceiveBytesPerTick = 256;  // bounds the time spent decoding
  static constexpr std::size_t kMaxBatchSize = OutgoingFrames::kMaxBatchSize;
  static constexpr bool kAcceptsConfigUploads = AcceptsConfigBlob<Ctl>;

  Application(const Hardware& hardware, const typename Ctl::Config& controller_config,
              const ApplicationConfig& config)
      : hw_(hardware), controller_config_(controller_config), config_(config) {}

  // Before begin(): the configuration to run with instead of the one given to
  // the constructor, its CRC (Hello, ConfigAck) and its status bits (e.g.
  // kConfigFallback). See boot_configuration.hpp. An applied upload comes
  // here too; not inlined there, so the image holds one copy of the
  // configuration's assignment, not two.
  [[gnu::noinline]] void use_configuration(const typename Ctl::Config& controller_config,
                                           std::uint16_t config_crc, std::uint16_t config_status_bits) {
    controller_config_ = controller_config;
    config_.config_crc = config_crc;
    config_.config_status_bits = config_status_bits;
    if constexpr (kAcceptsConfigUploads) config_.calibration = Ctl::sensor_calibration(controller_config_);
  }

  // Before begin(): where save_config writes the configuration in effect so
  // that it survives a reset (firmware/config_store.hpp). Without it
  // save_config is refused and uploads live in RAM only.
  void persist_configurations(const ConfigPersistence& persistence) { persistence_ = persistence; }

  // Safe state, controller reset, Hello queued. Call once before the tick starts.
  void begin() {
    hw_.valves.enter_safe_state();
    Ctl::reset(state_, controller_config_);
    frames_.queue_hello();
    pacing_.start(hw_.tick);
    // A receiver that joined mid-stream, or holds stale bytes from before the
    // reset (a host that opened the port first, a glitch while the pins were
    // set up), is in step after a delimiter, so the Hello arrives whole.
    const std::uint8_t delimiter = telemetry::kFrameDelimiter;
    (void)hw_.link.try_send(std::span<const std::uint8_t>{&delimiter, 1});
  }

  // A fault record from the previous run, sent (reliably) from the next tick
  // on. The reset lost every latch of that run, so the controller latches
  // unexpected_reset: nothing runs again before a clear_faults.
  void report_fault(const telemetry::FaultRecord& record) {
    frames_.queue_fault_record(record);
    latch_unexpected_reset();
  }
  void note_watchdog_reset() {
    sticky_status_ |= telemetry::status_bits::kWatchdogResetSeen;
    latch_unexpected_reset();
  }

  // For good (until reset): the controller is no longer stepped, the valves
  // are held safe, start and uploads are refused, and every ValveCommand and
  // Telemetry frame carries `fault_code` with fault_latched and safe_state.
  // For a board without a valid configuration (kNoValidConfigFaultCode).
  void lock_in_safe_state(std::uint16_t fault_code) {
    // Several reasons add up (no configuration and a watchdog that failed).
    lockout_fault_code_ |= fault_code == telemetry::kFaultCodeNone ? kNoValidConfigFaultCode : fault_code;
    hw_.valves.enter_safe_state();
  }
  bool locked_in_safe_state() const { return lockout_fault_code_ != telemetry::kFaultCodeNone; }

  // Runs one iteration if a tick is pending; returns whether it did. In
  // lockstep: handles what the host sent, running one period per
  // SensorSample; returns whether any period ran.
  bool poll() {
    if (config_.lockstep) return poll_lockstep();
    const std::uint32_t missed_before = counters_.missed_ticks;
    if (!pacing_.take(hw_.tick, counters_.missed_ticks)) return false;
    // A tick that passed with no iteration at all was a late period too.
    for (std::uint32_t m = counters_.missed_ticks - missed_before, n = 0; n < m && n < safety::kOverrunWindowPeriods; ++n) {
      watch_overruns(true);
    }

    const std::uint32_t step_start = hw_.cycles.now();
    hal::PressureSample raw{};
    const bool fresh = hw_.adc.latest(raw);
    io::SensorSample sample = raw;  // the scan without its driver's number
    if (!fresh) sample.valid_mask = 0;
    if (!fresh) ++counters_.stale_samples;
    const StepOutcome outcome = step(sample);
    spend_step_load();
    send_period_frames(sample, outcome, hw_.cycles.now() - step_start, nullptr);
    after_period();

    handle_received_bytes();

    ++counters_.iterations;
    const bool on_time = pacing_.on_time(hw_.tick);
    if (on_time) {
      hw_.watchdog.feed();
    } else {
      note_overrun();
    }
    watch_overruns(!on_time);
    return true;
  }

  // A locked application never runs, whatever its controller was told before.
  bool running() const { return !locked_in_safe_state() && Ctl::running(state_); }
  bool fault_report_pending() const { return frames_.fault_record_pending(); }
  const ApplicationCounters& counters() const { return counters_; }
  const telemetry::StreamCounters& receive_counters() const { return decoder_.counters(); }
  const typename Ctl::State& controller_state() const { return state_; }
  const typename Ctl::Config& controller_config() const { return controller_config_; }
  std::uint16_t config_crc() const { return config_.config_crc; }
  std::uint16_t config_status_bits() const { return config_.config_status_bits; }

 private:
  using ControllerOutputs = decltype(Ctl::step(std::declval<typename Ctl::State&>(),
                                               std::declval<const typename Ctl::Config&>(),
                                               std::declval<const io::SensorSample&>()));

  // What one iteration did to the valves, whoever decided it.
  struct StepOutcome {
    ControllerOutputs outputs{};  // the controller's, or the lockout's (no codes)
    hal::ValveCodes written{};    // what the valves were given
    bool drive = false;           // the controller's codes went to the valves
  };

  // Step 4 for a period whose step (steps 2-3) took `step_cycles`. The
  // ValveCommand goes out with the next of the target's own sequence numbers,
  // or with `echoed_sequence` (lockstep: the sample's). Not inlined: both
  // loops (tick, lockstep) call it, and one copy of it is enough.
  [[gnu::noinline]] void send_period_frames(const io::SensorSample& sample, const StepOutcome& outcome,
                                            std::uint32_t step_cycles, const std::uint32_t* echoed_sequence) {
    counters_.step_cycles_last = step_cycles;
    counters_.step_cycles_max = std::max(counters_.step_cycles_max, step_cycles);
    telemetry_.note_step_cycles(step_cycles);

    telemetry::ValveCommand valve_frame{};
    const ControllerOutputs& outputs = outcome.outputs;
    valve_frame.dac_codes = outcome.written;
    // The conductances describe the codes sent: the controller's whenever the
    // valves got its codes (always while it drives; in the safe state when
    // its safe codes are the board's, as the core's are), otherwise unknown (0).
    if (valve_frame.dac_codes == outputs.dac_codes) {
      for (std::size_t v = 0; v < layout::kGasValveCount; ++v) {
        valve_frame.conductance[v] = static_cast<float>(outputs.conductances[static_cast<int>(v)]);
      }
    }
    valve_frame.status = status_word(outputs.status, outcome.drive);
    valve_frame.fault_code = outputs.fault_code;
    valve_frame.step_cycles = step_cycles;

    OutgoingFrames::PeriodFrames period{};
    period.valve_command = &valve_frame;
    if (echoed_sequence != nullptr) {
      period.echoes_sample = true;
      period.sample_sequence = *echoed_sequence;
    }
    const bool telemetry_due = telemetry_.period_due(config_.telemetry_divider);
    const telemetry::Telemetry telemetry_frame =
        telemetry_due ? telemetry_message(sample, valve_frame.status) : telemetry::Telemetry{};
    if (telemetry_due) period.telemetry = &telemetry_frame;
    if (telemetry_due) frames_.queue_link_status();  // the link's counters go with every Telemetry
    if (send(period) && telemetry_due) telemetry_.frame_sent();
  }

  bool poll_lockstep() {
    const std::uint32_t periods_before = counters_.samples_received;
    handle_received_bytes();
    // Answers (and the Hello at boot) go out now: the host waits for them
    // before it sends anything else.
    if (frames_.reliable_frames_pending()) (void)send(OutgoingFrames::PeriodFrames{});
    return counters_.samples_received != periods_before;
  }

  void handle_sensor_sample(const telemetry::SensorSample& frame, std::uint32_t sequence) {
    const std::uint32_t step_start = hw_.cycles.now();
    io::SensorSample sample{};
    sample.counts = frame.counts;
    sample.valid_mask = frame.channel_valid_mask;
    ++counters_.samples_received;
    const StepOutcome outcome = step(sample);
    spend_step_load();
    const std::uint32_t step_cycles = hw_.cycles.now() - step_start;
    // Flagged before the period's frame, so that frame says this step was late.
    const bool late = config_.step_deadline_cycles != 0 && step_cycles > config_.step_deadline_cycles;
    if (late) note_overrun();
    send_period_frames(sample, outcome, step_cycles, &sequence);
    after_period();
    ++counters_.iterations;
    if (!late) hw_.watchdog.feed();
    watch_overruns(late);
  }

  void note_overrun() {
    ++counters_.overruns;
    sticky_status_ |= telemetry::status_bits::kOverrun;
  }

  // After a period: late ones close together become the controller's fault.
  void watch_overruns(bool overran) {
    if (!overrun_watch_.note(overran)) return;
    if constexpr (LatchesFaults<Ctl>) Ctl::latch_fault(state_, safety::faults::kOverrun);
  }

  // The test hook's load, inside the step's timed window (a branch where
  // the board has no hook).
  [[gnu::always_inline]] void spend_step_load() {
    if (step_load_instructions_ != 0) config_.step_load.spend(config_.step_load.context, step_load_instructions_);
  }

  telemetry::CommandAck take_step_load(float instructions) {
    telemetry::CommandAck ack{};
    ack.command = telemetry::CommandCode::test_step_load;
    if (config_.step_load.spend == nullptr) {
      ack.result = telemetry::CommandResult::unknown_command;
      return ack;
    }
    // A whole number of instructions (below 2^24, a float's integers are exact).
    const bool whole = instructions >= 0.0f && instructions <= kMaxStepLoadInstructions &&  // (false for NaN)
                       static_cast<float>(static_cast<std::uint32_t>(instructions)) == instructions;
    if (whole) {
      step_load_instructions_ = static_cast<std::uint32_t>(instructions);
    } else {
      ack.result = telemetry::CommandResult::rejected_out_of_range;
    }
    ack.value = static_cast<float>(step_load_instructions_);
    return ack;
  }

  // Steps 2-3: the controller, or the lockout, and the valves. Inlined: it
  // runs inside the timed window, where a call would count as the step's.
  [[gnu::always_inline]] StepOutcome step(const io::SensorSample& sample) {
    return locked_in_safe_state() ? locked_step() : controller_step(sample);
  }

  [[gnu::always_inline]] StepOutcome controller_step(const io::SensorSample& sample) {
    StepOutcome outcome{Ctl::step(state_, controller_config_, sample)};
    const ControllerOutputs& outputs = outcome.outputs;
    const bool controller_wants_safe_state = outputs.fault_code != telemetry::kFaultCodeNone ||
                                             (outputs.status & telemetry::status_bits::kSafeState) != 0;
    // A fault has ended the controller's run by now; a new start is needed.
    outcome.drive = Ctl::running(state_) && !controller_wants_safe_state;
    if (outcome.drive) {
      hw_.valves.write(outputs.dac_codes);
      outcome.written = outputs.dac_codes;
    } else {
      outcome.written = enter_safe_state_holding(held_vents(outputs));
    }
    last_fault_code_ = outputs.fault_code;
    if constexpr (Calibrates<Ctl>) {
      calibration_changed_ = calibrating_ != Ctl::calibration_active(state_);
    }
    return outcome;
  }

  // After the period's frames, outside the timed step: a calibration that
  // ended at this step sends its report, and a success is the configuration
  // from now on, with the CRC its blob has (as after an upload). Cold: once
  // per calibration; the CRC alone is ≈ 30 000 instructions.
  void after_period() {
    if constexpr (Calibrates<Ctl>) {
      if (calibration_changed_) calibration_changed();
    }
  }
  [[gnu::noinline, gnu::cold]] void calibration_changed() {
    if constexpr (Calibrates<Ctl>) {
      calibration_changed_ = false;
      calibrating_ = Ctl::calibration_active(state_);
      if (calibrating_) return;
      frames_.queue_calibration_report(Ctl::calibration_report(state_));
      if (Ctl::take_calibration(state_, controller_config_)) {
        use_configuration(controller_config_, upload_.crc_of(controller_config_), config_.config_status_bits);
      }
    }
  }

  void latch_unexpected_reset() {
    if constexpr (LatchesFaults<Ctl>) Ctl::latch_fault(state_, safety::faults::kUnexpectedReset);
  }

  // The board's built-in default is a simulation's configuration, not this
  // bench's: nothing is driven on it until a configuration is uploaded or saved.
  bool on_built_in_default() const {
    return (config_.config_status_bits & telemetry::status_bits::kConfigFallback) != 0;
  }

  static std::uint8_t held_vents(const ControllerOutputs& outputs) {
    if constexpr (HoldsVents<Ctl>) {
      return outputs.held_vents;
    } else {
      return 0;
    }
  }

  // The board's safe state, but the vents in `held` (bit v: valve v) at
  // code 0, no current: shut on the board's normally-closed vents (and a
  // normally-open vent's safe code already). Only vents' bits count and a
  // code only falls to 0, so nothing the board's safe state shuts is opened.
  // Nothing held: the board's own safe state, as the lockout's.
  [[gnu::noinline]] hal::ValveCodes enter_safe_state_holding(std::uint8_t held) {
    hal::ValveCodes codes = hw_.valves.safe_codes();
    const std::uint32_t shut = held & model::kVentMask;
    if (shut == 0) {
      hw_.valves.enter_safe_state();
      return codes;
    }
    for (std::size_t v = 0; v < codes.size(); ++v) {
      if ((shut >> v) & 1u) codes[v] = 0;
    }
    hw_.valves.write(codes);
    return codes;
  }

  [[gnu::always_inline]] StepOutcome locked_step() {
    hw_.valves.enter_safe_state();
    StepOutcome outcome{};
    outcome.written = hw_.valves.safe_codes();
    outcome.outputs.status = telemetry::status_bits::kFaultLatched;
    outcome.outputs.fault_code = lockout_fault_code_;
    last_fault_code_ = lockout_fault_code_;
    return outcome;
  }

  std::uint16_t status_word(std::uint16_t controller_status, bool drive) const {
    std::uint16_t status = static_cast<std::uint16_t>(controller_status | sticky_status_ | config_.config_status_bits);
    if (config_.lockstep) status |= telemetry::status_bits::kLockstep;
    // A calibration drives the valves too, but is not a run.
    const bool calibrating = (controller_status & telemetry::status_bits::kCalibrating) != 0;
    status = static_cast<std::uint16_t>(status & ~telemetry::status_bits::kRunning);
    if (drive && !calibrating) status |= telemetry::status_bits::kRunning;
    if (!drive) status |= telemetry::status_bits::kSafeState;
    return status;
  }

  telemetry::Telemetry telemetry_message(const io::SensorSample& sample, std::uint16_t status) const {
    const float time_s = static_cast<float>(counters_.iterations) * config_.control_period_s;
    telemetry::Telemetry message = telemetry_.message(sample, config_.calibration, time_s, status);
    if constexpr (FillsTelemetry<Ctl>) {
      if (!locked_in_safe_state()) Ctl::fill_telemetry(state_, controller_config_, message);
    }
    message.fault_code = last_fault_code_;
    return message;
  }

  // One batch to the link; returns whether the link took it.
  bool send(const OutgoingFrames::PeriodFrames& period) {
    const auto result = frames_.send(hw_.link, period, [this] { return hello_message(); },
                                     [this] { return link_status_message(); });
    if (result.sent) {
      ++counters_.batches_sent;
      sticky_status_ = static_cast<std::uint16_t>(sticky_status_ & ~telemetry::status_bits::kOverrun);
    }
    counters_.valve_commands_dropped += result.valve_commands_dropped;
    counters_.telemetry_dropped += result.telemetry_dropped;
    counters_.frames_dropped += result.valve_commands_dropped + result.telemetry_dropped;
    return result.sent;
  }

  telemetry::LinkStatus link_status_message() const {
    telemetry::LinkStatus status{};
    status.valve_commands_dropped = counters_.valve_commands_dropped;
    status.telemetry_dropped = counters_.telemetry_dropped;
    status.command_acks_dropped = counters_.acks_dropped;
    status.config_acks_dropped = counters_.config_acks_dropped;
    status.receive_bytes_lost = hw_.link.receive_overruns();
    status.frames_received = decoder_.counters().good_frames;
    status.frame_errors = decoder_.counters().total_errors();
    status.commands_received = counters_.commands_received;
    status.samples_received = counters_.samples_received;
    status.config_chunks_received = counters_.config_chunks_received;
    return status;
  }

  telemetry::Hello hello_message() const {
    telemetry::Hello hello{};
    hello.firmware_version = config_.firmware_version;
    hello.config_crc = config_.config_crc;
    hello.board_id = config_.board_id;
    return hello;
  }

  // Flow control: a frame's last byte (its delimiter) is decoded only when
  // its reply can be queued, i.e. the CommandAck queue has room, no
  // ConfigAck is waiting, and (in lockstep, where a reply goes out at once)
  // the link can take a whole batch. Until then the bytes wait here and in
  // the link's receive buffer, and a link that can hold its sender back
  // (the QEMU board's UART) does so; one that cannot counts the bytes it
  // loses (receive_overruns). So no reply is ever dropped for want of room.
  bool can_take_a_frame() const {
    if (frames_.command_ack_queue_full() || frames_.config_ack_pending()) return false;
    if constexpr (hal::ReportsTransmitRoom<Link>) {
      if (config_.lockstep && hw_.link.transmit_room() < kMaxBatchSize) return false;
    }
    return true;
  }

  void handle_received_bytes() {
    std::size_t budget = kMaxReceiveBytesPerTick;
    while (budget > 0) {
      if (received_next_ == received_end_) {
        received_next_ = 0;
        received_end_ = hw_.link.receive(std::span<std::uint8_t>{received_}.first(std::min(budget, received_.size())));
        if (received_end_ == 0) break;
      }
      for (; received_next_ < received_end_ && budget > 0; ++received_next_, --budget) {
        if (received_[received_next_] == telemetry::kFrameDelimiter && !can_take_a_frame()) {
          counters_.receive_overruns = hw_.link.receive_overruns();
          return;
        }
        const telemetry::StreamEvent event = decoder_.push(received_[received_next_]);
        if (!event.has_message()) continue;
        const telemetry::Message& message = decoder_.message();
        if (const auto* command = message.template get_if<telemetry::Command>()) {
          handle_command(*command);
        } else if (const auto* config_chunk = message.template get_if<telemetry::ConfigChunk>()) {
          handle_config_chunk(*config_chunk);
        } else if (const auto* sensor_frame = message.template get_if<telemetry::SensorSample>();
                   sensor_frame != nullptr && config_.lockstep) {
          handle_sensor_sample(*sensor_frame, message.sequence);
        } else {
          ++counters_.unexpected_messages;
        }
        // In lockstep a reply goes out now: the host may be waiting for it.
        if (config_.lockstep && frames_.reliable_frames_pending()) (void)send(OutgoingFrames::PeriodFrames{});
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
    } else if (command.command == telemetry::CommandCode::save_config) {
      ack.result = save_configuration();
      ack.value = float(counters_.configs_persisted);
    } else if (command.command == telemetry::CommandCode::test_step_load) {
      ack = take_step_load(command.value);
    } else if ((command.command == telemetry::CommandCode::start ||
                command.command == telemetry::CommandCode::calibrate) && on_built_in_default()) {
      ack.result = telemetry::CommandResult::rejected_no_configuration;
    } else {
      const auto reply = Ctl::apply_command(state_, controller_config_, command.command, command.value);
      ack.result = reply.result;
      ack.value = reply.value_in_effect;
    }
    if (frames_.queue_command_ack(ack)) ++counters_.acks_dropped;
    // A ping's ack is followed by the link's counters: how a host that paces
    // itself (lockstep: no Telemetry) reads them.
    if (command.command == telemetry::CommandCode::ping) frames_.queue_link_status();
  }

  void handle_config_chunk(const telemetry::ConfigChunk& chunk) {
    ++counters_.config_chunks_received;
    const UploadGate gate = locked_in_safe_state() ? UploadGate::locked_in_safe_state
                            : Ctl::running(state_) ? UploadGate::running
                                                   : UploadGate::open;
    telemetry::ConfigAck ack = upload_.take(chunk, gate, config_.board_constraints, controller_config_,
                                            [this](const auto& decoded, std::uint16_t crc) { apply(decoded, crc); });
    if (ack.result == telemetry::ConfigResult::rejected_invalid_blob) ++counters_.configs_rejected;
    ack.config_crc = config_.config_crc;
    if (frames_.queue_config_ack(ack)) ++counters_.config_acks_dropped;
  }

  // An uploaded configuration, decoded and valid, replaces the one in effect
  // (called by ConfigUpload only, so only for controllers that take uploads).
  // Whatever the configuration came from, it is no longer the fallback.
  void apply(const typename Ctl::Config& decoded, std::uint16_t crc) {
    const auto status_bits = config_.config_status_bits & ~telemetry::status_bits::kConfigFallback;
    use_configuration(decoded, crc, static_cast<std::uint16_t>(status_bits));
    Ctl::reconfigure(state_, controller_config_);  // faults stay latched until clear_faults
    ++counters_.configs_applied;
  }

  // save_config: the configuration in effect (uploaded, calibrated or
  // booted), re-encoded, to the flash slot the next boot reads. A sector
  // erase stalls the core for seconds (the board's store_configuration) with
  // no supervision and the valves at their last codes, so only on a bench
  // left safe without it: stopped, nothing latched, every cushion vented
  // (control::cushions_vented). With every cushion within 5 mmHg of
  // atmospheric nothing drives liquid between the tanks but their heads, and
  // a vent the safe state holds (ordered venting) holds on noise: a vented
  // tank's cushion reads above 0 half the time.
  [[gnu::noinline, gnu::cold]] telemetry::CommandResult save_configuration() {
    if constexpr (kAcceptsConfigUploads) {
      if (Ctl::running(state_)) {
        if constexpr (Calibrates<Ctl>) {
          if (Ctl::calibration_active(state_)) return telemetry::CommandResult::rejected_while_calibrating;
        }
        return telemetry::CommandResult::rejected_while_running;
      }
      if (persistence_.store == nullptr) return telemetry::CommandResult::rejected_no_storage;
      if (last_fault_code_ != telemetry::kFaultCodeNone) return telemetry::CommandResult::rejected_while_faulted;
      if (!Ctl::cushions_vented(state_)) return telemetry::CommandResult::rejected_not_at_rest;
      (void)upload_.crc_of(controller_config_);  // leaves the blob staged
      if (persistence_.store(persistence_.context, upload_.staged_blob())) {
        ++counters_.configs_persisted;
        // In flash now: the next boot reads it, and this one may run on it.
        config_.config_status_bits =
            static_cast<std::uint16_t>(config_.config_status_bits & ~telemetry::status_bits::kConfigFallback);
        return telemetry::CommandResult::ok;
      }
      ++counters_.config_persist_failures;
      return telemetry::CommandResult::write_failed;
    } else {
      return telemetry::CommandResult::rejected_no_storage;
    }
  }

  Hardware hw_;
  typename Ctl::Config controller_config_;
  ApplicationConfig config_;
  typename Ctl::State state_{};

  std::uint16_t lockout_fault_code_ = telemetry::kFaultCodeNone;
  std::uint16_t last_fault_code_ = telemetry::kFaultCodeNone;
  std::uint16_t sticky_status_ = 0;
  bool calibrating_ = false;          // the controller's calibration was active after the last step
  bool calibration_changed_ = false;  // … and this step changed that (after_period handles it)

  TickPacing<Tick> pacing_{};
  safety::OverrunWatch overrun_watch_{};
  std::uint32_t step_load_instructions_ = 0;  // test_step_load, in effect
  OutgoingFrames frames_{};
  TelemetryReport telemetry_{};
  [[no_unique_address]] ConfigUploadFor<Ctl> upload_{};
  ConfigPersistence persistence_{};
  telemetry::StreamDecoder decoder_{};
  // Received bytes taken from the link but not yet decoded (flow control).
  std::array<std::uint8_t, 64> received_{};
  std::size_t received_next_ = 0;
  std::size_t received_end_ = 0;
  ApplicationCounters counters_{};
};

}  // namespace hmcl::firmware
