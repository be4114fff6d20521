// The bench's numbering, said once for every layer (hal, model, estimation,
// telemetry, boards, sim): its seven pressure sensors and seven gas valves,
// in the paper's order (eq. 45 for the sensors, Figure 1 for the valves).
// Index i of every per-sensor array is PressureChannel i; index i of every
// per-valve array is GasValve i. Plain enums of int so that they index
// Eigen vectors and std::arrays alike. Eigen-free: the HAL and the boards
// include it without the control code (docs/architecture.md).
#pragma once

#include <cstdint>

namespace hmcl::layout {

enum PressureChannel : int {
  kBalancePressure = 0,  // P_1: balance tank (Tank 1), gas only
  kLvGasPressure = 1,    // P_LV,g: LV gas cushion
  kLvPressure = 2,       // P_LV: LV bottom (liquid)
  kAoGasPressure = 3,    // P_AO,g
  kAoPressure = 4,       // P_AO (bottom)
  kLaGasPressure = 5,    // P_LA,g
  kLaPressure = 6,       // P_LA (bottom)
};
inline constexpr int kPressureChannelCount = 7;
// Their names in the docs (docs/safety.md's protections table is generated
// with them); the image never prints one, so no copy of them reaches it.
inline constexpr const char* kPressureChannelNames[kPressureChannelCount] = {
    "P1", "P_LV,g", "P_LV", "P_AO,g", "P_AO", "P_LA,g", "P_LA"};

enum GasValve : int {
  kSupplyValve = 0,   // g1: compressor -> Tank 1
  kLvInletValve = 1,  // g2: Tank 1 -> LV gas
  kLvVentValve = 2,   // g3: LV gas -> atmosphere
  kLaInletValve = 3,  // g4: Tank 1 -> LA gas
  kAoInletValve = 4,  // g5: Tank 1 -> AO gas
  kLaVentValve = 5,   // g6: LA gas -> atmosphere
  kAoVentValve = 6,   // g7: AO gas -> atmosphere
};
inline constexpr int kGasValveCount = 7;

// Bit i of a sensor mask is PressureChannel i.
inline constexpr std::uint8_t kAllChannelsMask = (1u << kPressureChannelCount) - 1u;

}  // namespace hmcl::layout
