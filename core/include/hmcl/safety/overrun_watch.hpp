// When late control steps become a fault (docs/control.md §7, "Overruns"):
// one late step costs a period of the model's timing and is only flagged;
// kOverrunsToLatch in a row mean the loop no longer runs at the period the
// discrete model and the controller assume, and latch faults::kOverrun.
// The firmware's application decides what is late (a tick that came during
// the iteration, or a step past its deadline); whoever replays its frames
// (the lockstep mirror, hmcl-replay) follows the same rule from the frames'
// overrun status bit.
#pragma once

#include <cstdint>

namespace hmcl::safety {

inline constexpr std::uint32_t kOverrunsToLatch = 3;

class OverrunWatch {
 public:
  // One period: whether it overran. True while the fault is to be latched
  // (every period from the kOverrunsToLatch-th late one in a row on, so a
  // clear_faults while the loop is still late latches it again).
  bool note(bool overran) {
    consecutive_ = overran ? consecutive_ + 1u : 0u;
    return consecutive_ >= kOverrunsToLatch;
  }
  std::uint32_t consecutive() const { return consecutive_; }

 private:
  std::uint32_t consecutive_ = 0;
};

}  // namespace hmcl::safety
