// V_ref: the documented half-cosine beat, changes at the next beat only,
// and never a jump.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hmcl/control/reference_generator.hpp"
#include "hmcl/math/half_cosine.hpp"

namespace {

using hmcl::control::BeatSegment;
using hmcl::control::ReferenceGenerator;
using hmcl::control::ReferenceSettings;
using hmcl::control::ReferenceShape;

constexpr double kDt = 1e-3;
const ReferenceSettings<double> kPv{60.0, 118.56e-6, 50.04e-6, 0.3, 0.7};
const ReferenceSettings<double> kPhysiological{60.0, 118.56e-6, 50.04e-6, 0.3, 0.7, ReferenceShape::physiological};

TEST(HalfCosine, MatchesTheLibraryCosineToBelowOneInTenMillion) {
  for (int i = 0; i <= 10000; ++i) {
    const double u = i / 10000.0;
    EXPECT_NEAR(hmcl::math::half_cosine_ramp(u), 0.5 * (1.0 - std::cos(M_PI * u)), 1e-7) << u;
    EXPECT_NEAR(hmcl::math::half_cosine_ramp_slope(u), 0.5 * M_PI * std::sin(M_PI * u), 1e-6) << u;
    EXPECT_NEAR(hmcl::math::half_cosine_ramp(float(u)), 0.5 * (1.0 - std::cos(M_PI * u)), 3e-7) << u;
  }
  EXPECT_EQ(hmcl::math::half_cosine_ramp(-1.0), 0.0);
  EXPECT_EQ(hmcl::math::half_cosine_ramp(2.0), 1.0);
  EXPECT_NEAR(hmcl::math::newton_sqrt(0.64), 0.8, 1e-15);
  EXPECT_NEAR(hmcl::math::newton_sqrt(2.0f), std::sqrt(2.0f), 1e-7f);
}

TEST(ReferenceGenerator, OneBeatIsEjectionFillingPlateau) {
  ReferenceGenerator<double> r;
  r.reset(kPv, kDt);
  const double ejection = 0.3 * std::sqrt(1.0);  // T = 1 s at 60 bpm
  const double filling = 0.7 * (1.0 - ejection);
  double v_min_seen = 1.0;
  for (int k = 0; k < 1000; ++k) {
    const double t = k * kDt;
    const double expected = t < ejection
                                ? kPv.v_max_m3 - (kPv.v_max_m3 - kPv.v_min_m3) * 0.5 * (1 - std::cos(M_PI * t / ejection))
                                : (t < ejection + filling ? kPv.v_min_m3 + (kPv.v_max_m3 - kPv.v_min_m3) * 0.5 *
                                                                              (1 - std::cos(M_PI * (t - ejection) / filling))
                                                          : kPv.v_max_m3);
    // The ramp is a polynomial good to 6e-8 of the swing (math/half_cosine.hpp).
    EXPECT_NEAR(r.volume(), expected, 6e-8 * (kPv.v_max_m3 - kPv.v_min_m3)) << "t = " << t;
    const BeatSegment want = t < ejection ? BeatSegment::ejection
                                          : (t < ejection + filling ? BeatSegment::filling : BeatSegment::plateau);
    EXPECT_EQ(r.segment(), want) << "t = " << t;
    v_min_seen = std::min(v_min_seen, r.volume());
    r.advance();
  }
  EXPECT_NEAR(v_min_seen, kPv.v_min_m3, 6e-8 * (kPv.v_max_m3 - kPv.v_min_m3));
  EXPECT_EQ(r.beat_index(), 1);
}

TEST(ReferenceGenerator, ChangesWaitForTheNextBeatAndNeverJump) {
  ReferenceGenerator<double> r;
  r.reset(kPv, kDt);
  for (int k = 0; k < 500; ++k) r.advance();  // mid-beat
  const double before = r.volume();
  r.request({120.0, 100e-6, 60e-6, 0.3, 0.7});
  EXPECT_EQ(r.volume(), before) << "a request must not touch the beat in progress";
  EXPECT_EQ(r.period_s(), 1.0);
  // Steepest half-cosine step allowed: π/2·ΔV/T_ej·Δt with the larger swing and the shorter ejection.
  const double max_step = M_PI / 2 * (118.56e-6 - 50e-6) / (0.3 * std::sqrt(0.5)) * kDt * 1.01;
  double previous = r.volume();
  int beat = r.beat_index();
  for (int k = 0; k < 5000; ++k) {
    // The lookahead the controller uses agrees with where the generator goes.
    const double ahead = r.volume(2);
    r.advance();
    r.advance();
    EXPECT_NEAR(r.volume(), ahead, 1e-15);
    EXPECT_LE(std::abs(r.volume() - previous), 2 * max_step) << "jump at step " << k;
    previous = r.volume();
    if (r.beat_index() != beat) {
      beat = r.beat_index();
      EXPECT_EQ(r.heart_rate_bpm(), 120.0);
      EXPECT_NEAR(r.period_s(), 0.5, 1e-12);
    }
  }
  // After the change the beat swings between the new limits, starting from the old V_max.
  double lo = 1, hi = 0;
  for (int k = 0; k < 500; ++k) {
    lo = std::min(lo, r.volume());
    hi = std::max(hi, r.volume());
    r.advance();
  }
  EXPECT_NEAR(lo, 60e-6, 1e-9);
  EXPECT_NEAR(hi, 100e-6, 1e-9);
}

TEST(HalfCosine, NewtonSqrtIsExactOverItsDomain) {
  for (double x = 0.05; x <= 20.0; x *= 1.01) {
    // Within two units in the last place (Newton converges, it does not round correctly).
    EXPECT_NEAR(hmcl::math::newton_sqrt(x), std::sqrt(x), 4.5e-16 * std::sqrt(x)) << x;
    EXPECT_NEAR(hmcl::math::newton_sqrt(float(x)), std::sqrt(float(x)), 2.4e-7f * std::sqrt(float(x))) << x;
  }
}

// The three values the controller reads each period are kept as the
// generator moves, not evaluated again; they equal what volume(k) gives.
TEST(ReferenceGenerator, LookaheadKeptAcrossBeatsAndRequests) {
  ReferenceGenerator<double> r;
  r.reset(kPv, kDt);
  for (int k = 0; k < 4000; ++k) {
    if (k == 1500) r.request({90.0, 110e-6, 55e-6, 0.3, 0.7});
    EXPECT_NEAR(r.volume_now(), r.volume(0), 1e-18) << k;
    EXPECT_NEAR(r.volume_next(), r.volume(1), 1e-18) << k;
    EXPECT_NEAR(r.volume_after_next(), r.volume(2), 1e-18) << k;
    r.advance();
  }
}

// The largest difference of the float and the double reference over a minute.
double worst_float_double_gap(const ReferenceSettings<double>& s) {
  ReferenceGenerator<double> d;
  ReferenceGenerator<float> f;
  d.reset(s, kDt);
  f.reset({float(s.heart_rate_bpm), float(s.v_max_m3), float(s.v_min_m3), float(s.ejection_s_per_sqrt_s),
           float(s.fill_fraction_of_diastole), s.shape},
          float(kDt));
  double worst = 0;
  for (int k = 0; k < 60000; ++k) {
    worst = std::max(worst, std::abs(d.volume() - double(f.volume())));
    d.advance();
    f.advance();
  }
  return worst;
}

TEST(ReferenceGenerator, FloatAndDoubleAgree) {
  // Float rounds the ramp and the phase; it must not drift over a minute.
  EXPECT_LT(worst_float_double_gap(kPv), 0.001e-6) << "float and double references part over 60 s";
}

// One physiological beat, sampled finely: where each phase starts, and the
// volume at each boundary.
struct PhaseTimes {
  std::vector<BeatSegment> order;
  std::vector<double> start_s, start_m3;
};
PhaseTimes phases_of_one_beat(ReferenceGenerator<double>& r, double dt) {
  PhaseTimes p;
  const int beat = r.beat_index();
  for (int k = 0; r.beat_index() == beat; ++k) {
    if (p.order.empty() || p.order.back() != r.segment()) {
      p.order.push_back(r.segment());
      p.start_s.push_back(k * dt);
      p.start_m3.push_back(r.volume());
    }
    r.advance();
  }
  return p;
}

TEST(ReferenceGenerator, PhysiologicalBeatHasItsPhasesInOrderAndAnEarlyEjectionPeak) {
  constexpr double dt = 1e-4;
  ReferenceGenerator<double> r;
  r.reset(kPhysiological, dt);
  const PhaseTimes p = phases_of_one_beat(r, dt);
  const std::vector<BeatSegment> want{BeatSegment::isovolumic_contraction, BeatSegment::ejection,
                                      BeatSegment::isovolumic_relaxation,  BeatSegment::filling,
                                      BeatSegment::diastasis,              BeatSegment::atrial_kick};
  ASSERT_EQ(p.order, want);
  // At 60 bpm (√T = 1) the durations are the constants in seconds.
  EXPECT_NEAR(p.start_s[1], 0.045, dt);         // isovolumic contraction
  EXPECT_NEAR(p.start_s[2] - p.start_s[1], 0.3, dt);  // ejection c·√T
  EXPECT_NEAR(p.start_s[3] - p.start_s[2], 0.07, dt);  // isovolumic relaxation
  EXPECT_NEAR(p.start_s[4] - p.start_s[3], 0.3, dt);   // rapid filling
  EXPECT_NEAR(1.0 - p.start_s[5], 0.12, dt);           // the atrial kick ends the beat
  const double swing = kPv.v_max_m3 - kPv.v_min_m3;
  EXPECT_NEAR(p.start_m3[2], kPv.v_min_m3, 1e-12);
  // Diastasis lasts 0.165 s (≥ 0.1 s): 5 % of the filling; the atrial kick 20 %.
  EXPECT_NEAR(p.start_m3[5] - p.start_m3[4], 0.05 * swing, 1e-12);
  EXPECT_NEAR(kPv.v_max_m3 - p.start_m3[5], 0.2 * swing, 1e-12);

  // The ejection flow, by differences: peaks at a quarter of the ejection.
  ReferenceGenerator<double> e;
  e.reset(kPhysiological, dt);
  double peak_flow = 0, peak_s = 0, previous = e.volume();
  for (int k = 1; k * dt < 0.5; ++k) {
    e.advance();
    const double flow = (previous - e.volume()) / dt;
    if (flow > peak_flow) {
      peak_flow = flow;
      peak_s = (k - 0.5) * dt;
    }
    previous = e.volume();
  }
  EXPECT_NEAR((peak_s - 0.045) / 0.3, 0.25, 2 * dt / 0.3);
  // 20·u(1 − u)³ peaks at 20·(1/4)(3/4)³ = 2.109 times the mean flow.
  EXPECT_NEAR(peak_flow, 20 * 0.25 * 0.421875 * swing / 0.3, 1e-3 * peak_flow);
}

// Fast rates shorten the isovolumic phases and then the diastasis (to none);
// every beat from 20 to 250 bpm, at every ejection constant allowed, still
// goes from V_max to V_min and back, never outside them.
TEST(ReferenceGenerator, PhysiologicalBeatFitsEveryRate) {
  constexpr double dt = 1e-4;
  for (double c : {0.05, 0.3, double(hmcl::control::kMaxEjectionSPerSqrtS)}) {
    for (double bpm : {20.0, 60.0, 120.0, 180.0, 250.0}) {
      ReferenceGenerator<double> r;
      r.reset({bpm, 118.56e-6, 50.04e-6, c, 0.7, ReferenceShape::physiological}, dt);
      double lo = 1, hi = 0;
      for (int k = 0; k < int(2 * 60.0 / bpm / dt) + 1; ++k) {
        r.advance();
        lo = std::min(lo, r.volume());
        hi = std::max(hi, r.volume());
      }
      EXPECT_NEAR(lo, 50.04e-6, 1e-9) << bpm << " bpm, c " << c;
      EXPECT_NEAR(hi, 118.56e-6, 1e-12) << bpm << " bpm, c " << c;
      EXPECT_EQ(r.beat_index(), 2) << bpm << " bpm, c " << c;
    }
  }
}

TEST(ReferenceGenerator, PhysiologicalFloatAndDoubleAgree) {
  EXPECT_LT(worst_float_double_gap(kPhysiological), 0.001e-6) << "float and double references part over 60 s";
}

}  // namespace
