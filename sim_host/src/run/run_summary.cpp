// The run's summary (run_summary.hpp, docs/formats.md "Summary"): samples
// reduced beat by beat over the window, its JSON, and the figure a target names.
#include "hmcl/sim/run/run_summary.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "hmcl/safety/supervisor.hpp"
#include "hmcl/telemetry/frames.hpp"
#include "hmcl/units.hpp"

namespace hmcl::sim {
namespace {

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

// The authority limits the summary reports, each with its figure and what
// would lift it; SummaryAccumulator::Beat::limited counts them in this order.
struct AuthorityLimitKind {
  std::uint16_t status_bit;
  double RunSummary::*fraction;
  const char* hint;
};
constexpr AuthorityLimitKind kAuthorityLimits[] = {
    {telemetry::status_bits::kFillLimited, &RunSummary::fill_limited_fraction,
     "raise the LA filling pressure (initial.la_gas_mmhg, or more liquid in the LA: initial.la_liquid_ml), "
     "or lower v_ref_max_ml or heart_rate_bpm, or give the vent g3 a larger valves.g_max_kg_per_pa_s[2]"},
    {telemetry::status_bits::kEjectLimited, &RunSummary::eject_limited_fraction,
     "raise p1_ref_mmhg (P_LV cannot exceed P1 minus the drop across g2), or give g2 a larger "
     "valves.g_max_kg_per_pa_s[1], or raise v_ref_min_ml"},
    {telemetry::status_bits::kSupplyLimited, &RunSummary::supply_limited_fraction,
     "raise bench.compressor_mmhg, or give g1 a larger valves.g_max_kg_per_pa_s[0]"},
};
// Below this share of the window a limit is a passing touch, not a limit.
constexpr double kAuthorityLimitShare = 0.10;  // docs/control.md §8

const char* status_bit_name(std::uint16_t mask) { return telemetry::status_bits::name(std::countr_zero(mask)); }

}  // namespace

nlohmann::json calibration_json(const calibration::CalibrationReport<double>& c) {
  const bool ok = c.phase == calibration::Phase::succeeded;
  nlohmann::json j = {{"succeeded", ok},
                      {"failure", calibration::to_string(c.failure)},
                      {"channel", c.channel < layout::kPressureChannelCount
                                      ? nlohmann::json(kPressureChannelNames[c.channel])
                                      : nlohmann::json()},
                      {"failure_value", number_or_null(c.failure == calibration::Failure::none ? RunSummary::kNotMeasured
                                                                                               : c.failure_value)},
                      {"hold_mmhg", units::pa_to_mmhg(c.hold_gauge_pa)},
                      {"head_mmhg", units::pa_to_mmhg(c.head_pa)},
                      {"duration_periods", c.periods}};
  nlohmann::json offsets = nlohmann::json::object(), spans = nlohmann::json::object();
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    offsets[kPressureChannelNames[ch]] = ok ? nlohmann::json(units::pa_to_mmhg(c.offset_pa[ch])) : nlohmann::json();
    spans[kPressureChannelNames[ch]] = ok ? nlohmann::json(100.0 * c.span_error[ch]) : nlohmann::json();
  }
  j["offset_mmhg"] = offsets;
  j["span_error_percent"] = spans;
  return j;
}

std::optional<AuthorityLimit> RunSummary::authority_limit() const {
  std::optional<AuthorityLimit> largest;
  for (const auto& kind : kAuthorityLimits) {
    const double fraction = this->*kind.fraction;
    // A NaN share (window not measured) fails both comparisons.
    if (fraction >= kAuthorityLimitShare && (!largest || fraction > largest->fraction)) {
      largest = AuthorityLimit{status_bit_name(kind.status_bit), fraction, kind.hint};
    }
  }
  return largest;
}

std::vector<const char*> RunSummary::gas_imbalance_spaces() const {
  std::vector<const char*> names;
  for (std::size_t n = 0; n < kGasSpaceNames.size(); ++n) {
    if ((gas_imbalance_space_mask >> n) & 1u) names.push_back(kGasSpaceNames[n]);
  }
  return names;
}

