// BenchPlant (bench_plant.hpp): the integrated vector's layout, the inputs a
// scenario changes between periods (resistances, supply, leaks), one period's
// advance by the chosen integrator, and what is read back of the state.
#include "bench_plant_impl.hpp"

#include <memory>

namespace hmcl::sim {

BenchPlant::BenchPlant(const model::BenchParameters<double>& bench, const PlantOptions& options,
                       const BenchState<double>& initial_state)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.bench = bench;
  s.options = options;
  if (options.heart_valves == HeartValveLaw::mynard) {
    s.zeta_offset = s.size;
    s.size += 2;
  }
  if (options.track_flow_integrals) {
    s.integral_offset = s.size;
    s.size += 10;
  }
  if (options.integrator == PlantIntegrator::rk4) {
    double* v = s.fixed.data();
    for (int i = 0; i < kStateSize; ++i) v[i] = initial_state[i];
    if (s.zeta_offset >= 0) {
      const auto p = model::bench_pressures(bench, initial_state);
      v[s.zeta_offset + kMitral] = model::mitral_forward_pa(p) > 0.0 ? 1.0 : 0.0;
      v[s.zeta_offset + kAortic] = model::aortic_forward_pa(p) > 0.0 ? 1.0 : 0.0;
    }
    s.set_modes_from_state();
    return;
  }
  Impl::start_sundials(s, bench, options, initial_state);
}

void BenchPlant::set_resistances(double mitral, double aortic, double systemic) {
  Impl& s = *impl_;
  s.bench.mitral_resistance_pa_s_per_m3 = mitral;
  s.bench.aortic_resistance_pa_s_per_m3 = aortic;
  s.bench.systemic_resistance_pa_s_per_m3 = systemic;
  s.restart_pending = true;
}

void BenchPlant::set_compressor_pressure(double absolute_pa) {
  Impl& s = *impl_;
  s.bench.compressor_pressure_pa = absolute_pa;
  s.restart_pending = true;
}

void BenchPlant::set_liquid_leak(int tank, double m3_per_s) {
  Impl& s = *impl_;
  s.liquid_leak_m3_per_s[std::size_t(tank)] = m3_per_s;
  s.restart_pending = true;
}

void BenchPlant::advance(const GasConductances<double>& commanded, double period_s) {
  Impl& s = *impl_;
  s.period_start_conductance = s.conductances_at(s.t);
  s.period_start_time = s.t;
  s.commanded = commanded;
  ++s.step_index;
  // The period ends at k·Δt exactly, not at a running sum of Δt.
  const double t_end = s.period_start_time + period_s;
  if (s.options.integrator == PlantIntegrator::rk4) {
    s.advance_fixed(t_end, period_s);
    s.t = t_end;
    return;
  }
  if (s.erk) {
    s.advance_erk(t_end, period_s);
    s.t = t_end;
    return;
  }
  Impl::advance_cvode(s, t_end, period_s);
  s.t = t_end;
}

double BenchPlant::time_s() const { return impl_->t; }

BenchState<double> BenchPlant::state() const { return impl_->bench_state(impl_->data()); }

model::BenchPressures<double> BenchPlant::pressures() const {
  return model::bench_pressures(impl_->bench, state());
}

HeartValveOpening<double> BenchPlant::valve_opening() const { return impl_->opening(impl_->data()); }

model::BenchFlows<double> BenchPlant::flows() const {
  return model::bench_flows(impl_->bench, pressures(), conductances(), valve_opening());
}

GasConductances<double> BenchPlant::conductances() const { return impl_->conductances_at(impl_->t); }

FlowIntegrals BenchPlant::flow_integrals() const {
  const Impl& s = *impl_;
  FlowIntegrals out;
  if (s.integral_offset < 0) return out;
  const double* v = s.data() + s.integral_offset;
  for (int i = 0; i < 7; ++i) out.gas_kg[i] = v[i];
  out.mitral_m3 = v[7];
  out.aortic_m3 = v[8];
  out.systemic_m3 = v[9];
  return out;
}

PlantStatistics BenchPlant::statistics() const {
  const Impl& s = *impl_;
  PlantStatistics st = s.current_counters();
  st.steps += s.finished.steps;
  st.rhs_evaluations += s.finished.rhs_evaluations;
  st.jacobian_evaluations += s.finished.jacobian_evaluations;
  st.error_test_failures += s.finished.error_test_failures;
  st.nonlinear_iterations += s.finished.nonlinear_iterations;
  st.linear_setups += s.finished.linear_setups;
  st.root_function_evaluations += s.finished.root_function_evaluations;
  st.root_events = s.root_events;
  st.failure_restarts = s.failure_restarts;
  return st;
}

const model::BenchParameters<double>& BenchPlant::bench() const { return impl_->bench; }

}  // namespace hmcl::sim
