// A run's summary as hmcl-sim prints it for a person (without --quiet): the
// figures of the window, the calibration, what the supervisor rejected, bench
// events, authority limits, the targets met, and each sweep run on a line.
#include "hmcl/sim/run/summary_printout.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "hmcl/units.hpp"

namespace hmcl::sim {
namespace {

// "FAULT at t = 6.050 s: sensor_implausible on p_ao_gas — " before the
// figures of a run the supervisor stopped; empty for one it did not.
std::string fault_mark(const RunSummary& r) {
  if (r.fault_code == 0) return "";
  char time[32];
  std::snprintf(time, sizeof time, "%.3f", r.first_fault_s);
  return "FAULT at t = " + std::string(time) + " s: " + r.fault_list() + " — ";
}

}  // namespace

void print_summary(const Scenario& s, const RunSummary& r) {
  if (r.fault_code != 0) {
    std::printf("%sthe valves went to the safe state; the figures below are not of a controlled run\n",
                fault_mark(r).c_str());
  }
  std::printf("scenario %s: %d beats at %.0f bpm (R_AO %.0f, R_sys %.0f dyn·s/cm⁵)\n", s.name.c_str(), r.beats,
              r.hr_bpm, r.r_ao_dyn_s_cm5, r.r_sys_dyn_s_cm5);
  if (r.beats == 0) {
    std::printf("  no complete beat in the summary window: pressures, volumes and flows not measured\n");
  } else {
    std::printf("  P_LV %.1f / %.1f mmHg   P_AO %.1f / %.1f mmHg   P_LA mean %.1f mmHg\n", r.p_lv_max_mmhg,
                r.p_lv_min_mmhg, r.p_ao_max_mmhg, r.p_ao_min_mmhg, r.p_la_mean_mmhg);
    std::printf("  V_LV %.1f / %.1f ml   SV %.1f ml   CO %.2f L/min\n", r.v_lv_max_ml, r.v_lv_min_ml, r.sv_ml,
                r.co_l_min);
    // NaN figures (no valve cycle seen) print as "nan": not measured.
    std::printf("  beat: ejection %.0f ms (systolic %.0f %%)   isovolumic contraction %.0f ms, relaxation %.0f ms\n"
                "  peak aortic flow at %.0f %%, peak P_LV at %.0f %% of ejection   dP/dt %+.0f / %+.0f mmHg/s\n"
                "  means P_LV %.1f, P_AO %.1f (DBP + %.2f·PP), P_LA %.1f mmHg   regurgitation AO %.2f, mitral %.2f ml\n",
                r.ejection_ms, 100.0 * r.systolic_fraction, r.isovolumic_contraction_ms, r.isovolumic_relaxation_ms,
                r.peak_aortic_flow_percent_of_ejection, r.peak_p_lv_percent_of_ejection, r.dp_dt_max_mmhg_s,
                r.dp_dt_min_mmhg_s, r.p_lv_mean_mmhg, r.p_ao_mean_mmhg, r.p_ao_mean_pulse_fraction, r.p_la_mean_mmhg,
                r.aortic_regurgitant_volume_ml, r.mitral_regurgitant_volume_ml);
  }
  if (std::isfinite(r.r_ao_estimate_mean_dyn_s_cm5)) {
    std::printf("  R estimated (mean) / bench: R_AO %.1f / %.1f   R_sys %.0f / %.0f   R_mitral %.1f / %.1f dyn·s/cm⁵\n",
                r.r_ao_estimate_mean_dyn_s_cm5, r.r_ao_dyn_s_cm5, r.r_sys_estimate_mean_dyn_s_cm5, r.r_sys_dyn_s_cm5,
                r.r_mitral_estimate_mean_dyn_s_cm5, r.r_mitral_dyn_s_cm5);
  }
  if (r.calibration) {
    std::string offsets, spans;
    char cell[48];
    for (int ch = 0; ch < hmcl::layout::kPressureChannelCount; ++ch) {
      std::snprintf(cell, sizeof cell, "%s%s %+.2f", ch ? ", " : "", kPressureChannelNames[ch],
                    hmcl::units::pa_to_mmhg(r.calibration->offset_pa[ch]));
      offsets += cell;
      std::snprintf(cell, sizeof cell, "%s%s %+.2f", ch ? ", " : "", kPressureChannelNames[ch],
                    100.0 * r.calibration->span_error[ch]);
      spans += cell;
    }
    std::printf("  calibration (%.1f s, hold %.1f mmHg): offsets mmHg %s\n"
                "                spans %% %s\n",
                r.calibration->periods * s.control_period_s, hmcl::units::pa_to_mmhg(r.calibration->hold_gauge_pa),
                offsets.c_str(), spans.c_str());
  }
  if (r.model_disagreement_steps > 0) {
    std::printf("  model disagreement in %ld step%s: the estimator relearned the bench's resistances\n",
                r.model_disagreement_steps, r.model_disagreement_steps == 1 ? "" : "s");
  }
  if (r.rejected_samples_per_channel) {
    std::string rejected;  // "p_ao_gas 14000, p_ao 3": the channels with any
    for (std::size_t ch = 0; ch < r.rejected_samples_per_channel->size(); ++ch) {
      if (const auto n = (*r.rejected_samples_per_channel)[ch]; n != 0) {
        rejected += (rejected.empty() ? "" : ", ") + std::string(kPressureChannelNames[ch]) + " " +
                    std::to_string(n);
      }
    }
    if (!rejected.empty()) std::printf("  samples the innovation gate rejected: %s\n", rejected.c_str());
  }
  constexpr const char* kTanks[3] = {"LV", "AO", "LA"};
  for (int tank = 0; tank < 3; ++tank) {
    // The simulated bench itself, whatever the controller believed.
    if (r.tank_dry_periods[tank] > 0) {
      std::printf("  BENCH EVENT: the %s tank ran dry (true liquid under 1 ml) in %ld periods\n", kTanks[tank],
                  r.tank_dry_periods[tank]);
    }
    if (r.tank_full_periods[tank] > 0) {
      std::printf("  BENCH EVENT: the %s tank ran full (true gas space under 1 ml) in %ld periods\n", kTanks[tank],
                  r.tank_full_periods[tank]);
    }
  }
  if (std::isfinite(r.first_bench_event_s)) std::printf("  first bench event at t = %.3f s\n", r.first_bench_event_s);
  if (const auto limit = r.authority_limit()) {
    std::printf("  authority limit: %s %.0f %% of the summary beats — %s\n", limit->name, 100.0 * limit->fraction,
                limit->hint);
  }
  if (s.targets.any() && r.beats > 0) {
    std::string line;  // "co_l_min 5 (5.000), map_mmhg 100 (99.96)"
    for (int q = 0; q < kFitQuantityCount; ++q) {
      const auto quantity = static_cast<FitQuantity>(q);
      if (!s.targets[quantity]) continue;
      char cell[96];
      std::snprintf(cell, sizeof cell, "%s%s %g (%.4g)", line.empty() ? "" : ", ",
                    fit_quantity_name(quantity), *s.targets[quantity], achieved(r, quantity));
      line += cell;
    }
    std::printf("  targets (this run in brackets): %s\n", line.c_str());
  }
  if (std::isfinite(r.v_lv_tracking_rmse_ml)) {
    std::printf("  V_LV tracking RMSE %.3f ml   estimate RMSE %.3f ml (raw head difference %.1f ml)\n",
                r.v_lv_tracking_rmse_ml, r.v_lv_estimate_rmse_ml, r.v_lv_head_difference_rmse_ml);
  }
  // Below 10x (a target in lockstep) with a decimal: "0x" would say nothing.
  std::printf("  liquid drift %.3g ml   %.1f s simulated in %.2f s (%.*fx real time)\n", r.liquid_volume_drift_ml,
              r.sim_time_s, r.wall_time_s, r.real_time_factor < 10.0 ? 1 : 0, r.real_time_factor);
  for (const auto& w : r.sweep) {
    std::printf("  sweep %5.0f bpm: %s", w.hr_bpm, fault_mark(w).c_str());
    if (w.beats == 0) {
      std::printf("no complete beat\n");
      continue;
    }
    std::printf("SV %5.1f ml  CO %.2f L/min  P_LV %5.1f/%4.1f  P_AO %5.1f/%5.1f mmHg", w.sv_ml, w.co_l_min,
                w.p_lv_max_mmhg, w.p_lv_min_mmhg, w.p_ao_max_mmhg, w.p_ao_min_mmhg);
    if (const auto limit = w.authority_limit()) std::printf("  %s %.0f %%", limit->name, 100.0 * limit->fraction);
    std::printf("\n");
  }
}

}  // namespace hmcl::sim
