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
// The valves are safe from reset until a start is accepted, and on stop or a fault.
// The pieces it composes, one concern each: TickPacing (tick_pacing.hpp),
// OutgoingFrames, the batch and its queue of reliable frames
// (outgoing_frames.hpp), TelemetryReport (telemetry_report.hpp) and
// ConfigUpload (config_upload.hpp). Whether a run is on is the controller's
// own state (Controller::running).
//
// An upload (config_upload.hpp), taken only while stopped, replaces the
// configuration; without any valid one the application is locked in the
// safe state (lock_in_safe_state), every frame reporting why.
//
// Lockstep and the test hook: application_config.hpp. The member functions'
// definitions by concept: the command dispatch over the link
// (application_link.hpp), the frames each period reports
// (application_frames.hpp), the loop the host paces (application_lockstep.hpp).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include "firmware/application_config.hpp"
#include "firmware/config_store.hpp"
#include "firmware/config_upload.hpp"
#include "firmware/controller.hpp"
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
                                            std::uint32_t step_cycles, const std::uint32_t* echoed_sequence);

  bool poll_lockstep();

  void handle_sensor_sample(const telemetry::SensorSample& frame, std::uint32_t sequence);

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

  telemetry::CommandAck take_step_load(float instructions);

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

  std::uint16_t status_word(std::uint16_t controller_status, bool drive) const;

  telemetry::Telemetry telemetry_message(const io::SensorSample& sample, std::uint16_t status) const;

  // One batch to the link; returns whether the link took it.
  bool send(const OutgoingFrames::PeriodFrames& period);

  telemetry::LinkStatus link_status_message() const;

  telemetry::Hello hello_message() const;

  // Flow control: a frame's last byte (its delimiter) is decoded only when
  // its reply can be queued, i.e. the CommandAck queue has room, no
  // ConfigAck is waiting, and (in lockstep, where a reply goes out at once)
  // the link can take a whole batch. Until then the bytes wait here and in
  // the link's receive buffer, and a link that can hold its sender back
  // (the QEMU board's UART) does so; one that cannot counts the bytes it
  // loses (receive_overruns). So no reply is ever dropped for want of room.
  bool can_take_a_frame() const;

  void handle_received_bytes();

  void handle_command(const telemetry::Command& command);

  void handle_config_chunk(const telemetry::ConfigChunk& chunk);

  // An uploaded configuration, decoded and valid, replaces the one in effect
  // (called by ConfigUpload only, so only for controllers that take uploads).
  // Whatever the configuration came from, it is no longer the fallback.
  void apply(const typename Ctl::Config& decoded, std::uint16_t crc);

  // save_config: the configuration in effect (uploaded, calibrated or
  // booted), re-encoded, to the flash slot the next boot reads. A sector
  // erase stalls the core for seconds (the board's store_configuration) with
  // no supervision and the valves at their last codes, so only on a bench
  // left safe without it: stopped, nothing latched, every cushion vented
  // (control::cushions_vented). With every cushion within 5 mmHg of
  // atmospheric nothing drives liquid between the tanks but their heads, and
  // a vent the safe state holds (ordered venting) holds on noise: a vented
  // tank's cushion reads above 0 half the time.
  [[gnu::noinline, gnu::cold]] telemetry::CommandResult save_configuration();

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

// The members' definitions by concept (each includes this header first).
#include "firmware/application_frames.hpp"
#include "firmware/application_link.hpp"
#include "firmware/application_lockstep.hpp"
