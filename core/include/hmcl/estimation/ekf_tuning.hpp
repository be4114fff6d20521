// The EKF's tuning (configuration fields ekf.*), its state numbering beyond
// the bench's seven, and what a fusion reports (estimation/ekf.hpp).
#pragma once

#include <array>
#include <cstdint>

#include "hmcl/model/bench_model.hpp"

namespace hmcl::estimation {

template <typename T>
struct EkfTuning {
  // Per control period, each gas valve's flow is uncertain by this fraction
  // of itself plus the floor (valve map error, quantisation, lag).
  T gas_flow_relative{};
  T gas_flow_floor_kg_per_s{};
  // Each liquid path's flow (mitral, aortic, systemic) is uncertain by this.
  T liquid_flow_m3_per_s{};
  // Slow drift of every gas mass (leaks, temperature): keeps P positive definite.
  T gas_mass_drift_kg_per_s{};
  // Fallback prior for a tank whose head cannot be measured.
  std::array<T, 3> prior_liquid_m3{};
  T prior_liquid_sigma_m3{};
  // Innovations beyond this many σ are rejected (and counted).
  T innovation_gate_sigma{};
  // Path conductance scales c (configured R / actual R): σ at start, random
  // walk per √s, and the bounds the estimate is held in. With σ and walk zero
  // c stays 1; a max not above the min (both zero) leaves c unbounded.
  T path_conductance_prior_sigma{};
  T path_conductance_walk_per_sqrt_s{};
  T path_conductance_min{};
  T path_conductance_max{};
  // In a model disagreement the gate widens by this factor instead of
  // rejecting: a reading this far off is still a sensor's fault.
  T disagreement_gate_factor = T(3);
};

// Filter state beyond the bench's seven: the conductance scales of the
// liquid paths, in the order of model::kLiquidPaths.
inline constexpr int kFirstParameter = model::kStateSize;
inline constexpr int kMitralConductanceScale = kFirstParameter + model::kMitralPath;
inline constexpr int kAorticConductanceScale = kFirstParameter + model::kAorticPath;
inline constexpr int kSystemicConductanceScale = kFirstParameter + model::kSystemicPath;
inline constexpr int kFilterStateSize = kFirstParameter + model::kLiquidPathCount;


// What a sample's innovations said as a whole.
struct SampleVerdict {
  std::uint8_t outside_gate_mask = 0;  // channels beyond the gate at the prior
  bool model_disagreement = false;     // two or more finite tank innovations beyond it: the model, not a sensor
};

struct FuseResult {
  bool accepted = false;
  float normalized_innovation_squared = 0.0f;  // ν²/S
};

// The conductance scales' variance at start, and the floor a model
// disagreement raises them back to.
template <typename T>
T path_conductance_prior_variance(const EkfTuning<T>& tuning) {
  return tuning.path_conductance_prior_sigma * tuning.path_conductance_prior_sigma;
}

}  // namespace hmcl::estimation
