// The state a BenchPlant integrates and the pieces of the model every
// integrator shares (bench_plant.hpp): the integrated vector's layout, the
// gas valves' lag, the heart valves' opening, the losses (leaks, Tank 1's
// relief valve) and the model's domain (docs/model.md §2, §4, §8). Private
// to src/plant/: the equations (plant_equations.cpp), the RK4 integrator
// (rk4_integrator.cpp) and the SUNDIALS ones (sundials_integrators.cpp)
// each define their part of BenchPlant::Impl.
#pragma once

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <array>
#include <cmath>
#include <string>

#include "hmcl/sim/plant/bench_plant.hpp"

namespace hmcl::sim {

// (src/plant/ only: these names stand unqualified in the plant's sources.)
using model::BenchState;
using model::GasConductances;
using model::HeartValveOpening;
using model::kStateSize;

inline constexpr int kMitral = 0;
inline constexpr int kAortic = 1;


// Layout of the integrated vector: the seven bench states, then the two
// Mynard opening states (if used), then the flow integrals (if tracked).
struct BenchPlant::Impl {
  model::BenchParameters<double> bench;
  PlantOptions options;
  std::array<double, model::kLiquidTankCount> liquid_leak_m3_per_s{};
  int zeta_offset = -1;     // ζ_m, ζ_a
  int integral_offset = -1;  // 7 gas + 3 liquid
  int size = kStateSize;

  // rk4: the integrated vector itself (cvode keeps it in `y`).
  static constexpr int kMaxSize = kStateSize + 2 + 10;
  std::array<double, kMaxSize> fixed{};
  void* erk = nullptr;  // arkode_erk: ARKODE's ERKStep (cvode: none)

  SUNContext context = nullptr;
  N_Vector y = nullptr;
  N_Vector abs_tol = nullptr;
  SUNMatrix jacobian = nullptr;
  SUNLinearSolver solver = nullptr;
  void* cvode = nullptr;

  double t = 0.0;
  long step_index = 0;
  // Which side of zero each forward pressure difference is on: the ideal
  // valve's state; with Mynard valves under rk4, which law of dζ/dt holds.
  std::array<bool, 2> ideal_open{false, false};
  // Mynard valves: whether the opening state is past the flow threshold.
  std::array<bool, 2> mynard_passing{false, false};
  // rk4 counters.
  long fixed_steps = 0, fixed_rhs = 0, fixed_event_evaluations = 0;
  int events_this_period = 0;
  GasConductances<double> commanded = GasConductances<double>::Zero();
  GasConductances<double> period_start_conductance = GasConductances<double>::Zero();
  double period_start_time = 0.0;
  long root_events = 0;
  long failure_restarts = 0;
  bool restart_pending = false;
  // CVodeReInit zeroes CVODE's counters; they are summed here before each restart.
  PlantStatistics finished{};

  // sundials_integrators.cpp
  PlantStatistics current_counters() const;
  void restart(double time);
  // Creates the SUNDIALS integrator (cvode or arkode_erk) for the initial state.
  static void start_sundials(Impl& s, const model::BenchParameters<double>& bench, const PlantOptions& options,
                             const BenchState<double>& initial_state);
  // One control period by CVODE.
  static void advance_cvode(Impl& s, double t_end, double period_s);

  double* data() { return y ? N_VGetArrayPointer(y) : fixed.data(); }
  const double* data() const { return y ? N_VGetArrayPointer(y) : fixed.data(); }

  BenchState<double> bench_state(const double* v) const {
    return Eigen::Map<const BenchState<double>>(v);
  }

  GasConductances<double> conductances_at(double time) const {
    if (options.gas_valve_lag_s <= 0.0) return commanded;
    const double decay = std::exp(-(time - period_start_time) / options.gas_valve_lag_s);
    return commanded + (period_start_conductance - commanded) * decay;
  }

  HeartValveOpening<double> opening(const double* v) const {
    if (options.heart_valves == HeartValveLaw::ideal) {
      return {ideal_open[kMitral] ? 1.0 : 0.0, ideal_open[kAortic] ? 1.0 : 0.0};
    }
    auto theta = [&](int valve, const model::MynardValveParameters<double>& p) {
      return mynard_passing[valve] ? model::mynard_flow_coefficient(p, v[zeta_offset + valve]) : 0.0;
    };
    return {theta(kMitral, options.mitral), theta(kAortic, options.aortic)};
  }

