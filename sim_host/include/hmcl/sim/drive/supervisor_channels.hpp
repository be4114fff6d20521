// What a drive reports of the safety supervisor each step, per pressure
// channel; the run's summary adds it up (run_summary.hpp).
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/model/bench_state.hpp"

namespace hmcl::sim {

// What the safety supervisor holds per pressure channel at one step.
struct SupervisorChannels {
  std::array<std::uint32_t, layout::kPressureChannelCount> rejected_samples{};  // by the innovation gate, so far
  std::uint8_t implausible_mask = 0;  // bit i: channel i's run of rejections is beyond safety.max_rejected_steps
  std::uint8_t gas_imbalance_mask = 0;  // bit n: gas space n (safety::kGasBalanceSpaces) latched gas_imbalance
};

}  // namespace hmcl::sim
