// Start-up calibration of the seven pressure transducers from the bench's own
// states (docs/control.md §9). The bench starts at rest: every gas space at
// atmospheric pressure, the liquid levels settled (the three tanks join at
// their bottoms, so their heads are equal), the total fill stated by the user.
//
//   zero        vents open, inlets and supply shut: every gas channel reads
//               its offset; every bottom channel its offset plus the common
//               head H = V_fill / Σ_t (1/k_t)  (k_t: head per volume, eq. 4)
//   pressurize  vents shut, every cushion joined to Tank 1, the supply
//               bringing all of them to one pressure P_c
//   hold        supply shut: every channel reads (1 + s_i)·P_c plus what it
//               read at zero, so its span error s_i is its rise over the
//               gas channels' median rise
//   vent        inlets shut, the cushions vented back to atmosphere
//   zero check  the zero readings again: a channel that moved since is
//               drifting, or the liquid moved
//
// The liquid must not move between the zero and the hold windows (a
// millilitre is 0.037 mmHg of LV head). The tanks' bottoms are joined by the
// heart valves and R_sys, so the three cushions are filled and vented
// through conductances that give each the same time constant
// C_t / g_t (C_t = V_gas,t / (R·T)): their pressures then rise and fall
// together whatever Tank 1 does, and no head difference ever drives a flow.
//
// Every sum is over ADC counts in integers, so the float core on the M7 and
// on the host compute the same result bit for bit.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "hmcl/calibration/calibration_report.hpp"
#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/io/sensor_sample.hpp"
#include "hmcl/model/bench_model.hpp"

namespace hmcl::calibration {

// The phases' lengths, in seconds of control periods. A cushion's time
// constant on the default bench is ≤ 0.25 s, so each step is ≥ 6 of them.
inline constexpr double kSettleS = 0.5;
inline constexpr double kWindowS = 2.0;
inline constexpr double kPressurizeS = 3.0;
inline constexpr double kHoldSettleS = 1.5;
inline constexpr double kVentS = 2.5;
// The supply opens in proportion to the gas's shortfall below P_c over this band.
inline constexpr double kSupplyBandPa = 1333.22;  // 10 mmHg
// At the end of the pressurize step the gas is within this of P_c, or the bench leaks.
inline constexpr double kPressureReachedPa = 666.61;  // 5 mmHg
// A window's scatter beyond this many times the configured σ is noise, not a bench.
inline constexpr double kMaxNoiseFactor = 4.0;

// One window's sums, per channel, in counts (exact integers).
struct WindowSums {
  std::array<std::uint32_t, layout::kPressureChannelCount> first_half{};
  std::array<std::uint32_t, layout::kPressureChannelCount> sum{};
  std::array<std::uint64_t, layout::kPressureChannelCount> sum_squares{};
  std::array<std::uint16_t, layout::kPressureChannelCount> usable{};  // samples summed
};

// What a window measured, per channel, in gauge Pa of the calibration in effect.
template <typename T>
struct WindowReading {
  std::array<T, layout::kPressureChannelCount> mean_pa{};
  std::array<T, layout::kPressureChannelCount> change_pa{};  // second half's mean − first half's
  std::array<T, layout::kPressureChannelCount> sigma_pa{};
};

template <typename T>
class SensorCalibrationProcedure {
 public:
  bool active() const {
    const Phase p = report_.phase;
    return p != Phase::idle && p != Phase::succeeded && p != Phase::failed;
  }
  const CalibrationReport<T>& report() const { return report_; }

  // The settings hold until the procedure ends (the configuration cannot
  // change meanwhile: uploads are refused while it is active).
  [[gnu::cold]] void begin(const CalibrationSettings<T>& settings, const model::BenchParameters<T>& bench,
             const io::SensorCalibration<T>& sensors, T control_period_s) {
    report_ = {};
    sums_ = {};
    settings_ = settings;
    period_in_phase_ = 0;
    if (!(settings.total_fill_m3 > T(0))) {
      fail(Failure::fill_not_stated, kNoChannel, T(0));
      return;
    }
    if (!enabled(sensors, model::kBalancePressure)) {  // the supply is regulated on P1
      fail(Failure::channel_missing, model::kBalancePressure, T(0));
      return;
    }
    report_.head_pa = bench.common_head_pa(settings.total_fill_m3);
    settle_periods_ = periods(kSettleS, control_period_s);
    window_periods_ = periods(kWindowS, control_period_s);
    pressurize_periods_ = periods(kPressurizeS, control_period_s);
    hold_settle_periods_ = periods(kHoldSettleS, control_period_s);
    vent_periods_ = periods(kVentS, control_period_s);
    enter(Phase::settle);
  }

