// Figures of one run, computed over its last `summary_beats` complete beats
// (after settling), as docs/formats.md ("Summary") defines them.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hmcl/calibration/sensor_calibration_procedure.hpp"
#include "hmcl/model/bench_state.hpp"
#include "hmcl/safety/gas_balance.hpp"
#include "hmcl/sim/drive/supervisor_channels.hpp"
#include "hmcl/sim/plant/pressure_channels.hpp"
#include "hmcl/sim/run/beat_waveform.hpp"
#include "hmcl/sim/scenario/hemodynamic_targets.hpp"

namespace hmcl::sim {

// The gas spaces the gas balance judges, as the summary names them (safety::kGasBalanceSpaces order).
inline constexpr std::array<const char*, safety::kGasBalanceSpaceCount> kGasSpaceNames = {"tank1", "lv_gas"};

// A limit of the bench's authority (status bits fill_limited, eject_limited,
// supply_limited) that held for a notable share of the summary window.
struct AuthorityLimit {
  const char* name;  // the status bit's name
  double fraction;   // share of the window's control periods with the bit set
  const char* hint;  // the settings that would lift it
};

// Figures of the window are NaN (null in the JSON) when it holds no complete
// beat: not measured, rather than a zero that reads as one.
struct RunSummary {
  static constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();

  double p_lv_max_mmhg = 0, p_lv_min_mmhg = 0, p_lv_mean_mmhg = 0;
  double p_ao_max_mmhg = 0, p_ao_min_mmhg = 0, p_ao_mean_mmhg = 0;
  double p_la_mean_mmhg = 0;
  double v_lv_max_ml = 0, v_lv_min_ml = 0, sv_ml = 0;
  double co_l_min = 0;  // mean aortic-valve flow over the window
  // The waveform's figures (docs/formats.md, "Waveform figures"): means over
  // the window's valve cycles (beat_waveform.hpp) and beats.
  double ejection_ms = kNotMeasured, isovolumic_contraction_ms = kNotMeasured,
         isovolumic_relaxation_ms = kNotMeasured;
  double peak_aortic_flow_percent_of_ejection = kNotMeasured, peak_p_lv_percent_of_ejection = kNotMeasured;
  double systolic_fraction = kNotMeasured;  // ejection over the cycle
  double dp_dt_max_mmhg_s = kNotMeasured, dp_dt_min_mmhg_s = kNotMeasured;  // of the true P_LV, per beat
  double p_ao_mean_pulse_fraction = kNotMeasured;  // (MAP − DBP) / (SBP − DBP)
  double aortic_regurgitant_volume_ml = kNotMeasured, mitral_regurgitant_volume_ml = kNotMeasured;  // per beat
  // The bench's true path resistances at the end of the run (the controller's
  // model may differ: plant.*_factor, events).
  double hr_bpm = 0, r_ao_dyn_s_cm5 = 0, r_sys_dyn_s_cm5 = 0, r_mitral_dyn_s_cm5 = 0;
  // Means over the window of the estimator's path resistances; NaN without
  // an estimator (open loop).
  double r_ao_estimate_mean_dyn_s_cm5 = kNotMeasured, r_sys_estimate_mean_dyn_s_cm5 = kNotMeasured,
         r_mitral_estimate_mean_dyn_s_cm5 = kNotMeasured;
  double v_lv_tracking_rmse_ml = kNotMeasured;
  double v_lv_estimate_rmse_ml = kNotMeasured;
  double v_lv_head_difference_rmse_ml = kNotMeasured;
  // (mean P_AO − mean P_LA) / (R_sys · CO) − 1: zero in a periodic steady state.
  double mean_pressure_balance_error = 0;
  double valve_switches_per_beat = 0;  // openings of g2 or g3 per beat
  // Shares of the window's control periods with each authority-limit bit set.
  double fill_limited_fraction = 0, eject_limited_fraction = 0, supply_limited_fraction = 0;
  long model_disagreement_steps = 0;   // over the whole run
  double liquid_volume_drift_ml = 0;   // max |ΣV(t) − ΣV(0)| over the whole run
  double liquid_volume_drift_rel = 0;
  int beats = 0;
  unsigned fault_code = 0;  // supervisor faults latched during the run (closed loop)
  double first_fault_s = kNotMeasured;
  // Samples of each channel the innovation gate rejected over the run; none
  // without a supervisor (open loop).
  std::optional<std::array<std::uint32_t, layout::kPressureChannelCount>> rejected_samples_per_channel;
  // The channels whose runs of rejections latched sensor_implausible (bit i: channel i).
  std::uint8_t implausible_channel_mask = 0;
  std::uint8_t gas_imbalance_space_mask = 0;  // the gas spaces gas_imbalance latched on (bit n: kGasSpaceNames[n])
  // Bench events of the simulated plant (not of the controller's estimate):
  // control periods in which a tank's true liquid was below 1 ml (ran dry:
  // its outlet would draw gas) or its gas space below 1 ml (full: liquid into
  // the gas line), per tank in the order LV, AO, LA; the first one's time.
  std::array<long, 3> tank_dry_periods{}, tank_full_periods{};
  double first_bench_event_s = kNotMeasured;
  // The true V_LV's range over the periods the controller drove the valves
  // (status running): what the safety limits on its estimate must keep in.
  double v_lv_min_under_control_ml = kNotMeasured, v_lv_max_under_control_ml = kNotMeasured;
  // The transducer calibration before the run (calibration.run).
  std::optional<calibration::CalibrationReport<double>> calibration;
  double sim_time_s = 0, wall_time_s = 0, real_time_factor = 0;
  long plant_steps = 0, plant_rhs_evaluations = 0;
  std::vector<RunSummary> sweep;

