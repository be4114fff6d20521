// The Eigen types of the bench's state (the paper's eq. 45 in mass form, its
// duplicated LA entries read as the seven distinct pressures), pressures,
// valve conductances and Jacobians, numbered as model/bench_topology.hpp.
#pragma once

#include <Eigen/Core>

#include "hmcl/model/bench_topology.hpp"

namespace hmcl::model {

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
