// The bench's topology, said once (Figure 1, docs/model.md §2): the state's
// numbering, the three liquid tanks with their states, sensors and
// parameters, the gas network the seven valves join, and the three liquid
// paths. The model's flows and Jacobians, the estimator's process noise and
// sparsity pattern, the safe state, the Tank 1 regulator and the boards'
// valve roles are derived from these tables, so a valve joined to the wrong
// tank (the paper's eq. 12 without g4 and g5) cannot be written in one place
// only. Eigen-free and constexpr: the boards include it.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <type_traits>
#include <utility>

#include "hmcl/bench_layout.hpp"

namespace hmcl::model {

// The well-posed state (docs/model.md §2): four gas masses and three liquid volumes.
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

// ---------------------------------------------------------------- tanks
// A rigid tank with liquid under a gas cushion. Its geometry (total volume,
// cross-section) is BenchParameters::tank(id) (model/bench_parameters.hpp).
enum LiquidTankId : int { kLvTank = 0, kAoTank = 1, kLaTank = 2 };
inline constexpr int kLiquidTankCount = 3;

// Bytes, and the names apart: the firmware walks this table at run time
// (flash it must not grow for), not the names.
struct LiquidTank {
  std::int8_t gas_mass;         // StateIndex of the cushion's mass
  std::int8_t liquid_volume;    // StateIndex of the liquid
  std::int8_t gas_pressure;     // PressureChannel of the cushion
  std::int8_t bottom_pressure;  // PressureChannel at the bottom (gas + head)
};

inline constexpr std::array<LiquidTank, kLiquidTankCount> kLiquidTanks{{
    {kLvGasMass, kLvLiquidVolume, kLvGasPressure, kLvPressure},
    {kAoGasMass, kAoLiquidVolume, kAoGasPressure, kAoPressure},
    {kLaGasMass, kLaLiquidVolume, kLaGasPressure, kLaPressure},
}};
inline constexpr std::array<std::string_view, kLiquidTankCount> kLiquidTankNames{"LV", "AO", "LA"};

// Tank t's gas mass and gas pressure are number 1 + 2t, its liquid and
// bottom pressure 2 + 2t. Run-time loops over the tanks use this form: with
// table lookups the firmware's estimator start is 164 bytes longer.
constexpr int tank_gas_index(int t) { return 1 + 2 * t; }
constexpr int tank_liquid_index(int t) { return 2 + 2 * t; }
static_assert([] {
  bool same = true;
  for (int t = 0; t < kLiquidTankCount; ++t) {
    const LiquidTank& tank = kLiquidTanks[t];
    same = same && tank.gas_mass == tank_gas_index(t) && tank.gas_pressure == tank_gas_index(t) &&
           tank.liquid_volume == tank_liquid_index(t) && tank.bottom_pressure == tank_liquid_index(t);
  }
  return same;
}(), "tank_gas_index and tank_liquid_index describe kLiquidTanks");

// ---------------------------------------------------------------- gas network
// Where the valves' gas goes: the four masses of the state, and the two
// boundaries whose pressure is a parameter (P_c, P_out).
enum class GasNode : int { compressor, balance_tank, lv_cushion, ao_cushion, la_cushion, atmosphere };
inline constexpr int kGasNodeCount = 6;
inline constexpr int kBoundary = -1;  // no state, no sensor

// The tank whose cushion holds gas mass `mass` (a StateIndex), or kBoundary.
constexpr int tank_with_gas_mass(int mass) {
  for (int t = 0; t < kLiquidTankCount; ++t) {
    if (kLiquidTanks[t].gas_mass == mass) return t;
  }
  return kBoundary;
}

struct GasNodeInfo {
  std::string_view name;
  int mass;      // StateIndex, or kBoundary
  int pressure;  // PressureChannel, or kBoundary
};

inline constexpr std::array<GasNodeInfo, kGasNodeCount> kGasNodes{{
    {"compressor", kBoundary, kBoundary},
    {"Tank 1", kBalanceGasMass, kBalancePressure},
    {"LV", kLiquidTanks[kLvTank].gas_mass, kLiquidTanks[kLvTank].gas_pressure},
    {"AO", kLiquidTanks[kAoTank].gas_mass, kLiquidTanks[kAoTank].gas_pressure},
    {"LA", kLiquidTanks[kLaTank].gas_mass, kLiquidTanks[kLaTank].gas_pressure},
    {"atmosphere", kBoundary, kBoundary},
}};

constexpr const GasNodeInfo& node(GasNode n) { return kGasNodes[static_cast<int>(n)]; }

// A valve's flow g·(P_from − P_to) leaves `from` and enters `to`.
struct GasValveLink {
  GasNode from;
  GasNode to;
};

inline constexpr std::array<GasValveLink, kGasValveCount> kGasValveLinks{{
    {GasNode::compressor, GasNode::balance_tank},  // g1
    {GasNode::balance_tank, GasNode::lv_cushion},  // g2
    {GasNode::lv_cushion, GasNode::atmosphere},    // g3
    {GasNode::balance_tank, GasNode::la_cushion},  // g4
    {GasNode::balance_tank, GasNode::ao_cushion},  // g5
    {GasNode::la_cushion, GasNode::atmosphere},    // g6
    {GasNode::ao_cushion, GasNode::atmosphere},    // g7
}};

// supply: compressor → Tank 1; inlet: Tank 1 → a cushion; vent: a cushion → atmosphere.
enum class ValveRole : int { supply, inlet, vent };

constexpr ValveRole valve_role(int valve) {
  const GasValveLink& link = kGasValveLinks[valve];
  if (link.from == GasNode::compressor) return ValveRole::supply;
  return link.to == GasNode::atmosphere ? ValveRole::vent : ValveRole::inlet;
}

// Bit v: valve v vents (the safe state opens it, safety/supervisor.hpp).
inline constexpr std::uint32_t kVentMask = [] {
  std::uint32_t mask = 0;
  for (int v = 0; v < kGasValveCount; ++v) mask |= (valve_role(v) == ValveRole::vent ? 1u : 0u) << v;
  return mask;
}();
constexpr bool is_vent(int valve) { return ((kVentMask >> valve) & 1u) != 0; }

// Calls f(std::integral_constant<int, i>{}) for i = 0 … n−1 in turn. Walking
// a table this way makes each entry a constant from the start, so the code
// derived from it is the straight-line code one would write by hand (the
// inliner and the instruction count see no loop).
template <int n, typename F>
[[gnu::always_inline]] constexpr void for_each_index(F&& f) {
  [&]<int... i>(std::integer_sequence<int, i...>) {
    (f(std::integral_constant<int, i>{}), ...);
  }(std::make_integer_sequence<int, n>{});
}

// Valves in valve order: the order the model's sums are written in, which
// fixes their rounding. `inflow[i]`: valves[i]'s flow enters the node.
struct ValveList {
  int count = 0;
  std::array<int, kGasValveCount> valves{};
  std::array<bool, kGasValveCount> inflow{};
};

// Every valve whose flow enters or leaves `n`.
constexpr ValveList valves_at(GasNode n) {
  ValveList list;
  for (int v = 0; v < kGasValveCount; ++v) {
    const GasValveLink& link = kGasValveLinks[v];
    if (link.from != n && link.to != n) continue;
    list.valves[list.count] = v;
    list.inflow[list.count] = link.to == n;
    ++list.count;
  }
  return list;
}

inline constexpr std::array<ValveList, kGasNodeCount> kValvesAtNode = [] {
  std::array<ValveList, kGasNodeCount> lists{};
  for (int n = 0; n < kGasNodeCount; ++n) lists[n] = valves_at(static_cast<GasNode>(n));
  return lists;
}();

// The gas node at a valve's other end from the node `list` was made for.
constexpr GasNode far_end(const ValveList& list, int i) {
  const GasValveLink& link = kGasValveLinks[list.valves[i]];
  return list.inflow[i] ? link.from : link.to;
}

// The valves fed from Tank 1 (eq. 12 as corrected: g2, g4 and g5).
inline constexpr ValveList kBalanceTankDraw = [] {
  ValveList list;
  for (int v = 0; v < kGasValveCount; ++v) {
    if (kGasValveLinks[v].from != GasNode::balance_tank) continue;
    list.valves[list.count++] = v;
  }
  return list;
}();

// The gas nodes that carry a mass of the state, in node order.
inline constexpr std::array<GasNode, 4> kMassNodes{GasNode::balance_tank, GasNode::lv_cushion, GasNode::ao_cushion,
                                                   GasNode::la_cushion};

// ---------------------------------------------------------------- liquid paths
// Flow θ·(P_from − P_to)/R leaves tank `from` and enters tank `to` (eq. 23, 24).
enum LiquidPathId : int { kMitralPath = 0, kAorticPath = 1, kSystemicPath = 2 };
inline constexpr int kLiquidPathCount = 3;

struct LiquidPath {
  std::string_view name;
  int from;  // LiquidTankId
  int to;
  bool one_way;  // a heart valve: liquid never flows from `to` to `from`
};

inline constexpr std::array<LiquidPath, kLiquidPathCount> kLiquidPaths{{
    {"mitral", kLaTank, kLvTank, true},
    {"aortic", kLvTank, kAoTank, true},
    {"systemic", kAoTank, kLaTank, false},
}};

// Bit s of kLiquidSources[t]: tank s can push liquid into tank t.
inline constexpr std::array<std::uint8_t, kLiquidTankCount> kLiquidSources = [] {
  std::array<std::uint8_t, kLiquidTankCount> sources{};
  for (const LiquidPath& path : kLiquidPaths) {
    sources[path.to] = static_cast<std::uint8_t>(sources[path.to] | (1u << path.from));
    if (!path.one_way) sources[path.from] = static_cast<std::uint8_t>(sources[path.from] | (1u << path.to));
  }
  return sources;
}();
// Bit s of kOneWaySources[t]: tank s pushes liquid into tank t through a heart
// valve, which never lets it back.
inline constexpr std::array<std::uint8_t, kLiquidTankCount> kOneWaySources = [] {
  std::array<std::uint8_t, kLiquidTankCount> sources{};
  for (const LiquidPath& path : kLiquidPaths) {
    if (path.one_way) sources[path.to] = static_cast<std::uint8_t>(sources[path.to] | (1u << path.from));
  }
  return sources;
}();

// The tank whose cushion vent `valve` lets out.
constexpr int vented_tank(int valve) { return tank_with_gas_mass(node(kGasValveLinks[valve].from).mass); }

// ---------------------------------------------------------------- Jacobian pattern
// The states a node's or tank's pressures depend on: Tank 1's P1 on m1, a
// tank's P_g and P on its own mass and liquid.
struct StateSet {
  std::array<bool, kStateSize> has{};
  constexpr void add(int state) {
    if (state >= 0) has[state] = true;
  }
  constexpr void add_tank(int tank) {
    add(kLiquidTanks[tank].gas_mass);
    add(kLiquidTanks[tank].liquid_volume);
  }
};

constexpr void add_pressure_dependence(StateSet& set, GasNode n) {
  const int tank = tank_with_gas_mass(node(n).mass);
  if (tank == kBoundary) {
    set.add(node(n).mass);
  } else {
    set.add_tank(tank);
  }
}

// Structural non-zeros of ∂f/∂x: a mass's rate depends on the pressures of
// its node and of every node a valve joins it to; a liquid volume's rate on
// its tank's bottom pressure and its liquid-path neighbours'.
inline constexpr std::array<StateSet, kStateSize> kStateJacobianPattern = [] {
  std::array<StateSet, kStateSize> rows{};
  for (GasNode n : kMassNodes) {
    StateSet& row = rows[node(n).mass];
    add_pressure_dependence(row, n);
    for (const GasValveLink& link : kGasValveLinks) {
      if (link.from == n) add_pressure_dependence(row, link.to);
      if (link.to == n) add_pressure_dependence(row, link.from);
    }
  }
  for (const LiquidPath& path : kLiquidPaths) {
    for (int tank : {path.from, path.to}) {
      StateSet& row = rows[kLiquidTanks[tank].liquid_volume];
      row.add_tank(path.from);
      row.add_tank(path.to);
    }
  }
  return rows;
}();

}  // namespace hmcl::model
