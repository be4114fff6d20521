// The validator's relations (config/relations.hpp) one at a time, and the
// protections' channels (safety/protections.hpp): every relation's clauses
// are broken alone — every other rule still met — and refused with that
// relation's own error, and met just inside their boundary and taken; every
// one of the 128 sensor masks is judged.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "config_test_support.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/units.hpp"

namespace hmcl::firmware::testing {
namespace {

using config::BlobError;
using config::DecodeError;
using config::Field;
using config::Relation;

float up(float x) { return std::nextafter(x, INFINITY); }
float down(float x) { return std::nextafter(x, -INFINITY); }
float mmhg(double p) { return float(units::mmhg_to_pa(p)); }
// The top of a channel's range as validate() computes it.
float sensor_top(const config::Config& c, int ch) {
  const auto& line = c.sensors.channels[static_cast<std::size_t>(ch)];
  return line.offset_pa + line.gain_pa_per_count * float(c.sensors.full_scale_counts);
}

// One clause of a relation: `broken` breaks it alone, `inside` meets it at its boundary.
struct Clause {
  Relation relation;
  const char* what;
  std::function<void(config::Config&)> broken, inside;
  std::size_t index = 0;
};

std::vector<Clause> clauses() {
  std::vector<Clause> all = {
      {Relation::compressor_above_atmosphere, "compressor more than 5000 mmHg above atmosphere",
       [](auto& c) { c.bench.compressor_pressure_pa = c.bench.atmospheric_pressure_pa + mmhg(5000.0) + 1.0f; },
       [](auto& c) { c.bench.compressor_pressure_pa = c.bench.atmospheric_pressure_pa + mmhg(5000.0) - 1.0f; }},
      {Relation::tank_limit_below_sensor_top, "tank limit at P_AO's top",
       [](auto& c) { c.safety.max_tank_gauge_pa = sensor_top(c, 4); },
       [](auto& c) { c.safety.max_tank_gauge_pa = down(sensor_top(c, 4)); }},
      {Relation::balance_limit_below_sensor_top, "balance limit at P1's top",
       [](auto& c) { c.safety.max_balance_gauge_pa = sensor_top(c, 0); },
       [](auto& c) { c.safety.max_balance_gauge_pa = down(sensor_top(c, 0)); }},
      {Relation::v_max_below_limits, "V_max at the LV window's top",
       [](auto& c) { c.safety.max_lv_volume_m3 = c.reference.v_max_m3; },
       [](auto& c) { c.safety.max_lv_volume_m3 = up(c.reference.v_max_m3); }},
      {Relation::v_min_within_limits, "V_min at the LV window's bottom",
       [](auto& c) { c.safety.min_lv_volume_m3 = c.reference.v_min_m3; },
       [](auto& c) { c.safety.min_lv_volume_m3 = down(c.reference.v_min_m3); }},
      {Relation::v_min_within_limits, "V_min at V_max", [](auto& c) { c.reference.v_min_m3 = c.reference.v_max_m3; },
       [](auto& c) { c.reference.v_min_m3 = down(c.reference.v_max_m3); }},
      {Relation::p1_ref_below_limits, "P1_ref at Tank 1's limit",
       [](auto& c) { c.safety.max_balance_gauge_pa = c.p1_ref_gauge_pa; },
       [](auto& c) { c.safety.max_balance_gauge_pa = up(c.p1_ref_gauge_pa); }},
      {Relation::p1_ref_below_limits, "P1_ref at the tanks' limit",
       [](auto& c) { c.safety.max_tank_gauge_pa = c.p1_ref_gauge_pa; },
       [](auto& c) { c.safety.max_tank_gauge_pa = up(c.p1_ref_gauge_pa); }},
      {Relation::p1_ref_below_limits, "P1_ref at the compressor",
       [](auto& c) { c.bench.compressor_pressure_pa = c.p1_ref_gauge_pa + c.bench.atmospheric_pressure_pa; },
       [](auto& c) { c.bench.compressor_pressure_pa = up(c.p1_ref_gauge_pa + c.bench.atmospheric_pressure_pa); }},
      {Relation::lv_window_within_tank, "LV window past the tank",
       [](auto& c) { c.safety.max_lv_volume_m3 = up(c.bench.lv.total_volume_m3); },
       [](auto& c) { c.safety.max_lv_volume_m3 = c.bench.lv.total_volume_m3; }},
      // The hold's clauses with P1_ref below the hold, so that only the hold breaks.
      {Relation::calibration_hold_below_limits, "hold at the tanks' limit",
       [](auto& c) { c.p1_ref_gauge_pa = mmhg(50.0), c.safety.max_tank_gauge_pa = c.calibration.hold_gauge_pa; },
       [](auto& c) { c.p1_ref_gauge_pa = mmhg(50.0), c.safety.max_tank_gauge_pa = up(c.calibration.hold_gauge_pa); }},
      {Relation::calibration_hold_below_limits, "hold at Tank 1's limit",
       [](auto& c) { c.p1_ref_gauge_pa = mmhg(50.0), c.safety.max_balance_gauge_pa = c.calibration.hold_gauge_pa; },
       [](auto& c) { c.p1_ref_gauge_pa = mmhg(50.0), c.safety.max_balance_gauge_pa = up(c.calibration.hold_gauge_pa); }},
      {Relation::calibration_hold_below_limits, "hold at the compressor",
       [](auto& c) {
         c.p1_ref_gauge_pa = mmhg(50.0);
         c.bench.compressor_pressure_pa = c.bench.atmospheric_pressure_pa + c.calibration.hold_gauge_pa - 1.0f;
       },
       [](auto& c) {
         c.p1_ref_gauge_pa = mmhg(50.0);
         c.bench.compressor_pressure_pa = c.bench.atmospheric_pressure_pa + c.calibration.hold_gauge_pa + 1.0f;
       }},
      {Relation::fill_within_tanks, "stated fill the tanks' volume",
       [](auto& c) {
         c.calibration.total_fill_m3 = c.bench.lv.total_volume_m3 + c.bench.ao.total_volume_m3 + c.bench.la.total_volume_m3;
       },
       [](auto& c) {
         c.calibration.total_fill_m3 =
             down(c.bench.lv.total_volume_m3 + c.bench.ao.total_volume_m3 + c.bench.la.total_volume_m3);
       }},
      {Relation::missing_run_within_time, "missing run of 101 ms", [](auto& c) { c.safety.max_missing_steps = 101; },
       [](auto& c) { c.safety.max_missing_steps = 100; }},
      {Relation::frozen_run_within_time, "frozen run of 101 ms", [](auto& c) { c.safety.max_frozen_steps = 101; },
       [](auto& c) { c.safety.max_frozen_steps = 100; }},
      {Relation::rejected_run_within_time, "rejected run of 501 ms", [](auto& c) { c.safety.max_rejected_steps = 501; },
       [](auto& c) { c.safety.max_rejected_steps = 500; }},
  };
  for (int v = 0; v < layout::kGasValveCount; ++v) {
    all.push_back({Relation::cushion_within_valve, "cushion conductance above its valve's",
                   [v](auto& c) { c.cushion_conductances(v) = up(c.valves[std::size_t(v)].max_conductance_kg_per_pa_s); },
                   [v](auto& c) { c.cushion_conductances(v) = c.valves[std::size_t(v)].max_conductance_kg_per_pa_s; },
                   std::size_t(v)});
  }
  for (int t = 0; t < 3; ++t) {
    all.push_back({Relation::prior_liquid_within_tank, "prior liquid filling its tank",
                   [t](auto& c) { c.ekf.prior_liquid_m3[std::size_t(t)] = c.bench.tank(t).total_volume_m3; },
                   [t](auto& c) { c.ekf.prior_liquid_m3[std::size_t(t)] = down(c.bench.tank(t).total_volume_m3); },
                   std::size_t(t)});
  }
  return all;
}

TEST(ConfigRelations, EachClauseBrokenAloneIsRefusedWithItsOwnErrorAndMetAtItsBoundaryIsTaken) {
  const config::Config good = pv_config();
  ASSERT_TRUE(config::validate(good).ok()) << describe(config::validate(good));
  std::set<Relation> covered;
  for (const Clause& clause : clauses()) {
    const DecodeError expected{BlobError::out_of_range, config::relation(clause.relation).field,
                               static_cast<std::uint8_t>(clause.index)};
    config::Config broken = good;
    clause.broken(broken);
    EXPECT_EQ(config::validate(broken), expected)
        << clause.what << ": got " << describe(config::validate(broken)) << ", expected " << describe(expected);
    config::Config inside = good;
    clause.inside(inside);
    EXPECT_TRUE(config::validate(inside).ok()) << clause.what << " at its boundary: " << describe(config::validate(inside));
    covered.insert(clause.relation);
  }
  EXPECT_EQ(covered.size(), config::kRelationCount) << "a relation of kRelations with no clause tested";
}

// A compressor at atmospheric breaks P1_ref's relation too (P1_ref is at
// least 0): the error names the compressor, whose relation comes first.
TEST(ConfigRelations, ACompressorAtAtmosphereIsNamed) {
  config::Config c = pv_config();
  c.bench.compressor_pressure_pa = c.bench.atmospheric_pressure_pa;
  EXPECT_EQ(config::validate(c), (DecodeError{BlobError::out_of_range, Field::bench_compressor_pressure_pa, 0}));
}

// The protections' channels as docs/safety.md states them, pinned here (a
// channel dropped from a protection's row would leave it blind unseen).
TEST(Protections, EachNamesTheChannelsItReads) {
  using safety::Protection;
  EXPECT_EQ(safety::spec(Protection::tank_overpressure).channels, 0x7E);
  EXPECT_EQ(safety::spec(Protection::supply_overpressure).channels, 0x01);
  EXPECT_EQ(safety::spec(Protection::head_cross_check).channels, 0x7E);
  EXPECT_EQ(safety::spec(Protection::liquid_balance).channels, 0x7E);
  EXPECT_EQ(safety::spec(Protection::gas_balance).channels, 0x07);
  EXPECT_EQ(safety::spec(Protection::lv_volume_window).channels, 0x06);
  EXPECT_EQ(safety::spec(Protection::ordered_venting).channels, 0x7E);
}

// Every mask but all seven leaves a protection blind. The error names the
// first blind protection of the table and the lowest channel it lacks: a
// tank channel missing blinds tank_overpressure first, P1 alone
// supply_overpressure.
TEST(Protections, EveryMaskButAllSevenIsRefusedNamingTheProtectionAndTheChannel) {
  const config::Config good = pv_config();
  for (unsigned mask = 0; mask < 128; ++mask) {
    config::Config c = good;
    c.sensors.enabled_mask = static_cast<std::uint8_t>(mask);
    const DecodeError error = config::validate(c);
    if (mask == 0x7F) {
      EXPECT_TRUE(error.ok()) << describe(error);
      continue;
    }
    if (mask == 0) {
      EXPECT_EQ(error, (DecodeError{BlobError::out_of_range, Field::sensors_enabled_mask, 0})) << "the field's range";
      continue;
    }
    DecodeError expected{BlobError::blinds_supply_overpressure, Field::sensors_enabled_mask, 0};
    for (int ch = 1; ch < 7; ++ch) {
      if (!((mask >> ch) & 1u)) {
        expected = {BlobError::blinds_tank_overpressure, Field::sensors_enabled_mask, std::uint8_t(ch)};
        break;
      }
    }
    EXPECT_EQ(error, expected) << "mask 0x" << std::hex << mask << ": " << describe(error);
  }
  config::Config c = good;
  c.sensors.enabled_mask = 0x3F;
  EXPECT_EQ(describe(config::validate(c)), "sensors.enabled_mask: blinds_tank_overpressure: channel 6 not enabled");
}

TEST(ConfigRelations, FieldsThatCouldSwitchACheckOffAreBounded) {
  const config::Config good = pv_config();
  struct Bound {
    const char* what;
    Field field;
    std::function<void(config::Config&, bool)> set;  // true: just outside
  };
  const std::vector<Bound> bounds = {
      {"innovation gate", Field::ekf_innovation_gate_sigma,
       [](auto& c, bool out) { c.ekf.innovation_gate_sigma = out ? up(20.0f) : 20.0f; }},
      {"fill allowance", Field::safety_max_fill_error_m3,
       [](auto& c, bool out) { c.safety.max_fill_error_m3 = out ? up(float(units::kM3PerMl * 20.0)) : float(units::kM3PerMl * 20.0); }},
      {"stated fill", Field::calibration_total_fill_m3,
       [](auto& c, bool out) { c.calibration.total_fill_m3 = out ? 0.0f : up(0.0f); }},
  };
  for (const Bound& b : bounds) {
    config::Config c = good;
    b.set(c, false);
    EXPECT_TRUE(config::validate(c).ok()) << b.what << " at its bound: " << describe(config::validate(c));
    b.set(c, true);
    EXPECT_EQ(config::validate(c), (DecodeError{BlobError::out_of_range, b.field, 0})) << b.what;
  }
}

// The board's front end: each channel's line within the calibration's own
// bounds of -20..300 mmHg, and the frozen-code check on.
TEST(ConfigRelations, ABoardRefusesATransducerLineItsFrontEndCannotGive) {
  const config::BoardConstraints board{1.0e-3f, 4095, 4095, 165.0f, mmhg(-20.0), mmhg(300.0)};
  const config::Config good = pv_config();
  ASSERT_TRUE(config::check_board(good, board).ok()) << describe(config::check_board(good, board));
  for (int ch = 0; ch < 7; ++ch) {
    config::Config c = good;
    auto& line = c.sensors.channels[std::size_t(ch)];
    line.offset_pa = board.sensor_bottom_gauge_pa + 0.99f * c.calibration.max_offset_pa;
    EXPECT_TRUE(config::check_board(c, board).ok()) << "channel " << ch << " offset within the calibration's bound";
    line.offset_pa = board.sensor_bottom_gauge_pa - 1.01f * c.calibration.max_offset_pa;
    EXPECT_EQ(config::check_board(c, board), (DecodeError{BlobError::board_mismatch, Field::sensors_offset_pa, std::uint8_t(ch)}));
    c = good;
    c.sensors.channels[std::size_t(ch)].offset_pa = 1.0e30f;
    EXPECT_EQ(config::check_board(c, board).field, Field::sensors_offset_pa);
    c = good;
    c.sensors.channels[std::size_t(ch)].gain_pa_per_count *= 1.0f + 1.5f * c.calibration.max_span_error;
    EXPECT_EQ(config::check_board(c, board),
              (DecodeError{BlobError::board_mismatch, Field::sensors_gain_pa_per_count, std::uint8_t(ch)}));
    c.sensors.channels[std::size_t(ch)].gain_pa_per_count = good.sensors.channels[std::size_t(ch)].gain_pa_per_count *
                                                            (1.0f + 0.5f * c.calibration.max_span_error);
    EXPECT_TRUE(config::check_board(c, board).ok()) << "channel " << ch << " gain within the span bound";
  }
  config::Config c = good;
  c.safety.max_frozen_steps = 0;
  EXPECT_TRUE(config::validate(c).ok()) << "the host may switch it off (noiseless sensors)";
  EXPECT_EQ(config::check_board(c, board), (DecodeError{BlobError::board_mismatch, Field::safety_max_frozen_steps, 0}));
}

}  // namespace
}  // namespace hmcl::firmware::testing