  // The authority limit that held for the largest share of the window, if
  // that share is at least 10 %; none when the window was not measured.
  std::optional<AuthorityLimit> authority_limit() const;
  // The names of the channels in implausible_channel_mask.
  std::vector<const char*> implausible_channels() const;
  // The names of the spaces in gas_imbalance_space_mask.
  std::vector<const char*> gas_imbalance_spaces() const;
  // "overpressure, sensor_implausible on p_ao_gas": the faults the run
  // latched, with the channels sensor_implausible latched on.
  std::string fault_list() const;
  // With a sweep, `fault_code` is that of every run: the main run's and the sweep's.
  nlohmann::json to_json() const;
};

// What a run gave of a target's quantity (the summary's systolic_fraction:
// the aortic valve's open time over the beat).
double achieved(const RunSummary& run, FitQuantity q);

// The whole calibration report as the summary writes it (docs/formats.md).
nlohmann::json calibration_json(const calibration::CalibrationReport<double>& report);

// Streams per-period samples, beat by beat, and reduces the last complete
// beats into a RunSummary.
class SummaryAccumulator {
 public:
  SummaryAccumulator(int summary_beats, double total_liquid_m3);

  struct Sample {
    int beat_index;
    double p_lv_pa_gauge, p_ao_pa_gauge, p_la_pa_gauge;
    double v_lv_m3, total_liquid_m3, aortic_flow_m3_per_s, mitral_flow_m3_per_s;
    double v_ref_m3, v_lv_estimate_m3, v_lv_head_difference_m3;
    bool mitral_open, aortic_open;  // the plant's heart valves (θ > 1/2)
    bool lv_inlet_open, lv_vent_open;
    unsigned status;  // serial-protocol status bits
    unsigned fault_code;
    // The estimator's path resistances (Pa·s/m³; NaN without one) and its verdict.
    double r_ao_estimate_pa_s_per_m3, r_sys_estimate_pa_s_per_m3, r_mitral_estimate_pa_s_per_m3;
    bool model_disagreement;
    double t_s;
    std::optional<SupervisorChannels> supervisor;  // none in the open loop
  };
  void add(const Sample& s);
  // The rate and the bench's true resistances the next samples run at
  // (scenario events); given before the first sample.
  struct Conditions {
    double hr_bpm, r_ao_dyn_s_cm5, r_sys_dyn_s_cm5, r_mitral_dyn_s_cm5;
  };
  void set_conditions(const Conditions& conditions) { conditions_ = conditions; }
  // Liquid conservation is watched over the whole run.
  void note_total_liquid(double total_liquid_m3);
  RunSummary finish(double sim_time_s, double wall_time_s) const;

 private:
  // A sum of the finite values given, and how many there were.
  struct FiniteSum {
    double sum = 0;
    long n = 0;
    void add(double v) {
      if (!std::isfinite(v)) return;
      sum += v;
      ++n;
    }
    void add(const FiniteSum& other) {
      sum += other.sum;
      n += other.n;
    }
    double mean() const { return n > 0 ? sum / double(n) : std::numeric_limits<double>::quiet_NaN(); }
  };
  static constexpr int kAuthorityLimitCount = 3;
  struct Beat {
    int index = -1;
    double p_lv_max = -1e300, p_lv_min = 1e300, p_ao_max = -1e300, p_ao_min = 1e300;
    double v_max = -1e300, v_min = 1e300;
    double sum_p_lv = 0, sum_p_ao = 0, sum_p_la = 0, sum_q_ao = 0;
    FiniteSum track_sq, estimate_sq, head_sq;  // squared V_LV errors
    FiniteSum r_ao_estimate, r_sys_estimate, r_mitral_estimate;
    long n = 0, switches = 0;
    long limited[kAuthorityLimitCount] = {};  // periods with each authority-limit bit
    double dp_dt_max = -1e300, dp_dt_min = 1e300;  // of P_LV, Pa/s
    double aortic_regurgitant = 0, mitral_regurgitant = 0;  // m³ through each valve backwards
    std::optional<ValveCycle> cycle;  // the one whose aortic valve opened in this beat
  };
  int summary_beats_;
  Conditions conditions_{};
  double total0_;
  std::vector<Beat> beats_;
  bool last_inlet_ = false, last_vent_ = false, have_last_ = false;
  double last_t_s_ = 0, last_p_lv_pa_ = 0;
  ValveCycleDetector valve_cycles_;
  double max_drift_ = 0;
  unsigned faults_ = 0;
  unsigned last_fault_code_ = 0;
  double first_fault_s_ = std::numeric_limits<double>::quiet_NaN();
  std::optional<std::array<std::uint32_t, layout::kPressureChannelCount>> rejected_samples_;
  std::uint8_t implausible_mask_ = 0;
  std::uint8_t gas_imbalance_mask_ = 0;
  long model_disagreement_steps_ = 0;
};

}  // namespace hmcl::sim
