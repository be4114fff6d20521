// Compiled without the core's include path for Eigen (tests/CMakeLists.txt):
// a board's pin, clock and constraint tables must not pull in the control
// code (docs/architecture.md §1). If board.hpp ever includes the EKF, the
// controller or Eigen, this file stops compiling.
#include "hmcl/boards/stm32f746g_disco/board.hpp"

namespace board = hmcl::boards::stm32f746g_disco;
static_assert(board::kSensors.size() == hmcl::layout::kPressureChannelCount);
static_assert(board::kConfigConstraints.adc_full_scale_counts == 4095);
