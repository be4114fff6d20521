// Whether a configuration may run, judged the same on the board (every
// upload, every boot) and in hmcl-sim (every scenario): each float finite,
// each field in its range from the field table, then the relations between
// fields and the valve characteristic's grid rules below. The first
// violation is reported; field ranges come before relations.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "hmcl/config/blob_error.hpp"
#include "hmcl/config/relations.hpp"
#include "hmcl/config/visit_fields.hpp"

namespace hmcl::config {

namespace detail {

struct Check {
  DecodeError first{};
  constexpr bool failed() const noexcept { return !first.ok(); }
  // Records `error` at (field, index) unless `ok` or an earlier check failed.
  [[gnu::noinline]] constexpr void require(bool ok, BlobError error, Field field, std::size_t index = 0) noexcept {
    if (!ok && first.ok()) first = {error, field, static_cast<std::uint8_t>(index)};
  }
};

constexpr bool is_finite(float value) noexcept {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(value);
  return (bits & 0x7F80'0000u) != 0x7F80'0000u;
}

constexpr bool is_positive_zero(float value) noexcept { return std::bit_cast<std::uint32_t>(value) == 0; }

template <class V>
constexpr auto numeric(V value) noexcept {
  if constexpr (std::is_enum_v<V>) {
    return static_cast<std::underlying_type_t<V>>(value);
  } else {
    return value;
  }
}

// The grid rules of io::ValveCharacteristic: counts within the arrays, grids
// rising strictly, the current grid from 0 mA, fractions in [0, 1], zero at
// 0 mA (a closed valve does not leak), never falling with current (so the
// map inverts), some flow at full current, and every unused entry +0.
constexpr void check_valve_characteristic(const io::ValveCharacteristic<float>& map, Check& check) noexcept {
  using BE = BlobError;
  const auto currents = static_cast<std::size_t>(map.current_points);
  const auto pressures = static_cast<std::size_t>(map.pressure_points);
  for (std::size_t i = 0; i < map.current_ma.size(); ++i) {
    if (i >= currents) {
      check.require(is_positive_zero(map.current_ma[i]), BE::unused_entry_not_zero,
                    Field::valve_characteristic_current_ma, i);
    } else if (i == 0) {
      check.require(map.current_ma[0] == 0.0f, BE::out_of_range, Field::valve_characteristic_current_ma, 0);
    } else {
      check.require(map.current_ma[i] > map.current_ma[i - 1], BE::not_ascending,
                    Field::valve_characteristic_current_ma, i);
    }
  }
  for (std::size_t p = 0; p < map.pressure_diff_pa.size(); ++p) {
    if (p >= pressures) {
      check.require(is_positive_zero(map.pressure_diff_pa[p]), BE::unused_entry_not_zero,
                    Field::valve_characteristic_pressure_diff_pa, p);
    } else if (p == 0) {
      check.require(map.pressure_diff_pa[0] >= 0.0f, BE::out_of_range, Field::valve_characteristic_pressure_diff_pa,
                    0);
    } else {
      check.require(map.pressure_diff_pa[p] > map.pressure_diff_pa[p - 1], BE::not_ascending,
                    Field::valve_characteristic_pressure_diff_pa, p);
    }
  }
  for (std::size_t p = 0; p < map.fraction.size(); ++p) {
    for (std::size_t i = 0; i < map.fraction[p].size(); ++i) {
      const float f = map.fraction[p][i];
      const std::size_t index = p * io::kMaxCurrentPoints + i;
      if (p >= pressures || i >= currents) {
        check.require(is_positive_zero(f), BE::unused_entry_not_zero, Field::valve_characteristic_fraction, index);
      } else if (i == 0) {
        check.require(f == 0.0f, BE::out_of_range, Field::valve_characteristic_fraction, index);
      } else {
        check.require(f >= 0.0f && f <= 1.0f, BE::out_of_range, Field::valve_characteristic_fraction, index);
        check.require(f >= map.fraction[p][i - 1], BE::not_ascending, Field::valve_characteristic_fraction, index);
        if (i + 1 == currents) {  // a valve that never opens cannot be inverted
          check.require(f > 0.0f, BE::out_of_range, Field::valve_characteristic_fraction, index);
        }
      }
    }
  }
}

}  // namespace detail

[[nodiscard, gnu::cold]] inline DecodeError validate(const Config& c) noexcept {
  using BE = BlobError;
  detail::Check check;

  // Every float finite, first of all: the range checks assume it.
  visit_fields(
      [&](Field field, std::uint8_t index, const auto& value) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(value)>, float>) {
          check.require(detail::is_finite(value), BE::not_finite, field, index);
        }
      },
      c);
  if (check.failed()) return check.first;
  visit_fields(
      [&](Field field, std::uint8_t index, const auto& value) {
        check.require(si_range(field).contains(detail::numeric(value)), BE::out_of_range, field, index);
      },
      c);
  if (check.failed()) return check.first;

