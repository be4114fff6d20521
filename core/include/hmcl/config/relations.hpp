// The relations between configuration fields that validate() checks after
// every field is in its own range: one row each, naming the field its error
// names (ConfigAck: out_of_range at that field). docs/formats.md's table of
// relations is generated from this one (hmcl-export-config --tables).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hmcl/config/fields.hpp"
#include "hmcl/indexed_table.hpp"

namespace hmcl::config {

// A channel missing or frozen for longer than this is a check waiting while
// its tank is watched by one channel (P1 by none): at full g1 Tank 1 rises
// ≈ 15 mmHg in 0.1 s on the pv bench, a tank cushion at full inlet ≈ 14 mmHg
// in a millisecond (docs/safety.md, "Protections and their channels").
inline constexpr float kMaxMissingTimeS = 0.1f;
inline constexpr float kMaxFrozenTimeS = 0.1f;
// A channel the innovation gate keeps rejecting is not fused meanwhile: half
// a beat at 60 bpm at most before it is judged implausible.
inline constexpr float kMaxRejectedTimeS = 0.5f;

enum class Relation : std::uint8_t {
  compressor_above_atmosphere,
  cushion_within_valve,
  prior_liquid_within_tank,
  tank_limit_below_sensor_top,
  balance_limit_below_sensor_top,
  v_max_below_limits,
  v_min_within_limits,
  p1_ref_below_limits,
  lv_window_within_tank,
  calibration_hold_below_limits,
  fill_within_tanks,
  missing_run_within_time,
  frozen_run_within_time,
  rejected_run_within_time,
};

struct RelationSpec {
  Relation id;
  Field field;  // the field an error names
  const char* rule;
};

inline constexpr RelationSpec kRelations[] = {
    {Relation::compressor_above_atmosphere, Field::bench_compressor_pressure_pa,
     "0 < compressor_pressure_pa - atmospheric_pressure_pa <= 5000 mmHg (the key's range, gauge)"},
    {Relation::cushion_within_valve, Field::cushion_conductances,
     "cushion_conductances[v] <= valves[v].max_conductance_kg_per_pa_s"},
    {Relation::prior_liquid_within_tank, Field::ekf_prior_liquid_m3,
     "ekf.prior_liquid_m3[t] < tank t's total_volume_m3 (LV, AO, LA)"},
    {Relation::tank_limit_below_sensor_top, Field::safety_max_tank_gauge_pa,
     "safety.max_tank_gauge_pa < offset_pa + gain_pa_per_count * full_scale_counts of every tank channel (1-6)"},
    {Relation::balance_limit_below_sensor_top, Field::safety_max_balance_gauge_pa,
     "safety.max_balance_gauge_pa < offset_pa + gain_pa_per_count * full_scale_counts of P1 (channel 0)"},
    {Relation::v_max_below_limits, Field::reference_v_max_m3,
     "reference.v_max_m3 < safety.max_lv_volume_m3 (and so below bench.lv.total_volume_m3)"},
    {Relation::v_min_within_limits, Field::reference_v_min_m3,
     "safety.min_lv_volume_m3 < reference.v_min_m3 < reference.v_max_m3"},
    {Relation::p1_ref_below_limits, Field::p1_ref_gauge_pa,
     "p1_ref_gauge_pa < safety.max_balance_gauge_pa, < safety.max_tank_gauge_pa (no inlet feeds a tank from above its "
     "limit) and p1_ref_gauge_pa + atmospheric_pressure_pa < compressor_pressure_pa"},
    {Relation::lv_window_within_tank, Field::safety_max_lv_volume_m3,
     "safety.max_lv_volume_m3 <= bench.lv.total_volume_m3"},
    {Relation::calibration_hold_below_limits, Field::calibration_hold_gauge_pa,
     "calibration.hold_gauge_pa < safety.max_tank_gauge_pa, < safety.max_balance_gauge_pa and < the compressor's "
     "gauge pressure"},
    {Relation::fill_within_tanks, Field::calibration_total_fill_m3,
     "calibration.total_fill_m3 < the three tanks' total_volume_m3 summed"},
    {Relation::missing_run_within_time, Field::safety_max_missing_steps,
     "safety.max_missing_steps * control_period_s <= 0.1 s"},
    {Relation::frozen_run_within_time, Field::safety_max_frozen_steps,
     "safety.max_frozen_steps * control_period_s <= 0.1 s"},
    {Relation::rejected_run_within_time, Field::safety_max_rejected_steps,
     "safety.max_rejected_steps * control_period_s <= 0.5 s"},
};
inline constexpr std::size_t kRelationCount = std::size(kRelations);

[[nodiscard]] constexpr const RelationSpec& relation(Relation r) noexcept {
  return kRelations[static_cast<std::size_t>(r)];
}

static_assert(ids_are_indices(kRelations), "kRelations is indexed by Relation");

}  // namespace hmcl::config
