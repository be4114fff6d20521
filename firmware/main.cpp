// Firmware entry: the STM32F746G-DISCO board, its drivers and the
// application running the core's control step (CoreController<float>), wired
// together. The configuration comes from the newer valid flash slot or, as
// long as no slot was written, the built-in default blob
// (default_config_blob.hpp, generated from the pv scenario); without any
// valid configuration the board holds the safe state for good and says so.
// An applied upload is written to the other slot (config_flash.hpp), so
// the board boots with it next time.
#include <cstdint>
#include <span>

#include "firmware/application.hpp"
#include "firmware/boot_configuration.hpp"
#include "firmware/config_store.hpp"
#include "firmware/core_controller.hpp"
#include "firmware/fault_record.hpp"
#include "firmware/noinit_records.hpp"
#include "hmcl/boards/stm32f746g_disco/board.hpp"
#include "hmcl/boards/stm32f746g_disco/config_flash.hpp"
#include "hmcl/boards/stm32f746g_disco/default_config_blob.hpp"
#include "hmcl/boards/stm32f746g_disco/peripherals.hpp"
#include "hmcl/boards/stm32f746g_disco/valve_outputs.hpp"
#include "hmcl/stm32f7/clock_tree.hpp"
#include "hmcl/stm32f7/cortex_m7.hpp"
#include "hmcl/stm32f7/dwt.hpp"
#include "hmcl/stm32f7/iwdg.hpp"
#include "hmcl/stm32f7/rcc.hpp"

namespace {

namespace board = hmcl::boards::stm32f746g_disco;
namespace fw = hmcl::firmware;
namespace mcu = hmcl::stm32f7;

using Controller = fw::CoreController<float>;
using App = fw::Application<board::PressureScan, board::ValveOutputs, board::ScanCompleteTick, board::VcpLink,
                            mcu::IndependentWatchdog, mcu::DwtCycleCounter, Controller>;
static_assert(App::kMaxBatchSize <= board::kLinkTxCapacity, "a tick's frames must fit the link's DMA buffer");
static_assert(hmcl::config::kSlotSize <= board::kConfigSlotSectorBytes, "a configuration slot fits its flash sector");

// Application::persist_configurations' store: the blob into the slot boot
// would not choose, under a stretched watchdog (config_flash.hpp). `context`
// is the board's ConfigSlotFlash. True when the slot reads back as written.
bool store_configuration(void* context, std::span<const std::uint8_t> blob) {
  auto& flash = *static_cast<board::ConfigSlotFlash*>(context);
  // No erase under a watchdog that did not take the stretch: it would reset
  // the board in the middle of it.
  if (!mcu::IndependentWatchdog::start(board::kEraseWatchdogPrescalerCode, board::kEraseWatchdogReload)) {
    (void)mcu::IndependentWatchdog::start(board::kWatchdogPrescalerCode, board::kWatchdogReload);
    return false;
  }
  const fw::SlotWriteReport report = fw::write_config_slot(flash, blob, board::kConfigConstraints);
  const bool restored = mcu::IndependentWatchdog::start(board::kWatchdogPrescalerCode, board::kWatchdogReload);
  return restored && report.ok();
}

// Static storage, all in DTCM (.bss): the DMA buffers inside the drivers
// must not be cached, and nothing here is on the stack.
board::PressureScan g_scan;
board::VcpLink g_link;
board::ValveOutputs g_valves;
board::ScanCompleteTick g_tick{g_scan};
mcu::IndependentWatchdog g_watchdog;
mcu::DwtCycleCounter g_cycles;

constexpr fw::ApplicationConfig application_config() {
  fw::ApplicationConfig config{};
  config.control_period_s = board::kControlPeriodS;
  config.telemetry_divider = board::kTelemetryDivider;
  config.calibration = board::kDefaultCalibration;
  config.board_id = board::kBoardId;
  config.firmware_version =
      hmcl::telemetry::make_firmware_version(HMCL_VERSION_MAJOR, HMCL_VERSION_MINOR, HMCL_VERSION_PATCH);
  config.board_constraints = board::kConfigConstraints;
  return config;
}

// The configuration is set at boot (load_boot_configuration), before begin().
App g_app{App::Hardware{g_scan, g_valves, g_tick, g_link, g_watchdog, g_cycles}, Controller::Config{},
          application_config()};

// Without a working clock tree nothing downstream is trustworthy (the UART
// baud rate, the control period): hold the valves safe and wait for a human.
// The watchdog is not running yet, so this does not turn into a reset loop.
[[noreturn]] void park_in_safe_state() {
  board::ValveOutputs::force_safe_state();
  for (;;) mcu::cpu::wait_for_interrupt();
}

}  // namespace

// The two configuration slots in flash (linker/stm32f746ng.ld).
extern "C" const std::uint8_t __config_slot_a[];
extern "C" const std::uint8_t __config_slot_b[];

extern "C" void DMA2_Stream0_IRQHandler() { g_scan.on_dma_interrupt(); }
extern "C" void ADC_IRQHandler() { g_scan.on_adc_interrupt(); }
extern "C" void USART1_IRQHandler() { g_link.on_interrupt(); }

int main() {
  board::ValveOutputs::force_safe_state();  // first thing: the pins float after reset

  const fw::ResetCause cause = fw::decode_reset_flags(mcu::Rcc::CSR::read());
  mcu::Rcc::CSR::set(mcu::rcc_csr::remove_reset_flags);
  const std::uint32_t boot_count = fw::g_boot_counter.count_boot(cause.power_on);

  if (mcu::configure_clock_tree(board::kClockTree) != mcu::ClockTreeResult::ok) park_in_safe_state();
  mcu::DwtCycleCounter::start();

  g_valves.init();
  board::start_vcp_link(g_link);
  board::start_pressure_scan(g_scan);

  (void)fw::load_boot_configuration(g_app, std::span<const std::uint8_t>{__config_slot_a, hmcl::config::kSlotSize},
                                    std::span<const std::uint8_t>{__config_slot_b, hmcl::config::kSlotSize},
                                    board::kDefaultConfigBlob, board::kConfigConstraints);
  static board::ConfigSlotFlash config_flash{__config_slot_a, __config_slot_b};
  g_app.persist_configurations({&store_configuration, &config_flash});
  g_app.begin();
  if (fw::g_fault_record.valid()) g_app.report_fault(fw::g_fault_record.to_message());
  if (cause.watchdog()) {
    g_app.note_watchdog_reset();
    if (!fw::g_fault_record.valid()) g_app.report_fault(fw::watchdog_fault_message(boot_count));
  }

  // A watchdog whose timeout did not load (PVU/RVU never cleared) runs at
  // an unknown timeout: the loop goes on (it feeds it every period, and a
  // reset loop would hide the cause) but locked in the safe state, every
  // frame saying why (fault code 0x4000, docs/formats.md).
  if (!board::start_watchdog()) g_app.lock_in_safe_state(fw::kWatchdogStartFailedFaultCode);
  board::start_tick();

  bool record_cleared = false;
  for (;;) {
    const std::uint32_t seen = g_tick.count();
    if (!g_app.poll()) mcu::cpu::sleep_until([seen] { return g_tick.count() != seen; });
    if (!record_cleared && !g_app.fault_report_pending()) {
      fw::g_fault_record.clear();
      record_cleared = true;
    }
  }
}
