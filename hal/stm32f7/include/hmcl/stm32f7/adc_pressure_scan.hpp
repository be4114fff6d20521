// Timer-triggered pressure scan: one ADC converts a sequence of channels on
// every trigger (TIM6 TRGO), DMA moves the results into a circular buffer of
// two halves, one scan per half (RM0385 §15.8.1 DMA with DDS = 1, §8.3.9
// circular mode, half-transfer and transfer-complete flags §8.3.12).
//
// Tearing: when the half-transfer (or complete) interrupt fires, the half it
// names holds one whole scan and the DMA is writing the other half, which it
// will not leave before the next trigger (one control period later). The
// handler copies that half into one of two published slots and only then
// bumps the sequence; a reader copies the slot the sequence points at and
// retries if the sequence moved by two while it copied (seqlock). So a sample
// handed out is always one scan.
//
// A companion ADC (a second instance, triggered by the same TRGO) may convert
// one more channel the scanning ADC cannot reach; its result register is read
// in the same handler (it converts one channel, so it finishes first).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "hmcl/hal/pressure_adc.hpp"
#include "hmcl/stm32f7/adc.hpp"
#include "hmcl/stm32f7/dma.hpp"

namespace hmcl::stm32f7 {

struct NoCompanionAdc {};

template <typename ScanAdc, typename Stream, std::size_t ScanLength, typename CompanionAdc = NoCompanionAdc>
class AdcPressureScan {
  static constexpr bool kHasCompanion = !std::is_same_v<CompanionAdc, NoCompanionAdc>;
  static constexpr std::size_t kChannelCount = ScanLength + (kHasCompanion ? 1 : 0);
  static_assert(kChannelCount == layout::kPressureChannelCount);

 public:
  struct Config {
    std::array<std::uint8_t, ScanLength> scan_adc_channels;  // ADC input per rank
    std::array<std::uint8_t, ScanLength> scan_destinations;  // PressureChannel index per rank
    std::uint8_t companion_adc_channel;
    std::uint8_t companion_destination;
    AdcSampleTime sample_time;
    std::uint32_t dma_channel;
    std::uint32_t trigger;  // adc_cr2 EXTSEL code
  };

  // ADC clocks and common prescaler must be set before; the trigger timer
  // must not run yet.
  void start(const Config& config) {
    config_ = config;
    // DMA: peripheral -> memory, halfwords, circular over both halves.
    Stream::disable();
    Stream::clear_flags(dma_flag::all);
    Stream::PAR::write(static_cast<std::uint32_t>(ScanAdc::data_register_address));
    Stream::M0AR::write(static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(dma_buffer_.data())));
    Stream::NDTR::write(static_cast<std::uint32_t>(dma_buffer_.size()));
    Stream::CR::write(dma_cr::channel(config.dma_channel) | dma_cr::priority(dma_cr::priority_very_high) |
                      dma_cr::memory_size(dma_cr::size_halfword) |
                      dma_cr::peripheral_size(dma_cr::size_halfword) | dma_cr::memory_increment |
                      dma_cr::circular | dma_cr::direction(dma_cr::peripheral_to_memory) |
                      dma_cr::half_transfer_interrupt | dma_cr::transfer_complete_interrupt |
                      dma_cr::transfer_error_interrupt);
    Stream::CR::set(dma_cr::enable);

    for (std::uint8_t channel : config.scan_adc_channels) ScanAdc::set_sample_time(channel, config.sample_time);
    ScanAdc::set_regular_sequence(config.scan_adc_channels);
    ScanAdc::CR1::write(adc_cr1::scan | adc_cr1::resolution(adc_cr1::resolution_12_bit) |
                        adc_cr1::overrun_interrupt);
    ScanAdc::CR2::write(trigger_bits(config) | adc_cr2::dma | adc_cr2::dma_continuous_requests |
                        adc_cr2::adc_on);
    if constexpr (kHasCompanion) {
      CompanionAdc::set_sample_time(config.companion_adc_channel, config.sample_time);
      const std::uint8_t one_channel[1] = {config.companion_adc_channel};
      CompanionAdc::set_regular_sequence(one_channel);
      CompanionAdc::CR1::write(adc_cr1::resolution(adc_cr1::resolution_12_bit));
      CompanionAdc::CR2::write(trigger_bits(config) | adc_cr2::adc_on);
    }
  }