std::vector<const char*> RunSummary::implausible_channels() const {
  std::vector<const char*> names;
  for (int ch = 0; ch < layout::kPressureChannelCount; ++ch) {
    if ((implausible_channel_mask >> ch) & 1u) names.push_back(kPressureChannelNames[std::size_t(ch)]);
  }
  return names;
}

std::string RunSummary::fault_list() const {
  std::string names;
  for (unsigned bit = 0; bit < safety::faults::kCount; ++bit) {
    if (!(fault_code & (1u << bit))) continue;
    names += (names.empty() ? "" : ", ") + std::string(safety::faults::name(bit));
    if ((1u << bit) == safety::faults::kGasImbalance) {
      const auto spaces = gas_imbalance_spaces();
      for (std::size_t i = 0; i < spaces.size(); ++i) names += (i == 0 ? " in " : " and ") + std::string(spaces[i]);
    }
    if ((1u << bit) != safety::faults::kSensorImplausible) continue;
    const auto channels = implausible_channels();
    for (std::size_t i = 0; i < channels.size(); ++i) names += (i == 0 ? " on " : " and ") + std::string(channels[i]);
  }
  return names;
}

nlohmann::json RunSummary::to_json() const {
  // One key says whether anything faulted; each sweep entry says where.
  unsigned faults_of_every_run = fault_code;
  for (const auto& s : sweep) faults_of_every_run |= s.fault_code;
  nlohmann::json j = {
      {"p_lv_max_mmhg", number_or_null(p_lv_max_mmhg)}, {"p_lv_min_mmhg", number_or_null(p_lv_min_mmhg)},
      {"p_lv_mean_mmhg", number_or_null(p_lv_mean_mmhg)}, {"p_ao_max_mmhg", number_or_null(p_ao_max_mmhg)},
      {"p_ao_min_mmhg", number_or_null(p_ao_min_mmhg)}, {"p_ao_mean_mmhg", number_or_null(p_ao_mean_mmhg)},
      {"p_la_mean_mmhg", number_or_null(p_la_mean_mmhg)}, {"v_lv_max_ml", number_or_null(v_lv_max_ml)},
      {"v_lv_min_ml", number_or_null(v_lv_min_ml)}, {"sv_ml", number_or_null(sv_ml)},
      {"co_l_min", number_or_null(co_l_min)}, {"ejection_ms", number_or_null(ejection_ms)},
      {"isovolumic_contraction_ms", number_or_null(isovolumic_contraction_ms)},
      {"isovolumic_relaxation_ms", number_or_null(isovolumic_relaxation_ms)},
      {"peak_aortic_flow_percent_of_ejection", number_or_null(peak_aortic_flow_percent_of_ejection)},
      {"peak_p_lv_percent_of_ejection", number_or_null(peak_p_lv_percent_of_ejection)},
      {"systolic_fraction", number_or_null(systolic_fraction)},
      {"dp_dt_max_mmhg_s", number_or_null(dp_dt_max_mmhg_s)}, {"dp_dt_min_mmhg_s", number_or_null(dp_dt_min_mmhg_s)},
      {"p_ao_mean_pulse_fraction", number_or_null(p_ao_mean_pulse_fraction)},
      {"aortic_regurgitant_volume_ml", number_or_null(aortic_regurgitant_volume_ml)},
      {"mitral_regurgitant_volume_ml", number_or_null(mitral_regurgitant_volume_ml)}, {"hr_bpm", hr_bpm}, {"r_ao_dyn_s_cm5", r_ao_dyn_s_cm5},
      {"r_sys_dyn_s_cm5", r_sys_dyn_s_cm5}, {"r_mitral_dyn_s_cm5", r_mitral_dyn_s_cm5},
      {"r_ao_estimate_mean_dyn_s_cm5", number_or_null(r_ao_estimate_mean_dyn_s_cm5)},
      {"r_sys_estimate_mean_dyn_s_cm5", number_or_null(r_sys_estimate_mean_dyn_s_cm5)},
      {"r_mitral_estimate_mean_dyn_s_cm5", number_or_null(r_mitral_estimate_mean_dyn_s_cm5)},
      {"v_lv_tracking_rmse_ml", number_or_null(v_lv_tracking_rmse_ml)},
      {"v_lv_estimate_rmse_ml", number_or_null(v_lv_estimate_rmse_ml)},
      {"v_lv_head_difference_rmse_ml", number_or_null(v_lv_head_difference_rmse_ml)},
      {"mean_pressure_balance_error", number_or_null(mean_pressure_balance_error)},
      {"valve_switches_per_beat", number_or_null(valve_switches_per_beat)},
      {"model_disagreement_steps", model_disagreement_steps},
      {"liquid_volume_drift_ml", liquid_volume_drift_ml}, {"liquid_volume_drift_rel", liquid_volume_drift_rel},
      {"beats", beats}, {"fault_code", faults_of_every_run}, {"first_fault_s", number_or_null(first_fault_s)},
      {"rejected_samples_per_channel",
       rejected_samples_per_channel ? nlohmann::json(*rejected_samples_per_channel) : nlohmann::json()},
      {"implausible_channels", implausible_channels()},
      {"gas_imbalance_spaces", gas_imbalance_spaces()}, {"tank_dry_periods", tank_dry_periods},
      {"tank_full_periods", tank_full_periods}, {"first_bench_event_s", number_or_null(first_bench_event_s)},
      {"v_lv_min_under_control_ml", number_or_null(v_lv_min_under_control_ml)},
      {"v_lv_max_under_control_ml", number_or_null(v_lv_max_under_control_ml)},
      {"calibration", calibration ? calibration_json(*calibration) : nlohmann::json()},
      {"sim_time_s", sim_time_s}, {"wall_time_s", wall_time_s},
      {"real_time_factor", real_time_factor}, {"plant_steps", plant_steps},
      {"plant_rhs_evaluations", plant_rhs_evaluations}};
  for (const auto& kind : kAuthorityLimits) {
    j[std::string(status_bit_name(kind.status_bit)) + "_fraction"] = number_or_null(this->*kind.fraction);
  }
  const auto limit = authority_limit();
  j["authority_limit"] = limit ? nlohmann::json(limit->name) : nlohmann::json();
  j["authority_hint"] = limit ? nlohmann::json(limit->hint) : nlohmann::json();
  if (!sweep.empty()) {
    j["sweep"] = nlohmann::json::array();
    for (const auto& s : sweep) j["sweep"].push_back(s.to_json());
  }
  return j;
}

