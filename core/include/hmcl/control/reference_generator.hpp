// The references the bench follows (section 2.8): an LV volume V_ref(t)
// built from heart rate, V_max and V_min, and the balance-tank pressure
// P1_ref, a step to a settable level.
//
// A beat of period T = 60/HR is a list of segments, each a ramp from the
// volume the previous one ended at; the ejection lasts T_ej = c·√(T / 1 s)
// (c = 0.3 by default, the systolic-duration scaling of Bazett's form) in
// either shape (docs/control.md §5):
//  - half_cosine: ejection, a half-cosine down to V_min over T_ej; filling, a
//    half-cosine up to V_max over a fraction f of the rest; a plateau at V_max.
//  - physiological: isovolumic contraction (flat), ejection with an early
//    flow peak (flow ∝ u(1 − u)³, peak at u = 1/4 of the ejection),
//    isovolumic relaxation (flat), rapid filling, diastasis and the atrial
//    kick (half-cosines), the phases' durations ∝ √T.
// Changes of HR, V_max or V_min wait for the next beat, and each segment
// starts where the previous one ended, so V_ref never jumps.
#pragma once

#include <cstdint>

#include "hmcl/math/half_cosine.hpp"

namespace hmcl::control {

// The heart rates a reference accepts, and what that bounds: an ejection
// c·√T must end within the shortest beat, T = 60/250 s = 0.24 s, so
// c < √0.24 s^½ ≈ 0.49.
inline constexpr float kMinHeartRateBpm = 20.0f;
inline constexpr float kMaxHeartRateBpm = 250.0f;
inline constexpr float kMaxEjectionSPerSqrtS = 0.48f;

enum class ReferenceShape : std::uint8_t { half_cosine, physiological };

template <typename T>
struct ReferenceSettings {
  T heart_rate_bpm{};
  T v_max_m3{};
  T v_min_m3{};
  T ejection_s_per_sqrt_s{};      // c
  T fill_fraction_of_diastole{};  // f (half_cosine only)
  ReferenceShape shape = ReferenceShape::half_cosine;
};

// The physiological beat's phases besides the ejection, in s/√s like c (at
// 60 bpm, in seconds), and the shares of the filling volume (docs/control.md §5).
inline constexpr double kIsovolumicContractionSPerSqrtS = 0.045;
inline constexpr double kIsovolumicRelaxationSPerSqrtS = 0.07;
inline constexpr double kRapidFillingSPerSqrtS = 0.3;
inline constexpr double kAtrialKickSPerSqrtS = 0.12;
inline constexpr double kAtrialShareOfFilling = 0.2;
inline constexpr double kDiastasisShareOfFilling = 0.05;  // once diastasis lasts 0.1 s or more
inline constexpr double kFullDiastasisS = 0.1;
// The isovolumic phases together take at most this share of T − T_ej (a
// fast rate shortens them; the filling keeps the rest).
inline constexpr double kMaxIsovolumicShareOfDiastole = 0.5;

// In beat order; a half_cosine beat has ejection, filling, plateau.
enum class BeatSegment { isovolumic_contraction, ejection, isovolumic_relaxation, filling, diastasis, atrial_kick, plateau };

// Where the controller leads the LV pressure at a step: through the open
// heart valve (the mitral while filling and on a plateau, the aortic while
// ejecting), or, in an isovolumic phase with both shut, a share of the way
// from P_LA to P_AO: a half-cosine up over the contraction, down over the
// relaxation, so the target is continuous with the valves' thresholds.
enum class LvPath : std::uint8_t { mitral, aortic, isovolumic };
template <typename T>
struct LvPressureGuide {
  LvPath path = LvPath::mitral;
  T aortic_share{};  // isovolumic: 0 at P_LA … 1 at P_AO
};
template <typename T>
constexpr LvPressureGuide<T> through_heart_valve(bool ejecting) {
  return {ejecting ? LvPath::aortic : LvPath::mitral, T(0)};
}

template <typename T>
class ReferenceGenerator {
 public:
  void reset(const ReferenceSettings<T>& settings, T dt_s) {
    dt_ = dt_s;
    pending_ = settings;
    current_ = 0;
    form_beat(beats_[0], settings, settings.v_max_m3);
    form_beat(beats_[1], pending_, beats_[0].v_max_m3);
    steps_in_beat_ = 0;
    beat_start_offset_s_ = T(0);
    beat_index_ = 0;
    refresh_lookahead();
  }

  // Takes effect at the start of the next beat.
  void request(const ReferenceSettings<T>& settings) {
    pending_ = settings;
    form_beat(next_beat(), pending_, beat().v_max_m3);
    refresh_lookahead();
  }
  const ReferenceSettings<T>& requested() const { return pending_; }

