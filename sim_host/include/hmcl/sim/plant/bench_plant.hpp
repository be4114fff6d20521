// The bench as the controller sees it from outside: the continuous model of
// core/include/hmcl/model/bench_model.hpp in double precision, integrated by
// one of (plant.integrator, docs/model.md §8):
//  * rk4: classic fourth-order Runge-Kutta on fixed-size vectors, a fixed
//    number of substeps per control period, each step split where a heart
//    valve switches (the switch located by its event function's sign change);
//    Mynard opening states advanced by their exact exponential solution with
//    the pressure integral taken from the stages;
//  * cvode: SUNDIALS CVODE (BDF, dense direct solver, analytic Jacobian,
//    root finding on the valve switches), the reference;
//  * arkode_erk: SUNDIALS ARKODE's explicit Runge-Kutta (ERKStep, order 4,
//    adaptive, the same tolerances and root finding), reset each period.
// Gas-valve conductances are inputs held constant over each control period.
#pragma once

#include <memory>

#include "hmcl/model/bench_model.hpp"

namespace hmcl::sim {

enum class HeartValveLaw { ideal, mynard };
enum class PlantIntegrator { rk4, cvode, arkode_erk };

struct PlantOptions {
  PlantIntegrator integrator = PlantIntegrator::rk4;
  // rk4: steps per control period (before the splits at valve switches).
  int substeps_per_period = 1;
  HeartValveLaw heart_valves = HeartValveLaw::ideal;
  model::MynardValveParameters<double> mitral{};
  model::MynardValveParameters<double> aortic{};
  // First-order lag of the gas valves' conductance behind the command
  // (0: the valve follows the command at once).
  double gas_valve_lag_s = 0.0;
  // cvode and arkode_erk: the relative tolerance (the absolute ones scale with it).
  double relative_tolerance = 1.0e-6;
  // cvode: restart the BDF history at each control period (inputs jump
  // there). arkode_erk always restarts; rk4 keeps no history.
  bool restart_each_period = true;
  // Tank 1's relief valve, a bench part the controller knows nothing of:
  // above its set pressure (gauge) it vents g·(P1 − set) to the room. It is
  // what bounds P1 when g1 sticks open (docs/safety.md); 0 conductance: none.
  double relief_valve_gauge_pa = 285.0 * 133.322387415;
  double relief_valve_kg_per_pa_s = 6.0e-6;
  // Integrate every valve flow alongside the state, for balance checks.
  bool track_flow_integrals = false;
};

// Time integrals of the flows since the start, when tracked.
struct FlowIntegrals {
  model::GasConductances<double> gas_kg{};  // through each gas valve, upstream → downstream
  double mitral_m3 = 0.0;
  double aortic_m3 = 0.0;
  double systemic_m3 = 0.0;
};

struct PlantStatistics {
  long steps = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  long error_test_failures = 0;
  long nonlinear_iterations = 0;
  long linear_setups = 0;
  long root_function_evaluations = 0;
  long root_events = 0;  // heart-valve switches located
  long failure_restarts = 0;  // periods restarted after a CVODE error-test failure
};

class BenchPlant {
 public:
  BenchPlant(const model::BenchParameters<double>& bench, const PlantOptions& options,
             const model::BenchState<double>& initial_state);
  ~BenchPlant();
  BenchPlant(const BenchPlant&) = delete;
  BenchPlant& operator=(const BenchPlant&) = delete;

  // A liquid path's resistance changed (a clamp on a tube); takes effect at
  // the next period, with the multistep history restarted.
  void set_resistances(double mitral_pa_s_per_m3, double aortic_pa_s_per_m3, double systemic_pa_s_per_m3);

  // The compressor's pressure changed (a scenario fault: the supply lost
  // drops it to atmospheric); takes effect at the next period.
  void set_compressor_pressure(double absolute_pa);

  // Liquid leaks out of tank `tank` (0 LV, 1 AO, 2 LA) at this rate while
  // it holds any (a scenario fault); takes effect at the next period.
  void set_liquid_leak(int tank, double m3_per_s);

  // Integrates over one control period with the commanded conductances.
  // Throws std::runtime_error naming the time if the integration fails.
  void advance(const model::GasConductances<double>& commanded, double period_s);

  double time_s() const;
  model::BenchState<double> state() const;
  model::BenchPressures<double> pressures() const;
  model::HeartValveOpening<double> valve_opening() const;
  model::BenchFlows<double> flows() const;
  // Conductances acting now (behind the command when the valves lag).
  model::GasConductances<double> conductances() const;
  FlowIntegrals flow_integrals() const;
  PlantStatistics statistics() const;
  const model::BenchParameters<double>& bench() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hmcl::sim
