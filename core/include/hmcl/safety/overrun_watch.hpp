// When late control steps become a fault (docs/control.md §7, "Late steps"):
// a late step costs a period of the model's timing and is only flagged;
// kOverrunsToLatch late periods within the last kOverrunWindowPeriods mean
// the loop no longer runs at the period the discrete model and the
// controller assume, and latch faults::kOverrun. A window, not a run: a loop
// that alternates a long iteration and a short one is late every other
// period and must latch too. The firmware's application decides what is
// late (a tick that came during the iteration or passed with none, or a
// step past its deadline); whoever replays its frames (the lockstep mirror,
// hmcl-replay) follows the same rule from the frames' overrun status bit.
#pragma once

#include <bit>
#include <cstdint>

namespace hmcl::safety {

inline constexpr unsigned kOverrunsToLatch = 3;
inline constexpr unsigned kOverrunWindowPeriods = 8;

class OverrunWatch {
 public:
  // One period: whether it was late. True while the fault is to be latched
  // (so a clear_faults while the loop is still late latches it again).
  bool note(bool late) {
    late_history_ = static_cast<std::uint8_t>((late_history_ << 1) | (late ? 1u : 0u));
    static_assert(kOverrunWindowPeriods == 8, "the history is one byte");
    return unsigned(std::popcount(late_history_)) >= kOverrunsToLatch;
  }

 private:
  std::uint8_t late_history_ = 0;  // bit 0: the last period
};

}  // namespace hmcl::safety