  // The phase is offset + n·Δt, not a running sum of Δt: float and double
  // then place every step of a beat at the same time to rounding of one product.
  void advance() {
    ++steps_in_beat_;
    const T phase = phase_s();
    if (!(phase < beat().period_s)) {
      beat_start_offset_s_ = phase - beat().period_s;
      steps_in_beat_ = 0;
      current_ = 1 - current_;  // the next beat becomes this one, in place
      form_beat(next_beat(), pending_, beat().v_max_m3);
      ++beat_index_;
    }
    // The controller reads V_ref now and one and two periods ahead; two of
    // them were formed a period ago.
    lookahead_[0] = lookahead_[1];
    lookahead_[1] = lookahead_[2];
    lookahead_[2] = volume(2);
  }

  // volume(0), volume(1), volume(2), without evaluating them again.
  T volume_now() const { return lookahead_[0]; }
  T volume_next() const { return lookahead_[1]; }
  T volume_after_next() const { return lookahead_[2]; }

  // V_ref `ahead` control periods from now (ahead ≥ 0, much less than a beat).
  T volume(int ahead = 0) const {
    const Lookup l = look(ahead);
    return volume_in(*l.beat, l.phase_s);
  }
  BeatSegment segment(int ahead = 0) const {
    const Lookup l = look(ahead);
    return segment_in(*l.beat, l.phase_s);
  }
  LvPressureGuide<T> pressure_guide(int ahead = 0) const {
    const Lookup l = look(ahead);
    const Segment& s = segment_at(*l.beat, l.phase_s);
    switch (s.kind) {
      case BeatSegment::ejection:
        return {LvPath::aortic, T(0)};
      case BeatSegment::isovolumic_contraction:
        return {LvPath::isovolumic, math::half_cosine_ramp((l.phase_s - s.start_s) / s.duration_s)};
      case BeatSegment::isovolumic_relaxation:
        return {LvPath::isovolumic, T(1) - math::half_cosine_ramp((l.phase_s - s.start_s) / s.duration_s)};
      default:
        break;
    }
    return {LvPath::mitral, T(0)};
  }

  int beat_index() const { return beat_index_; }
  T phase_s() const { return beat_start_offset_s_ + T(steps_in_beat_) * dt_; }
  T period_s() const { return beat().period_s; }
  T heart_rate_bpm() const { return beat().heart_rate_bpm; }

 private:
  // How a segment moves from its start volume to its end volume over u in [0, 1].
  enum class Ramp : std::uint8_t { hold, half_cosine, early_peak_ejection };
  struct Segment {
    BeatSegment kind;
    Ramp ramp;
    T start_s, end_s, duration_s;
    T from_m3, to_m3;
  };
  static constexpr int kMaxSegments = 6;  // the physiological beat's; the half-cosine has 3
  struct Beat {
    T heart_rate_bpm, period_s;
    T v_max_m3;  // where the beat ends, and the next starts
    Segment segments[kMaxSegments];
    int count;
  };
  struct Lookup {
    const Beat* beat;
    T phase_s;
  };

  // Appends a segment of `duration_s` from where the beat stands to `to_m3`.
  static void append(Beat& b, BeatSegment kind, Ramp ramp, T duration_s, T to_m3) {
    const Segment* last = b.count > 0 ? &b.segments[b.count - 1] : nullptr;
    const T start = last ? last->end_s : T(0);
    b.segments[b.count++] = {kind, ramp, start, start + duration_s, duration_s, last ? last->to_m3 : b.v_max_m3, to_m3};
  }

