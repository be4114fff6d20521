// Hemodynamic targets: what `hmcl-sim --fit` aims at, and what a scenario's
// `targets` object records (the fit writes the ones it met; the plot marks
// them, the console compares the run with them). docs/control.md §10.
#pragma once

#include <array>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace hmcl::sim {

enum class FitQuantity { heart_rate_bpm, co_l_min, map_mmhg, sbp_mmhg, dbp_mmhg, systolic_fraction };
inline constexpr int kFitQuantityCount = 6;

// The name --fit, the scenario key and messages use ("map_mmhg").
const char* fit_quantity_name(FitQuantity q);

struct FitTargets {
  std::array<std::optional<double>, kFitQuantityCount> value;
  const std::optional<double>& operator[](FitQuantity q) const { return value[static_cast<int>(q)]; }
  bool any() const {
    for (const auto& v : value) {
      if (v) return true;
    }
    return false;
  }
};

// "heart_rate_bpm=70,co_l_min=5": throws std::invalid_argument naming the
// part that is wrong (an unknown name, a malformed number, a target twice,
// a value out of its range, SBP not above DBP, MAP not between them).
FitTargets parse_fit_targets(const std::string& text);

// A scenario's `targets` object ({"map_mmhg": 100, …}, 0: no target), with
// the same checks; and back, the given targets only.
FitTargets targets_from_object(const nlohmann::json& object);
nlohmann::json targets_object(const FitTargets& targets);

// The same list back ("heart_rate_bpm=70,co_l_min=5"); empty without targets.
std::string targets_text(const FitTargets& targets);

}  // namespace hmcl::sim