  detail::check_valve_characteristic(c.valve_characteristic, check);

  // Every protection has its channels (safety/protections.hpp).
  const safety::BlindProtection blind = safety::first_blind_protection(c.sensors.enabled_mask);
  check.require(!blind.blind, blinds(blind.protection), Field::sensors_enabled_mask, static_cast<std::size_t>(blind.channel));

  // Relations between fields, in kRelations' order.
  const auto holds = [&](Relation r, bool ok, std::size_t index = 0) {
    check.require(ok, BE::out_of_range, relation(r).field, index);
  };
  const auto& b = c.bench;
  const auto& s = c.safety;
  const auto& cal = c.calibration;
  const float compressor_gauge_pa = b.compressor_pressure_pa - b.atmospheric_pressure_pa;
  holds(Relation::compressor_above_atmosphere,
        compressor_gauge_pa > 0.0f && compressor_gauge_pa <= si_range(Field::bench_compressor_pressure_pa).hi);
  for (std::size_t v = 0; v < c.valves.size(); ++v) {
    holds(Relation::cushion_within_valve,
          c.cushion_conductances(static_cast<int>(v)) <= c.valves[v].max_conductance_kg_per_pa_s, v);
  }
  const std::array<float, 3> tank_volumes{b.lv.total_volume_m3, b.ao.total_volume_m3, b.la.total_volume_m3};
  for (std::size_t i = 0; i < c.ekf.prior_liquid_m3.size(); ++i) {
    holds(Relation::prior_liquid_within_tank, c.ekf.prior_liquid_m3[i] < tank_volumes[i], i);
  }
  // The overpressure check reads the sensors: a limit at or above the top of
  // a channel's range could never trip.
  const auto top_pa = [&](int channel) {
    const auto& ch = c.sensors.channels[static_cast<std::size_t>(channel)];
    return ch.offset_pa + ch.gain_pa_per_count * static_cast<float>(c.sensors.full_scale_counts);
  };
  bool tank_limit_visible = true;
  for (int channel = layout::kLvGasPressure; channel < layout::kPressureChannelCount; ++channel) {
    tank_limit_visible = tank_limit_visible && s.max_tank_gauge_pa < top_pa(channel);
  }
  holds(Relation::tank_limit_below_sensor_top, tank_limit_visible);
  holds(Relation::balance_limit_below_sensor_top, s.max_balance_gauge_pa < top_pa(layout::kBalancePressure));
  // (and so below the tank: safety.max_lv_volume_m3 is at most the tank's)
  holds(Relation::v_max_below_limits, c.reference.v_max_m3 < s.max_lv_volume_m3);
  holds(Relation::v_min_within_limits, c.reference.v_min_m3 > s.min_lv_volume_m3 && c.reference.v_min_m3 < c.reference.v_max_m3);
  holds(Relation::p1_ref_below_limits, c.p1_ref_gauge_pa < s.max_balance_gauge_pa && c.p1_ref_gauge_pa < s.max_tank_gauge_pa &&
                                           c.p1_ref_gauge_pa + b.atmospheric_pressure_pa < b.compressor_pressure_pa);
  // (min_lv < v_min < v_max < max_lv above: the window is not empty)
  holds(Relation::lv_window_within_tank, s.max_lv_volume_m3 <= b.lv.total_volume_m3);
  holds(Relation::calibration_hold_below_limits, cal.hold_gauge_pa < s.max_tank_gauge_pa && cal.hold_gauge_pa < s.max_balance_gauge_pa &&
                                                     cal.hold_gauge_pa < compressor_gauge_pa);
  holds(Relation::fill_within_tanks, cal.total_fill_m3 < tank_volumes[0] + tank_volumes[1] + tank_volumes[2]);
  // The runs a check waits through, as time: a channel gone or frozen is
  // blind for that long, a rejected one unjudged.
  const float period = c.control_period_s;
  holds(Relation::missing_run_within_time, float(s.max_missing_steps) * period <= kMaxMissingTimeS);
  holds(Relation::frozen_run_within_time, float(s.max_frozen_steps) * period <= kMaxFrozenTimeS);
  holds(Relation::rejected_run_within_time, float(s.max_rejected_steps) * period <= kMaxRejectedTimeS);
  return check.first;
}

}  // namespace hmcl::config