SummaryAccumulator::SummaryAccumulator(int summary_beats, double total_liquid_m3)
    : summary_beats_(summary_beats), total0_(total_liquid_m3) {
  static_assert(std::size(kAuthorityLimits) == kAuthorityLimitCount);
}

void SummaryAccumulator::note_total_liquid(double total_liquid_m3) {
  max_drift_ = std::max(max_drift_, std::abs(total_liquid_m3 - total0_));
}

void SummaryAccumulator::add(const Sample& s) {
  note_total_liquid(s.total_liquid_m3);
  if (s.fault_code != 0 && faults_ == 0) first_fault_s_ = s.t_s;
  faults_ |= s.fault_code;
  if (s.supervisor) {
    rejected_samples_ = s.supervisor->rejected_samples;
    // The step sensor_implausible latches (again, after a clear_faults), the
    // channels beyond the limit are the ones it latched on.
    constexpr unsigned kImplausible = safety::faults::kSensorImplausible;
    if ((s.fault_code & kImplausible) && !(last_fault_code_ & kImplausible)) {
      implausible_mask_ |= s.supervisor->implausible_mask;
    }
    gas_imbalance_mask_ |= s.supervisor->gas_imbalance_mask;
  }
  last_fault_code_ = s.fault_code;
  model_disagreement_steps_ += s.model_disagreement;
  if (beats_.empty() || beats_.back().index != s.beat_index) {
    beats_.push_back(Beat{});
    beats_.back().index = s.beat_index;
  }
  Beat& b = beats_.back();
  if (auto cycle = valve_cycles_.add(s.beat_index, s.t_s, s.mitral_open, s.aortic_open, s.aortic_flow_m3_per_s,
                                     s.p_lv_pa_gauge)) {
    for (auto it = beats_.rbegin(); it != beats_.rend(); ++it) {
      if (it->index == cycle->beat_index) {
        it->cycle = cycle;
        break;
      }
    }
  }
  if (have_last_ && s.t_s > last_t_s_) {
    const double dt = s.t_s - last_t_s_;
    const double dp_dt = (s.p_lv_pa_gauge - last_p_lv_pa_) / dt;
    b.dp_dt_max = std::max(b.dp_dt_max, dp_dt);
    b.dp_dt_min = std::min(b.dp_dt_min, dp_dt);
    b.aortic_regurgitant += std::max(0.0, -s.aortic_flow_m3_per_s) * dt;
    b.mitral_regurgitant += std::max(0.0, -s.mitral_flow_m3_per_s) * dt;
  }
  last_t_s_ = s.t_s;
  last_p_lv_pa_ = s.p_lv_pa_gauge;
  b.p_lv_max = std::max(b.p_lv_max, s.p_lv_pa_gauge);
  b.p_lv_min = std::min(b.p_lv_min, s.p_lv_pa_gauge);
  b.p_ao_max = std::max(b.p_ao_max, s.p_ao_pa_gauge);
  b.p_ao_min = std::min(b.p_ao_min, s.p_ao_pa_gauge);
  b.v_max = std::max(b.v_max, s.v_lv_m3);
  b.v_min = std::min(b.v_min, s.v_lv_m3);
  b.sum_p_lv += s.p_lv_pa_gauge;
  b.sum_p_ao += s.p_ao_pa_gauge;
  b.sum_p_la += s.p_la_pa_gauge;
  b.sum_q_ao += s.aortic_flow_m3_per_s;
  ++b.n;
  // A reference or an estimate the drive does not produce is NaN, and so is its error.
  auto square = [](double v) { return v * v; };
  b.track_sq.add(square(s.v_ref_m3 - s.v_lv_m3));
  b.estimate_sq.add(square(s.v_lv_estimate_m3 - s.v_lv_m3));
  b.head_sq.add(square(s.v_lv_head_difference_m3 - s.v_lv_m3));
  b.r_ao_estimate.add(s.r_ao_estimate_pa_s_per_m3);
  b.r_sys_estimate.add(s.r_sys_estimate_pa_s_per_m3);
  b.r_mitral_estimate.add(s.r_mitral_estimate_pa_s_per_m3);
  for (int i = 0; i < kAuthorityLimitCount; ++i) b.limited[i] += (s.status & kAuthorityLimits[i].status_bit) != 0;
  if (have_last_) b.switches += (s.lv_inlet_open && !last_inlet_) + (s.lv_vent_open && !last_vent_);
  last_inlet_ = s.lv_inlet_open;
  last_vent_ = s.lv_vent_open;
  have_last_ = true;
}