  void abort(Failure why, std::uint8_t channel = kNoChannel, T value = T(0)) {
    if (active()) fail(why, channel, value);
  }

  // One period: the sample of this period in, the conductances wanted until
  // the next out. `gauge_pa` is the sample through the calibration in effect.
  // Cold (optimised for size): it runs only while calibrating, never in the
  // control loop's step.
  [[gnu::cold]] model::GasConductances<T> step(const model::BenchParameters<T>& bench,
                                 const io::SensorCalibration<T>& sensors,
                                 const std::array<T, layout::kPressureChannelCount>& sigma_pa,
                                 const model::GasConductances<T>& g_max, const io::SensorSample& sample,
                                 const model::BenchPressures<T>& gauge_pa) {
    ++report_.periods;
    ++period_in_phase_;
    switch (report_.phase) {
      case Phase::settle:
        if (period_in_phase_ >= settle_periods_) enter(Phase::zero);
        break;
      case Phase::zero:
        if (accumulate(sensors, sample) && window_reading(sensors, sigma_pa, zero_)) enter(Phase::pressurize);
        break;
      case Phase::pressurize:
        if (period_in_phase_ >= pressurize_periods_) {
          const T shortfall = settings_.hold_gauge_pa - highest_gas_rise(gauge_pa);
          if (shortfall > T(kPressureReachedPa)) {
            fail(Failure::pressure_not_reached, model::kBalancePressure, shortfall);
          } else {
            enter(Phase::hold_settle);
          }
        }
        break;
      case Phase::hold_settle:
        if (period_in_phase_ >= hold_settle_periods_) enter(Phase::hold);
        break;
      case Phase::hold:
        if (accumulate(sensors, sample) && window_reading(sensors, sigma_pa, hold_, Failure::leak)) {
          enter(Phase::vent);
        }
        break;
      case Phase::vent:
        if (period_in_phase_ >= vent_periods_) enter(Phase::zero_check);
        break;
      case Phase::zero_check:
        if (accumulate(sensors, sample) && window_reading(sensors, sigma_pa, zero_check_)) {
          finish(sensors);
        }
        break;
      default:
        break;
    }
    return conductances(bench, g_max, gauge_pa);
  }

  // The transducers' lines with this calibration's result folded in:
  // P_true = (P_read − offset) / (1 + s).
  [[gnu::cold]] io::SensorCalibration<T> calibrated(const io::SensorCalibration<T>& before) const {
    io::SensorCalibration<T> after = before;
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
      if (!enabled(before, ch)) continue;
      const T scale = T(1) + report_.span_error[ch];
      after.channels[ch].offset_pa = (before.channels[ch].offset_pa - report_.offset_pa[ch]) / scale;
      after.channels[ch].gain_pa_per_count = before.channels[ch].gain_pa_per_count / scale;
    }
    return after;
  }

 private:
  static std::uint32_t periods(double seconds, T control_period_s) {
    const T n = T(seconds) / control_period_s + T(0.5);
    return n < T(2) ? 2u : static_cast<std::uint32_t>(n);
  }
  static bool enabled(const io::SensorCalibration<T>& sensors, int ch) { return (sensors.enabled_mask >> ch) & 1u; }

  void enter(Phase p) {
    report_.phase = p;
    period_in_phase_ = 0;
    sums_ = {};
  }
  void fail(Failure why, std::uint8_t channel, T value) {
    report_.failure = why;
    report_.channel = channel;
    report_.failure_value = value;
    enter(Phase::failed);
  }

