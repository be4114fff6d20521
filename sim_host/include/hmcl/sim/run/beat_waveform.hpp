// The timing of one beat's waveform from the plant's heart valves
// (docs/formats.md, "Waveform figures"). A valve is open while its opening θ
// is above one half: for the ideal valves, while the pressure across it
// drives flow forwards. A cycle runs from the aortic valve's opening through
// ejection to the mitral valve's next opening; the isovolumic contraction
// before it starts at the mitral valve's last closing.
#pragma once

#include <limits>
#include <optional>

namespace hmcl::sim {

struct ValveCycle {
  static constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();
  int beat_index = -1;                             // the beat the aortic valve opened in
  double ejection_s = kNotMeasured;                // aortic valve open → its last closing
  double isovolumic_contraction_s = kNotMeasured;  // mitral shut → aortic open
  double isovolumic_relaxation_s = kNotMeasured;   // aortic shut → mitral open
  double peak_aortic_flow_share = kNotMeasured;    // its time after the opening, over ejection_s
  double peak_lv_pressure_share = kNotMeasured;    // of the P_LV maximum while the aortic valve is open
  double cycle_s = kNotMeasured;                   // this aortic opening since the previous one
};

// Fed every control period; reports a cycle when the mitral valve opens
// after an ejection. A valve held at its threshold flickers open and shut:
// the aortic valve reopening before the mitral opens continues the
// ejection, and the contraction is timed from the mitral valve's last
// closing.
class ValveCycleDetector {
 public:
  std::optional<ValveCycle> add(int beat_index, double t_s, bool mitral_open, bool aortic_open,
                                double aortic_flow_m3_per_s, double p_lv_pa);

 private:
  enum class Phase { filling, ejecting };
  Phase phase_ = Phase::filling;
  bool have_last_ = false, mitral_open_ = false, aortic_open_ = false;
  double mitral_shut_s_ = ValveCycle::kNotMeasured;
  double aortic_open_s_ = ValveCycle::kNotMeasured, aortic_shut_s_ = ValveCycle::kNotMeasured;
  double previous_aortic_open_s_ = ValveCycle::kNotMeasured;
  double peak_flow_ = 0, peak_flow_s_ = 0, peak_p_lv_ = 0, peak_p_lv_s_ = 0;
  ValveCycle cycle_;
};

}  // namespace hmcl::sim