  // What leaves the loop other than through its valves: liquid leaking out
  // (a scenario fault, set_liquid_leak: a constant outflow from each leaking
  // tank while it holds liquid) and gas through Tank 1's relief valve
  // (PlantOptions, open above its set pressure). Nothing else in the
  // equations changes, so everything else stays conserved.
  // `p` the state's pressures (model::bench_pressures).
  BenchState<double> losses_rate(const BenchState<double>& x, const model::BenchPressures<double>& p) const {
    BenchState<double> rate = BenchState<double>::Zero();
    for (int t = 0; t < model::kLiquidTankCount; ++t) {
      const int liquid = model::kLiquidTanks[t].liquid_volume;
      if (x[liquid] > 0.0) rate[liquid] = -liquid_leak_m3_per_s[std::size_t(t)];
    }
    if (relief_open(p)) rate[model::kBalanceGasMass] = -options.relief_valve_kg_per_pa_s * relief_excess_pa(p);
    return rate;
  }
  double relief_excess_pa(const model::BenchPressures<double>& p) const {
    return p[model::kBalancePressure] - (bench.atmospheric_pressure_pa + options.relief_valve_gauge_pa);
  }
  bool relief_open(const model::BenchPressures<double>& p) const { return relief_excess_pa(p) > 0.0; }

  // Valve modes from the state itself, for a (re)start.
  void set_modes_from_state() {
    const double* v = data();
    const auto p = model::bench_pressures(bench, bench_state(v));
    ideal_open = {model::mitral_forward_pa(p) > 0.0, model::aortic_forward_pa(p) > 0.0};
    // (under rk4 ideal_open is also the Mynard law's side of ΔP = 0)
    if (zeta_offset >= 0) {
      mynard_passing = {v[zeta_offset + kMitral] >= model::mynard_flow_threshold(options.mitral),
                        v[zeta_offset + kAortic] >= model::mynard_flow_threshold(options.aortic)};
    }
  }

  // The model holds for positive gas masses and gas volumes only; a trial
  // state outside (a step that overshot a cushion's collapse) is a
  // recoverable error, and CVODE retries with a smaller step.
  bool physical(const double* v) const {
    if (!(v[model::kBalanceGasMass] > 0.0)) return false;
    for (int t = 0; t < model::kLiquidTankCount; ++t) {
      const double mass = v[model::kLiquidTanks[t].gas_mass], liquid = v[model::kLiquidTanks[t].liquid_volume];
      if (!(mass > 0.0) || !(liquid < bench.tank(t).total_volume_m3)) return false;
    }
    return true;
  }

  // plant_equations.cpp
  void rhs(double time, const double* v, double* dv) const;
  void jac(double time, const double* v, SUNMatrix J) const;
  void roots(const double* v, double* g_out) const;
  std::string diagnose() const;

  // rk4_integrator.cpp
  struct Stage;
  double theta_of(int valve, double zeta) const;
  double zeta_after(int valve, double zeta0, double pressure_integral) const;
  bool stage_pressures(const BenchState<double>& x, Stage& st, model::BenchPressures<double>& p) const;
  void stage_rate(double time, const model::BenchPressures<double>& p, const std::array<double, 2>& zeta,
                  Stage& st) const;
  bool rk_step(const double* y0, double t0, double h, double* y1);
  // Event functions: 0, 1 the forward ΔP of the mitral and aortic valve
  // (the ideal valve's switch; the Mynard law's); 2, 3 the Mynard opening
  // state minus its flow threshold. Each is "past" (true) on the side its
  // mode says; an event is a mismatch.
  static constexpr int kEventCount = 4;
  double event_value(const double* v, int e) const;
  bool event_side(int e, double value) const;
  bool event_mode(int e) const;
  void flip(int e);
  int event_count() const;
  double locate(int e, const double* y0, double t0, double h, double g_end);
  [[noreturn]] void left_domain(double time) const;
  static constexpr int kMaxEventsPerPeriod = 16;
  double liquid_rate_bound(const double* v) const;
  static constexpr double kStableRk4StepRate = 1.5;  // h·λ kept at or below this
  void integrate_fixed(double t_target);
  void advance_fixed(double t_end, double period_s);

  // sundials_integrators.cpp
  [[noreturn]] void erk_failed(int flag, double time) const;
  void advance_erk(double t_end, double period_s);
  std::string last_cvode_message;
  static void error_callback(int, const char*, const char*, char* message, void* user);

  // plant_equations.cpp: the right-hand side, Jacobian and roots as SUNDIALS calls them.
  static int rhs_callback(realtype time, N_Vector yv, N_Vector ydot, void* user);
  static int jac_callback(realtype time, N_Vector yv, N_Vector, SUNMatrix J, void* user, N_Vector,
                          N_Vector, N_Vector);
  static int root_callback(realtype, N_Vector yv, realtype* gout, void* user);
};

}  // namespace hmcl::sim