  // Adds the sample to the window; true once the window is complete.
  bool accumulate(const io::SensorCalibration<T>& sensors, const io::SensorSample& sample) {
    const bool first_half = period_in_phase_ <= window_periods_ / 2;
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
      if (!sensors.usable(ch, sample)) continue;
      const std::uint32_t c = sample.counts[ch];
      sums_.sum[ch] += c;
      if (first_half) sums_.first_half[ch] += c;
      sums_.sum_squares[ch] += std::uint64_t{c} * c;
      ++sums_.usable[ch];
    }
    return period_in_phase_ >= window_periods_;
  }

  // The window's means; false (and failed) if a channel was missing, moved or
  // noisy. A reading that moved names the channel that moved most (in the
  // hold every gas space is joined, so a leak lowers them all alike: the
  // channel named need not be the leaking cushion's).
  [[gnu::cold, gnu::noinline]] bool window_reading(const io::SensorCalibration<T>& sensors,
                                                   const std::array<T, layout::kPressureChannelCount>& sigma_pa,
                                                   WindowReading<T>& out, Failure moved = Failure::unstable) {
    const std::uint32_t n_first = window_periods_ / 2, n_second = window_periods_ - n_first;
    int most_moved = -1;
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
      if (!enabled(sensors, ch)) continue;
      if (sums_.usable[ch] != window_periods_) {
        fail(Failure::channel_missing, std::uint8_t(ch), T(window_periods_ - sums_.usable[ch]));
        return false;
      }
      const auto& line = sensors.channels[ch];
      const T n = T(window_periods_);
      const T mean_counts = T(sums_.sum[ch]) / n;
      const T first = T(sums_.first_half[ch]) / T(n_first);
      const T second = T(sums_.sum[ch] - sums_.first_half[ch]) / T(n_second);
      // Σc² − (Σc)²/n in integers: exact, and never negative.
      const std::uint64_t s = sums_.sum[ch];
      const std::uint64_t scatter_n = sums_.sum_squares[ch] * window_periods_ - s * s;
      const T variance_counts = T(scatter_n) / (n * n);
      out.mean_pa[ch] = line.offset_pa + line.gain_pa_per_count * mean_counts;
      out.change_pa[ch] = line.gain_pa_per_count * (second - first);
      out.sigma_pa[ch] = line.gain_pa_per_count * sqrt_nonnegative(variance_counts);
      if (!(abs(out.change_pa[ch]) <= settings_.max_reading_change_pa) &&
          (most_moved < 0 || !(abs(out.change_pa[ch]) <= abs(out.change_pa[most_moved])))) {
        most_moved = ch;
      }
    }
    if (most_moved >= 0) {
      fail(moved, std::uint8_t(most_moved), out.change_pa[most_moved]);
      return false;
    }
    // Scatter only of readings that held still (a ramp is scatter too).
    for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
      if (enabled(sensors, ch) && !(out.sigma_pa[ch] <= T(kMaxNoiseFactor) * sigma_pa[ch])) {
        fail(Failure::noisy, std::uint8_t(ch), out.sigma_pa[ch]);
        return false;
      }
    }
    return true;
  }

  [[gnu::cold, gnu::noinline]] void finish(const io::SensorCalibration<T>& sensors) {
    const CalibrationSettings<T>& settings = settings_;
    using namespace model;
    // The zero windows agree (Tank 1 stays at P_c: only the tanks' channels).
    for (int ch = 1; ch < kPressureChannelCount; ++ch) {
      if (!enabled(sensors, ch)) continue;
      const T moved = zero_check_.mean_pa[ch] - zero_.mean_pa[ch];
      if (!(abs(moved) <= settings.max_reading_change_pa)) {
        fail(Failure::zero_moved, std::uint8_t(ch), moved);
        return;
      }
    }
    // P_c: the median rise of the gas channels (one broken channel cannot move it).
    std::array<T, 4> rises{};
    int gas = 0;
    for (int ch : {int(kBalancePressure), int(kLvGasPressure), int(kAoGasPressure), int(kLaGasPressure)}) {
      if (enabled(sensors, ch)) rises[gas++] = hold_.mean_pa[ch] - zero_.mean_pa[ch];
    }
    if (gas == 0) {
      fail(Failure::channel_missing, kBalancePressure, T(0));
      return;
    }
    for (int i = 1; i < gas; ++i) {  // insertion sort of ≤ 4
      for (int j = i; j > 0 && rises[j - 1] > rises[j]; --j) {
        const T t = rises[j];
        rises[j] = rises[j - 1];
        rises[j - 1] = t;
      }
    }
    const T p_c = gas % 2 ? rises[gas / 2] : (rises[gas / 2 - 1] + rises[gas / 2]) / T(2);
    report_.hold_gauge_pa = p_c;

    for (int ch = 0; ch < kPressureChannelCount; ++ch) {
      if (!enabled(sensors, ch)) continue;
      const T rise = hold_.mean_pa[ch] - zero_.mean_pa[ch];
      if (!(rise > T(0.5) * p_c)) {
        fail(Failure::stuck, std::uint8_t(ch), rise);
        return;
      }
      const T span_error = rise / p_c - T(1);
      if (!(abs(span_error) <= settings.max_span_error)) {
        fail(Failure::span_out_of_range, std::uint8_t(ch), span_error);
        return;
      }
      const bool bottom = ch != kBalancePressure && ch % 2 == 0;  // kLvPressure, kAoPressure, kLaPressure
      const T offset = zero_.mean_pa[ch] - (bottom ? (T(1) + span_error) * report_.head_pa : T(0));
      if (!(abs(offset) <= settings.max_offset_pa)) {
        fail(Failure::offset_out_of_range, std::uint8_t(ch), offset);
        return;
      }
      report_.span_error[ch] = span_error;
      report_.offset_pa[ch] = offset;
    }
    enter(Phase::succeeded);
  }

  // What each phase does with the valves.
  model::GasConductances<T> conductances(const model::BenchParameters<T>& bench,
                                         const model::GasConductances<T>& g_max,
                                         const model::BenchPressures<T>& gauge_pa) const {
    using namespace model;
    GasConductances<T> g = GasConductances<T>::Zero();
    switch (report_.phase) {
      case Phase::pressurize:
      case Phase::hold_settle:
      case Phase::hold:
        matched(bench, g_max, g, true);
        if (report_.phase == Phase::pressurize) {
          // On the highest gas reading: a transducer that reads low (stuck,
          // disconnected) cannot drive the bench above P_c.
          T open = (settings_.hold_gauge_pa - highest_gas_rise(gauge_pa)) / T(kSupplyBandPa);
          open = open < T(0) ? T(0) : (open > T(1) ? T(1) : open);
          g[kSupplyValve] = open * g_max[kSupplyValve];
        }
        break;
      case Phase::vent:
        matched(bench, g_max, g, false);
        break;
      default:  // settle, the zero windows, and the end: the safe state
        for_each_index<kGasValveCount>([&](auto v) {
          if constexpr (is_vent(v)) g[v] = g_max[v];
        });
        break;
    }
    return g;
  }

  // The highest of the gas channels' rises over their zero readings.
  T highest_gas_rise(const model::BenchPressures<T>& gauge_pa) const {
    using namespace model;
    T highest = gauge_pa[kBalancePressure] - zero_.mean_pa[kBalancePressure];
    for (int ch : {int(kLvGasPressure), int(kAoGasPressure), int(kLaGasPressure)}) {
      const T p = gauge_pa[ch] - zero_.mean_pa[ch];
      if (p > highest) highest = p;
    }
    return highest;
  }

  // The cushions' inlets (or vents) at one time constant: each C_t / τ with
  // τ the slowest cushion's at its valve's full opening.
  void matched(const model::BenchParameters<T>& bench, const model::GasConductances<T>& g_max,
               model::GasConductances<T>& g, bool inlets) const {
    using namespace model;
    std::array<T, kLiquidTankCount> capacitance{};
    std::array<int, kLiquidTankCount> valve{};
    T tau = T(0);
    for (int t = 0; t < kLiquidTankCount; ++t) {
      const LiquidTankGeometry<T>& tank = bench.tank(t);
      const T liquid = report_.head_pa / bench.head_per_volume(tank);
      capacitance[t] = (tank.total_volume_m3 - liquid) / bench.rt();
      valve[t] = cushion_valve(t, inlets);
      const T tau_t = capacitance[t] / g_max[valve[t]];
      if (tau_t > tau) tau = tau_t;
    }
    for (int t = 0; t < kLiquidTankCount; ++t) g[valve[t]] = capacitance[t] / tau;
  }

  static int cushion_valve(int tank, bool inlet) {
    using namespace model;
    constexpr int kInlets[kLiquidTankCount] = {kLvInletValve, kAoInletValve, kLaInletValve};
    constexpr int kVents[kLiquidTankCount] = {kLvVentValve, kAoVentValve, kLaVentValve};
    return inlet ? kInlets[tank] : kVents[tank];
  }

  static T abs(T v) { return v < T(0) ? -v : v; }
  static T sqrt_nonnegative(T v) { return v > T(0) ? std::sqrt(v) : T(0); }

  CalibrationReport<T> report_{};
  WindowSums sums_{};
  WindowReading<T> zero_{}, hold_{}, zero_check_{};
  CalibrationSettings<T> settings_{};
  std::uint32_t period_in_phase_ = 0;
  std::uint32_t settle_periods_ = 0, window_periods_ = 0, pressurize_periods_ = 0, hold_settle_periods_ = 0,
                vent_periods_ = 0;
};

}  // namespace hmcl::calibration