  // Call from the DMA stream's IRQ handler.
  void on_dma_interrupt() {
    const std::uint32_t flags = Stream::flags();
    Stream::clear_flags(flags);
    if (flags & dma_flag::transfer_error) {
      // The stream disabled itself (RM0385 §8.3.15): without a restart no
      // scan would complete again and the watchdog would reset the board
      // with the cause lost. Restart it; the count says it happened.
      transfer_errors_.fetch_add(1, std::memory_order_relaxed);
      restart_scan();
      return;
    }
    const bool first_half_done = (flags & dma_flag::half_transfer) != 0;
    const bool second_half_done = (flags & dma_flag::transfer_complete) != 0;
    if (!first_half_done && !second_half_done) return;
    if (first_half_done && second_half_done) {
      // Both halves completed since the last interrupt: the first is old news.
      missed_scans_.fetch_add(1, std::memory_order_relaxed);
    }
    publish(second_half_done ? ScanLength : 0);
  }

  // Call from the ADC IRQ handler: an overrun stops DMA requests (§15.8.1).
  // The overrun may come mid-scan with ranks still converting; re-arming the
  // DMA then would put rank k's result at buffer index 0 and shift every
  // channel from then on. Switching the ADC off aborts the conversion and
  // resets the sequencer, so the next trigger (1 ms later, long after the
  // ADC's few-µs start-up) converts from rank 1 into index 0 again.
  void on_adc_interrupt() {
    if (!ScanAdc::SR::any(adc_sr::overrun)) return;
    adc_overruns_.fetch_add(1, std::memory_order_relaxed);
    restart_scan();
  }

  // --- PressureAdc ---
  bool latest(hal::PressureSample& out) {
    std::uint32_t sequence = 0;
    for (;;) {
      sequence = published_.load(std::memory_order_acquire);
      out = slots_[sequence & 1u];
      std::atomic_signal_fence(std::memory_order_seq_cst);
      if (published_.load(std::memory_order_acquire) - sequence < 2u) break;  // slot not rewritten meanwhile
    }
    const bool fresh = sequence != handed_out_;
    handed_out_ = sequence;
    return fresh;
  }

  // Completed scans since start: the sample-synchronous control tick.
  std::uint32_t completed_scans() const { return published_.load(std::memory_order_acquire); }
  std::uint32_t adc_overruns() const { return adc_overruns_.load(std::memory_order_relaxed); }
  std::uint32_t transfer_errors() const { return transfer_errors_.load(std::memory_order_relaxed); }
  std::uint32_t missed_scans() const { return missed_scans_.load(std::memory_order_relaxed); }

 private:
  static std::uint32_t trigger_bits(const Config& config) {
    return adc_cr2::external_trigger_select(config.trigger) | adc_cr2::external_trigger_edge(adc_cr2::edge_rising);
  }

  // ADC off (aborts a conversion, resets the sequencer), DMA re-armed from
  // index 0, ADC on: the next trigger converts rank 1 into index 0.
  void restart_scan() {
    ScanAdc::CR2::clear(adc_cr2::adc_on | adc_cr2::dma);
    // A stream that will not let go cannot be reprogrammed; the ADC stays
    // off, no sample arrives, and the watchdog resets the board.
    if (!Stream::disable()) return;
    Stream::clear_flags(dma_flag::all);
    Stream::NDTR::write(static_cast<std::uint32_t>(dma_buffer_.size()));
    Stream::CR::set(dma_cr::enable);
    ScanAdc::SR::clear(adc_sr::overrun);
    ScanAdc::CR2::set(adc_cr2::adc_on | adc_cr2::dma);
  }

  void publish(std::size_t half_offset) {
    const std::uint32_t next = published_.load(std::memory_order_relaxed) + 1u;
    hal::PressureSample& slot = slots_[next & 1u];
    std::uint8_t valid = 0;
    for (std::size_t rank = 0; rank < ScanLength; ++rank) {
      const std::uint8_t destination = config_.scan_destinations[rank];
      slot.counts[destination] = dma_buffer_[half_offset + rank];
      valid = static_cast<std::uint8_t>(valid | (1u << destination));
    }
    if constexpr (kHasCompanion) {
      // EOC set means this trigger's conversion is in DR; reading DR clears it.
      if (CompanionAdc::SR::any(adc_sr::end_of_conversion)) {
        slot.counts[config_.companion_destination] = static_cast<std::uint16_t>(CompanionAdc::DR::read());
        valid = static_cast<std::uint8_t>(valid | (1u << config_.companion_destination));
      }
    }
    slot.valid_mask = valid;
    slot.sequence = next;
    published_.store(next, std::memory_order_release);
  }

  Config config_{};
  // Written by DMA: DTCM (not cached), see the linker script.
  alignas(4) std::array<std::uint16_t, 2 * ScanLength> dma_buffer_{};
  hal::PressureSample slots_[2]{};
  std::atomic<std::uint32_t> published_{0};
  std::uint32_t handed_out_ = 0;
  std::atomic<std::uint32_t> adc_overruns_{0};
  std::atomic<std::uint32_t> transfer_errors_{0};
  std::atomic<std::uint32_t> missed_scans_{0};
};

}  // namespace hmcl::stm32f7
