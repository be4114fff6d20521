// Hemodynamic targets (hemodynamic_targets.hpp): their names, the --fit list
// and a scenario's targets object, read with their range and order checks.
#include "hmcl/sim/scenario/hemodynamic_targets.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <system_error>

#include "hmcl/control/reference_generator.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace hmcl::sim {
namespace {

constexpr const char* kQuantityNames[kFitQuantityCount] = {"heart_rate_bpm", "co_l_min",  "map_mmhg",
                                                           "sbp_mmhg",       "dbp_mmhg",  "systolic_fraction"};

}  // namespace

const char* fit_quantity_name(FitQuantity q) { return kQuantityNames[static_cast<int>(q)]; }

std::string targets_text(const FitTargets& t) {
  std::string text;
  for (int q = 0; q < kFitQuantityCount; ++q) {
    if (!t.value[q]) continue;
    // (appended piece by piece: "," + … trips GCC 12's false -Wrestrict here)
    if (!text.empty()) text += ',';
    text += kQuantityNames[q];
    text += '=';
    text += format_number(*t.value[q]);
  }
  return text;
}

namespace {

[[noreturn]] void fail(const std::string& why) { throw std::invalid_argument(why); }

// One target's range; `shown` is its value as the user gave it.
void check_range(FitQuantity q, double v, const std::string& shown) {
  // Above what a heart gives at rest or in exercise (CO), or above the
  // transducers' range (pressures): nothing the bench could be fitted to.
  constexpr double kMaxCoLMin = 20.0, kMaxPressureMmhg = 300.0;
  const bool in_range =
      q == FitQuantity::heart_rate_bpm ? v >= control::kMinHeartRateBpm && v <= control::kMaxHeartRateBpm
      : q == FitQuantity::systolic_fraction ? v > 0.0 && v < 1.0
      : q == FitQuantity::co_l_min          ? v > 0.0 && v <= kMaxCoLMin
                                            : v > 0.0 && v <= kMaxPressureMmhg;
  if (in_range) return;
  fail(std::string(fit_quantity_name(q)) + "=" + shown + " is out of range (" +
       (q == FitQuantity::heart_rate_bpm
            ? format_number(control::kMinHeartRateBpm) + ".." + format_number(control::kMaxHeartRateBpm)
        : q == FitQuantity::systolic_fraction ? std::string("between 0 and 1, exclusive")
        : q == FitQuantity::co_l_min          ? std::string("above 0, at most 20 L/min")
                                              : std::string("above 0, at most 300 mmHg")) +
       ")");
}

// SBP above MAP above DBP, where given.
void check_order(const FitTargets& t) {
  const auto& sbp = t[FitQuantity::sbp_mmhg];
  const auto& dbp = t[FitQuantity::dbp_mmhg];
  const auto& map = t[FitQuantity::map_mmhg];
  if (sbp && dbp && !(*sbp > *dbp)) fail("sbp_mmhg must be above dbp_mmhg");
  if (map && sbp && !(*map < *sbp)) fail("map_mmhg must be below sbp_mmhg");
  if (map && dbp && !(*map > *dbp)) fail("map_mmhg must be above dbp_mmhg");
}

const char* const* find_name(const std::string& name) {
  return std::find(std::begin(kQuantityNames), std::end(kQuantityNames), name);
}

}  // namespace

FitTargets parse_fit_targets(const std::string& text) {
  const std::string names =
      "heart_rate_bpm, co_l_min, map_mmhg, sbp_mmhg, dbp_mmhg, systolic_fraction";
  FitTargets t;
  if (text.empty()) fail("expects name=value[,name=value…] with names from: " + names);
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    const std::string part = text.substr(begin, end - begin);
    begin = end + 1;
    const std::size_t eq = part.find('=');
    if (eq == std::string::npos) fail("'" + part + "' is not name=value (names: " + names + ")");
    const std::string name = part.substr(0, eq), value_text = part.substr(eq + 1);
    const auto known = find_name(name);
    if (known == std::end(kQuantityNames)) fail("unknown target '" + name + "' (names: " + names + ")");
    double v = 0.0;
    const auto [stop, ec] = std::from_chars(value_text.data(), value_text.data() + value_text.size(), v);
    if (value_text.empty() || ec != std::errc() || stop != value_text.data() + value_text.size() || !std::isfinite(v)) {
      fail(name + "='" + value_text + "' is not a number");
    }
    auto& slot = t.value[known - std::begin(kQuantityNames)];
    if (slot) fail("gives " + name + " twice");
    slot = v;
    check_range(static_cast<FitQuantity>(known - std::begin(kQuantityNames)), v, value_text);
    if (end == text.size()) break;
  }
  check_order(t);
  return t;
}

FitTargets targets_from_object(const nlohmann::json& object) {
  FitTargets t;
  for (const auto& [name, value] : object.items()) {
    const auto known = find_name(name);
    if (known == std::end(kQuantityNames)) fail("unknown target '" + name + "'");
    if (!value.is_number()) fail(name + " must be a number");
    const double v = value.get<double>();
    if (v == 0.0) continue;
    t.value[known - std::begin(kQuantityNames)] = v;
    check_range(static_cast<FitQuantity>(known - std::begin(kQuantityNames)), v, format_number(v));
  }
  check_order(t);
  return t;
}

nlohmann::json targets_object(const FitTargets& t) {
  nlohmann::json object = nlohmann::json::object();
  for (int q = 0; q < kFitQuantityCount; ++q) {
    if (t.value[q]) object[kQuantityNames[q]] = *t.value[q];
  }
  return object;
}

}  // namespace hmcl::sim