RunSummary SummaryAccumulator::finish(double sim_time_s, double wall_time_s) const {
  using units::m3_to_ml;
  using units::pa_s_m3_to_dyn_s_cm5;
  using units::pa_to_mmhg;
  RunSummary r;
  r.hr_bpm = conditions_.hr_bpm;
  r.r_ao_dyn_s_cm5 = conditions_.r_ao_dyn_s_cm5;
  r.r_sys_dyn_s_cm5 = conditions_.r_sys_dyn_s_cm5;
  r.r_mitral_dyn_s_cm5 = conditions_.r_mitral_dyn_s_cm5;
  r.fault_code = faults_;
  r.first_fault_s = first_fault_s_;
  r.rejected_samples_per_channel = rejected_samples_;
  r.implausible_channel_mask = implausible_mask_;
  r.gas_imbalance_space_mask = gas_imbalance_mask_;
  r.model_disagreement_steps = model_disagreement_steps_;
  // A beat is complete once the next one has begun; the last one never is.
  const int complete = beats_.empty() ? 0 : static_cast<int>(beats_.size()) - 1;
  const int first = std::max(0, complete - summary_beats_);
  Beat total;
  FiniteSum ejection, contraction, relaxation, flow_share, pressure_share, systolic, dp_max, dp_min, back_ao, back_mi;
  for (int i = first; i < complete; ++i) {
    const Beat& b = beats_[i];
    const double n = double(complete - first);
    // The first beat's dP/dt has no previous sample at its start; a beat of
    // one sample none at all.
    if (b.dp_dt_max > -1e300) {
      dp_max.add(pa_to_mmhg(b.dp_dt_max));
      dp_min.add(pa_to_mmhg(b.dp_dt_min));
    }
    back_ao.add(m3_to_ml(b.aortic_regurgitant));
    back_mi.add(m3_to_ml(b.mitral_regurgitant));
    if (b.cycle) {
      const ValveCycle& c = *b.cycle;
      ejection.add(1e3 * c.ejection_s);
      contraction.add(1e3 * c.isovolumic_contraction_s);
      relaxation.add(1e3 * c.isovolumic_relaxation_s);
      flow_share.add(100.0 * c.peak_aortic_flow_share);
      pressure_share.add(100.0 * c.peak_lv_pressure_share);
      systolic.add(c.ejection_s / c.cycle_s);
    }
    r.p_lv_max_mmhg += pa_to_mmhg(b.p_lv_max) / n;
    r.p_lv_min_mmhg += pa_to_mmhg(b.p_lv_min) / n;
    r.p_ao_max_mmhg += pa_to_mmhg(b.p_ao_max) / n;
    r.p_ao_min_mmhg += pa_to_mmhg(b.p_ao_min) / n;
    r.v_lv_max_ml += m3_to_ml(b.v_max) / n;
    r.v_lv_min_ml += m3_to_ml(b.v_min) / n;
    total.sum_p_lv += b.sum_p_lv;
    total.sum_p_ao += b.sum_p_ao;
    total.sum_p_la += b.sum_p_la;
    total.sum_q_ao += b.sum_q_ao;
    total.track_sq.add(b.track_sq);
    total.estimate_sq.add(b.estimate_sq);
    total.head_sq.add(b.head_sq);
    total.r_ao_estimate.add(b.r_ao_estimate);
    total.r_sys_estimate.add(b.r_sys_estimate);
    total.r_mitral_estimate.add(b.r_mitral_estimate);
    total.n += b.n;
    total.switches += b.switches;
    for (int k = 0; k < kAuthorityLimitCount; ++k) total.limited[k] += b.limited[k];
  }
  r.beats = complete - first;
  r.ejection_ms = ejection.mean();
  r.isovolumic_contraction_ms = contraction.mean();
  r.isovolumic_relaxation_ms = relaxation.mean();
  r.peak_aortic_flow_percent_of_ejection = flow_share.mean();
  r.peak_p_lv_percent_of_ejection = pressure_share.mean();
  r.systolic_fraction = systolic.mean();
  r.dp_dt_max_mmhg_s = dp_max.mean();
  r.dp_dt_min_mmhg_s = dp_min.mean();
  r.aortic_regurgitant_volume_ml = back_ao.mean();
  r.mitral_regurgitant_volume_ml = back_mi.mean();
  if (r.beats > 0) {
    r.sv_ml = r.v_lv_max_ml - r.v_lv_min_ml;
    r.valve_switches_per_beat = double(total.switches) / double(r.beats);
  }
  if (total.n > 0) {
    const double n = double(total.n);
    r.p_lv_mean_mmhg = pa_to_mmhg(total.sum_p_lv / n);
    r.p_ao_mean_mmhg = pa_to_mmhg(total.sum_p_ao / n);
    r.p_la_mean_mmhg = pa_to_mmhg(total.sum_p_la / n);
    const double pulse = r.p_ao_max_mmhg - r.p_ao_min_mmhg;
    if (pulse > 0.0) r.p_ao_mean_pulse_fraction = (r.p_ao_mean_mmhg - r.p_ao_min_mmhg) / pulse;
    const double co_m3_s = total.sum_q_ao / n;
    r.co_l_min = units::m3_per_s_to_l_per_min(co_m3_s);
    const double dp_pa = (total.sum_p_ao - total.sum_p_la) / n;
    const double r_sys_pa = units::dyn_s_cm5_to_pa_s_m3(conditions_.r_sys_dyn_s_cm5);
    r.mean_pressure_balance_error = co_m3_s > 0.0 ? dp_pa / (r_sys_pa * co_m3_s) - 1.0 : 0.0;
    for (int k = 0; k < kAuthorityLimitCount; ++k) r.*kAuthorityLimits[k].fraction = double(total.limited[k]) / n;
  }
  // NaN when nothing was summed (a mean of no samples).
  r.v_lv_tracking_rmse_ml = m3_to_ml(std::sqrt(total.track_sq.mean()));
  r.v_lv_estimate_rmse_ml = m3_to_ml(std::sqrt(total.estimate_sq.mean()));
  r.v_lv_head_difference_rmse_ml = m3_to_ml(std::sqrt(total.head_sq.mean()));
  r.r_ao_estimate_mean_dyn_s_cm5 = pa_s_m3_to_dyn_s_cm5(total.r_ao_estimate.mean());
  r.r_sys_estimate_mean_dyn_s_cm5 = pa_s_m3_to_dyn_s_cm5(total.r_sys_estimate.mean());
  r.r_mitral_estimate_mean_dyn_s_cm5 = pa_s_m3_to_dyn_s_cm5(total.r_mitral_estimate.mean());
  if (r.beats == 0) {
    // No complete beat in the window (a fault stopped the heart): nothing was
    // measured, which a zero would hide.
    for (double* figure : {&r.p_lv_max_mmhg, &r.p_lv_min_mmhg, &r.p_lv_mean_mmhg, &r.p_ao_max_mmhg,
                           &r.p_ao_min_mmhg, &r.p_ao_mean_mmhg, &r.p_la_mean_mmhg, &r.v_lv_max_ml, &r.v_lv_min_ml,
                           &r.sv_ml, &r.co_l_min, &r.mean_pressure_balance_error, &r.valve_switches_per_beat,
                           &r.fill_limited_fraction, &r.eject_limited_fraction, &r.supply_limited_fraction}) {
      *figure = RunSummary::kNotMeasured;
    }
  }
  r.liquid_volume_drift_ml = m3_to_ml(max_drift_);
  r.liquid_volume_drift_rel = max_drift_ / total0_;
  r.sim_time_s = sim_time_s;
  r.wall_time_s = wall_time_s;
  r.real_time_factor = wall_time_s > 0.0 ? sim_time_s / wall_time_s : 0.0;
  return r;
}

double achieved(const RunSummary& r, FitQuantity q) {
  switch (q) {
    case FitQuantity::heart_rate_bpm: return r.hr_bpm;
    case FitQuantity::co_l_min: return r.co_l_min;
    case FitQuantity::map_mmhg: return r.p_ao_mean_mmhg;
    case FitQuantity::sbp_mmhg: return r.p_ao_max_mmhg;
    case FitQuantity::dbp_mmhg: return r.p_ao_min_mmhg;
    case FitQuantity::systolic_fraction: return r.systolic_fraction;
  }
  return 0.0;
}

}  // namespace hmcl::sim