  // Forms a beat in place: at a beat's start the spare slot is rewritten,
  // nothing is copied.
  static void form_beat(Beat& b, const ReferenceSettings<T>& s, T start_m3) {
    b.count = 0;
    b.heart_rate_bpm = s.heart_rate_bpm;
    b.period_s = T(60) / s.heart_rate_bpm;
    b.v_max_m3 = start_m3;  // the first segment starts here
    const T root_period = math::newton_sqrt(b.period_s);
    const T ejection_s = s.ejection_s_per_sqrt_s * root_period;
    if (s.shape == ReferenceShape::half_cosine) {
      append(b, BeatSegment::ejection, Ramp::half_cosine, ejection_s, s.v_min_m3);
      const T filling_s = s.fill_fraction_of_diastole * (b.period_s - ejection_s);
      append(b, BeatSegment::filling, Ramp::half_cosine, filling_s, s.v_max_m3);
      append(b, BeatSegment::plateau, Ramp::hold, b.period_s - ejection_s - filling_s, s.v_max_m3);
    } else {
      const T diastole_s = b.period_s - ejection_s;
      T contraction_s = T(kIsovolumicContractionSPerSqrtS) * root_period;
      T relaxation_s = T(kIsovolumicRelaxationSPerSqrtS) * root_period;
      const T isovolumic_limit_s = T(kMaxIsovolumicShareOfDiastole) * diastole_s;
      if (contraction_s + relaxation_s > isovolumic_limit_s) {
        const T scale = isovolumic_limit_s / (contraction_s + relaxation_s);
        contraction_s *= scale;
        relaxation_s *= scale;
      }
      const T filling_s = diastole_s - contraction_s - relaxation_s;
      T rapid_s = T(kRapidFillingSPerSqrtS) * root_period;
      T atrial_s = T(kAtrialKickSPerSqrtS) * root_period;
      if (rapid_s + atrial_s > filling_s) {
        const T scale = filling_s / (rapid_s + atrial_s);
        rapid_s *= scale;
        atrial_s *= scale;
      }
      const T left_s = filling_s - rapid_s - atrial_s;  // rounding may leave −0 after the scaling
      const T diastasis_s = left_s > T(0) ? left_s : T(0);
      const T diastasis_share =
          T(kDiastasisShareOfFilling) * (diastasis_s < T(kFullDiastasisS) ? diastasis_s / T(kFullDiastasisS) : T(1));
      const T swing = s.v_max_m3 - s.v_min_m3;
      const T after_rapid = s.v_min_m3 + (T(1) - T(kAtrialShareOfFilling) - diastasis_share) * swing;
      append(b, BeatSegment::isovolumic_contraction, Ramp::hold, contraction_s, start_m3);
      append(b, BeatSegment::ejection, Ramp::early_peak_ejection, ejection_s, s.v_min_m3);
      append(b, BeatSegment::isovolumic_relaxation, Ramp::hold, relaxation_s, s.v_min_m3);
      append(b, BeatSegment::filling, Ramp::half_cosine, rapid_s, after_rapid);
      append(b, BeatSegment::diastasis, Ramp::half_cosine, diastasis_s, after_rapid + diastasis_share * swing);
      append(b, BeatSegment::atrial_kick, Ramp::half_cosine, atrial_s, s.v_max_m3);
    }
    b.v_max_m3 = s.v_max_m3;
  }
  const Beat& beat() const { return beats_[current_]; }
  const Beat& next_beat() const { return beats_[1 - current_]; }
  Beat& next_beat() { return beats_[1 - current_]; }

  void refresh_lookahead() {
    for (int i = 0; i < 3; ++i) lookahead_[i] = volume(i);
  }

  Lookup look(int ahead) const {
    const T phase = beat_start_offset_s_ + T(steps_in_beat_ + ahead) * dt_;
    if (phase < beat().period_s) return {&beat(), phase};
    return {&next_beat(), phase - beat().period_s};
  }

  // The segment holding `phase`; the last one holds the rest of the period
  // (its ramp ends at its end volume).
  static const Segment& segment_at(const Beat& b, T phase) {
    int i = 0;
    while (i < b.count - 1 && !(phase < b.segments[i].end_s)) ++i;
    return b.segments[i];
  }
  static BeatSegment segment_in(const Beat& b, T phase) { return segment_at(b, phase).kind; }

  // Share of the ejected volume out by u of the ejection, for the flow 20·u·(1 − u)³
  // (a Beta(2, 4) density: peak at u = 1/4, zero at both ends).
  static T early_peak_ejected_share(T u) {
    if (!(u > T(0))) return T(0);
    if (!(u < T(1))) return T(1);
    const T w = T(1) - u;
    const T w2 = w * w;
    return T(1) - w2 * w2 * (T(1) + T(4) * u);
  }

  static T volume_in(const Beat& b, T phase) {
    const Segment& s = segment_at(b, phase);
    switch (s.ramp) {
      case Ramp::half_cosine:
        return s.from_m3 + (s.to_m3 - s.from_m3) * math::half_cosine_ramp((phase - s.start_s) / s.duration_s);
      case Ramp::early_peak_ejection:
        return s.from_m3 + (s.to_m3 - s.from_m3) * early_peak_ejected_share((phase - s.start_s) / s.duration_s);
      case Ramp::hold:
        break;
    }
    return s.to_m3;
  }

  T dt_{};
  ReferenceSettings<T> pending_{};
  // This beat and the next, formed when known (one sqrt per beat); current_
  // says which is which.
  Beat beats_[2]{};
  int current_ = 0;
  int steps_in_beat_ = 0;
  T beat_start_offset_s_{};  // where in its first period this beat began
  int beat_index_ = 0;
  T lookahead_[3]{};
};

}  // namespace hmcl::control
