// Everything one control step is configured with: the bench it assumes, the
// sensors' calibration, the valve map, the estimator's tuning, the reference,
// the control law and its gains, the safety limits. What a configuration
// slot holds; config/field_table.hpp lists every field once.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "hmcl/calibration/sensor_calibration_procedure.hpp"
#include "hmcl/control/fbl_controller.hpp"
#include "hmcl/control/paper_controller.hpp"
#include "hmcl/control/reference_generator.hpp"
#include "hmcl/estimation/ekf.hpp"
#include "hmcl/io/sensor_calibration.hpp"
#include "hmcl/io/valve_map.hpp"
#include "hmcl/safety/supervisor.hpp"

namespace hmcl::control {

enum class ControllerKind : std::uint8_t { fbl, paper };

// The names a scenario gives the choices, in enumerator order.
inline constexpr std::array<const char*, 2> kControllerKindNames{"fbl", "paper"};
inline constexpr std::array<const char*, 2> kPaperSignNames{"printed", "corrected"};
inline constexpr std::array<const char*, 2> kReferenceShapeNames{"half_cosine", "physiological"};
constexpr std::span<const char* const> choice_names(ControllerKind) noexcept { return kControllerKindNames; }
constexpr std::span<const char* const> choice_names(PaperSign) noexcept { return kPaperSignNames; }
constexpr std::span<const char* const> choice_names(ReferenceShape) noexcept { return kReferenceShapeNames; }

template <typename T>
struct ControlConfig {
  model::BenchParameters<T> bench{};
  T control_period_s{};
  io::SensorCalibration<T> sensors{};
  std::array<T, layout::kPressureChannelCount> sensor_sigma_pa{};  // measurement noise the EKF assumes
  io::ValveCharacteristic<T> valve_characteristic{};
  std::array<io::ValveDrive<T>, layout::kGasValveCount> valves{};
  model::GasConductances<T> cushion_conductances = model::GasConductances<T>::Zero();  // g4..g7 held
  estimation::EkfTuning<T> ekf{};
  ReferenceSettings<T> reference{};  // at start; commands change it
  T p1_ref_gauge_pa{};
  ControllerKind controller = ControllerKind::fbl;
  FblGains<T> fbl{};
  PaperGains<T> paper{};
  safety::SafetyLimits<T> safety{};
  calibration::CalibrationSettings<T> calibration{};

  model::GasConductances<T> max_conductances() const {
    model::GasConductances<T> g;
    for (int i = 0; i < layout::kGasValveCount; ++i) g[i] = valves[i].max_conductance_kg_per_pa_s;
    return g;
  }
};

}  // namespace hmcl::control
