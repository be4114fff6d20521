// The control tick as the loop sees it: whether a new tick came, how many
// passed unseen, and whether the next one arrived before the iteration ended.
#pragma once

#include <cstdint>

#include "hmcl/hal/control_tick.hpp"

namespace hmcl::firmware {

template <hal::ControlTick Tick>
class TickPacing {
 public:
  void start(const Tick& tick) { last_tick_ = tick.count(); }

  // Whether a tick is pending; takes it. Adds the ticks that passed with no
  // iteration at all to `missed`.
  bool take(const Tick& tick, std::uint32_t& missed) {
    const std::uint32_t now = tick.count();
    if (now == last_tick_) return false;
    missed += now - last_tick_ - 1u;
    last_tick_ = now;
    return true;
  }

  // Whether the iteration of the tick taken ended before the next tick.
  bool on_time(const Tick& tick) const { return tick.count() == last_tick_; }

 private:
  std::uint32_t last_tick_ = 0;
};

}  // namespace hmcl::firmware
