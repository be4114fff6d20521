// The valve cycles of the beat waveform (beat_waveform.hpp) detected from the
// plant's heart valves sample by sample.
#include "hmcl/sim/run/beat_waveform.hpp"

#include <cmath>

namespace hmcl::sim {

std::optional<ValveCycle> ValveCycleDetector::add(int beat_index, double t_s, bool mitral_open, bool aortic_open,
                                                  double aortic_flow_m3_per_s, double p_lv_pa) {
  // Transitions need a previous sample: the first one only sets the state.
  const bool first = !have_last_;
  have_last_ = true;
  const bool mitral_closes = !first && mitral_open_ && !mitral_open;
  const bool mitral_opens = !first && !mitral_open_ && mitral_open;
  const bool aortic_opens = !first && !aortic_open_ && aortic_open;
  const bool aortic_closes = !first && aortic_open_ && !aortic_open;
  mitral_open_ = mitral_open;
  aortic_open_ = aortic_open;

  std::optional<ValveCycle> done;
  if (phase_ == Phase::filling) {
    if (mitral_closes) mitral_shut_s_ = t_s;
    if (aortic_opens) {
      cycle_ = ValveCycle{};
      cycle_.beat_index = beat_index;
      // Timed only when the mitral valve shut before and stayed shut.
      if (!mitral_open) cycle_.isovolumic_contraction_s = t_s - mitral_shut_s_;
      cycle_.cycle_s = t_s - previous_aortic_open_s_;
      previous_aortic_open_s_ = aortic_open_s_ = t_s;
      aortic_shut_s_ = ValveCycle::kNotMeasured;
      peak_flow_ = aortic_flow_m3_per_s;
      peak_p_lv_ = p_lv_pa;
      peak_flow_s_ = peak_p_lv_s_ = t_s;
      phase_ = Phase::ejecting;
    }
    return done;
  }
  if (aortic_open) {
    aortic_shut_s_ = ValveCycle::kNotMeasured;
    if (aortic_flow_m3_per_s > peak_flow_) {
      peak_flow_ = aortic_flow_m3_per_s;
      peak_flow_s_ = t_s;
    }
    if (p_lv_pa > peak_p_lv_) {
      peak_p_lv_ = p_lv_pa;
      peak_p_lv_s_ = t_s;
    }
  }
  if (aortic_closes) aortic_shut_s_ = t_s;
  // Both open at once (a regurgitant valve): the ejection goes on.
  if (mitral_opens && !aortic_open && std::isfinite(aortic_shut_s_)) {
    const double ejection = aortic_shut_s_ - aortic_open_s_;
    cycle_.ejection_s = ejection;
    cycle_.isovolumic_relaxation_s = t_s - aortic_shut_s_;
    cycle_.peak_aortic_flow_share = (peak_flow_s_ - aortic_open_s_) / ejection;
    cycle_.peak_lv_pressure_share = (peak_p_lv_s_ - aortic_open_s_) / ejection;
    done = cycle_;
    mitral_shut_s_ = ValveCycle::kNotMeasured;
    phase_ = Phase::filling;
  }
  return done;
}

}  // namespace hmcl::sim
