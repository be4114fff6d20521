// The bench's well-posed state (DESIGN §3): four gas masses and three liquid
// volumes. Index i of the state pairs with index i of the pressure channels:
// a gas mass sets the gas pressure of its tank, a liquid volume adds the head
// that makes the bottom pressure. This is the paper's state of eq. 45 (with its
// duplicated LA entries read as the seven distinct pressures), in mass form.
#pragma once

#include <Eigen/Core>

#include "hmcl/bench_layout.hpp"

namespace hmcl::model {

inline constexpr int kStateSize = 7;

enum StateIndex : int {
  kBalanceGasMass = 0,  // m_1
  kLvGasMass = 1,       // m_LV,g
  kLvLiquidVolume = 2,  // V_LV
  kAoGasMass = 3,       // m_AO,g
  kAoLiquidVolume = 4,  // V_AO
  kLaGasMass = 5,       // m_LA,g
  kLaLiquidVolume = 6,  // V_LA
};

// The sensors and valves are numbered once, in hmcl/bench_layout.hpp; the
// model re-exports the names its equations use (kLvPressure, kLvVentValve, …).
using layout::PressureChannel;
using enum layout::PressureChannel;
using layout::GasValve;
using enum layout::GasValve;
using layout::kPressureChannelCount;
using layout::kGasValveCount;

template <typename T> using BenchState = Eigen::Matrix<T, kStateSize, 1>;
template <typename T> using BenchPressures = Eigen::Matrix<T, kPressureChannelCount, 1>;
template <typename T> using GasConductances = Eigen::Matrix<T, kGasValveCount, 1>;  // kg/(Pa·s)
template <typename T> using StateMatrix = Eigen::Matrix<T, kStateSize, kStateSize>;

// Opening coefficients θ ∈ [0, 1] of the two heart valves (eq. 24).
template <typename T>
struct HeartValveOpening {
  T mitral{};
  T aortic{};
};

}  // namespace hmcl::model
