// The valve-cycle timing of the summary's waveform figures on a beat laid
// out by hand: what counts as the contraction, the ejection and the
// relaxation, and that a valve flickering at its threshold does not split
// the cycle (docs/formats.md, "Waveform figures").
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "hmcl/sim/run/beat_waveform.hpp"

namespace {

using hmcl::sim::ValveCycle;
using hmcl::sim::ValveCycleDetector;

constexpr double kDt = 1e-3;

struct Step {
  bool mitral, aortic;
  double flow, p_lv;
};

// Runs `steps` at 1 ms each from t = 0 and returns the cycles reported.
std::vector<ValveCycle> cycles_of(const std::vector<Step>& steps) {
  ValveCycleDetector d;
  std::vector<ValveCycle> out;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const Step& s = steps[k];
    if (auto c = d.add(3, double(k) * kDt, s.mitral, s.aortic, s.flow, s.p_lv)) out.push_back(*c);
  }
  return out;
}

// 100 ms filling (the mitral flickering at its end), 40 ms contraction,
// 300 ms ejection — flow peaking at 75 ms, P_LV at 120 ms, the aortic valve
// flickering shut for 1 ms at 200, 296 and 298 ms — 60 ms relaxation, then filling.
std::vector<Step> one_beat() {
  std::vector<Step> s;
  for (int k = 0; k < 100; ++k) s.push_back({k < 90 || k % 2 == 0, false, 0, 10});
  for (int k = 0; k < 40; ++k) s.push_back({false, false, 0, 10.0 + k});
  for (int k = 0; k < 300; ++k) {
    const bool flicker = k == 200 || k == 296 || k == 298;
    s.push_back({false, !flicker, 400e-6 - std::abs(k - 75) * 1e-6, 120 - std::abs(k - 120) * 0.1});
  }
  for (int k = 0; k < 60; ++k) s.push_back({false, false, 0, 100.0 - k});
  for (int k = 0; k < 20; ++k) s.push_back({true, false, 0, 10});
  return s;
}

TEST(BeatWaveform, TimesTheCycleFromTheValvesLastTransitions) {
  const auto cycles = cycles_of(one_beat());
  ASSERT_EQ(cycles.size(), 1u);
  const ValveCycle& c = cycles[0];
  EXPECT_EQ(c.beat_index, 3);
  // The mitral valve last shut at 99 ms (it flickered from 90 ms on); the aortic opened at 140 ms.
  EXPECT_NEAR(c.isovolumic_contraction_s, 0.041, 1e-12);
  // The flickers do not end the ejection: its reopenings continue it to the last closing.
  EXPECT_NEAR(c.ejection_s, 0.300, 1e-12);
  EXPECT_NEAR(c.isovolumic_relaxation_s, 0.060, 1e-12);
  EXPECT_NEAR(c.peak_aortic_flow_share, 0.25, 1e-12);
  EXPECT_NEAR(c.peak_lv_pressure_share, 0.40, 1e-12);
  EXPECT_TRUE(std::isnan(c.cycle_s)) << "no earlier opening to time the cycle from";
}

TEST(BeatWaveform, TheSecondCycleIsTimedFromTheFirstOpening) {
  auto steps = one_beat();
  const auto beat = one_beat();
  steps.insert(steps.end(), beat.begin(), beat.end());
  const auto cycles = cycles_of(steps);
  ASSERT_EQ(cycles.size(), 2u);
  EXPECT_NEAR(cycles[1].cycle_s, double(beat.size()) * kDt, 1e-9);
  EXPECT_NEAR(cycles[1].ejection_s, cycles[0].ejection_s, 1e-9);
}

// A valve open across the aortic opening (both valves open: a leak) leaves
// nothing to time as an isovolumic contraction; an ejection that never ends
// reports no cycle.
TEST(BeatWaveform, NoIsovolumicPhaseWhenBothValvesAreOpen) {
  std::vector<Step> s;
  for (int k = 0; k < 50; ++k) s.push_back({true, false, 0, 10});
  for (int k = 0; k < 100; ++k) s.push_back({true, true, 300e-6, 100});
  for (int k = 0; k < 50; ++k) s.push_back({true, false, 0, 10});
  EXPECT_TRUE(cycles_of(s).empty()) << "the mitral valve never opened after the aortic shut";
  s.clear();
  for (int k = 0; k < 50; ++k) s.push_back({true, false, 0, 10});
  for (int k = 0; k < 100; ++k) s.push_back({true, true, 300e-6, 100});
  for (int k = 0; k < 30; ++k) s.push_back({false, false, 0, 50});
  for (int k = 0; k < 10; ++k) s.push_back({true, false, 0, 10});
  const auto cycles = cycles_of(s);
  ASSERT_EQ(cycles.size(), 1u);
  EXPECT_TRUE(std::isnan(cycles[0].isovolumic_contraction_s));
  EXPECT_NEAR(cycles[0].ejection_s, 0.1, 1e-12);
  EXPECT_NEAR(cycles[0].isovolumic_relaxation_s, 0.03, 1e-12);
}

}  // namespace
