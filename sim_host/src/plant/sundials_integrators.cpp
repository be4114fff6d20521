// plant.integrator = cvode and arkode_erk (docs/model.md §8): SUNDIALS CVODE
// (BDF, dense direct solver, analytic Jacobian, root finding on the heart
// valves' switches, restarted where the inputs jump) and ARKODE's explicit
// Runge-Kutta (ERKStep, order 4, reset each period and at each switch):
// their creation, one period's integration, their counters and messages.
#include "bench_plant_impl.hpp"

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>

#include <sstream>
#include <stdexcept>
#include <string>

namespace hmcl::sim {
namespace {

void check(int flag, const char* call, double t) {
  if (flag < 0) {
    std::ostringstream msg;
    msg << "CVODE: " << call << " failed with flag " << flag << " (" << CVodeGetReturnFlagName(flag)
        << ") at t = " << t << " s";
    throw std::runtime_error(msg.str());
  }
}

}  // namespace

PlantStatistics BenchPlant::Impl::current_counters() const {
  PlantStatistics st;
  if (erk) {
    ERKStepGetNumSteps(erk, &st.steps);
    ERKStepGetNumRhsEvals(erk, &st.rhs_evaluations);
    ERKStepGetNumErrTestFails(erk, &st.error_test_failures);
    ERKStepGetNumGEvals(erk, &st.root_function_evaluations);
    return st;
  }
  if (options.integrator == PlantIntegrator::rk4) {
    st.steps = fixed_steps;
    st.rhs_evaluations = fixed_rhs;
    st.root_function_evaluations = fixed_event_evaluations;
    return st;
  }
  CVodeGetNumSteps(cvode, &st.steps);
  CVodeGetNumRhsEvals(cvode, &st.rhs_evaluations);
  CVodeGetNumJacEvals(cvode, &st.jacobian_evaluations);
  CVodeGetNumErrTestFails(cvode, &st.error_test_failures);
  CVodeGetNumNonlinSolvIters(cvode, &st.nonlinear_iterations);
  CVodeGetNumLinSolvSetups(cvode, &st.linear_setups);
  CVodeGetNumGEvals(cvode, &st.root_function_evaluations);
  return st;
}

void BenchPlant::Impl::restart(double time) {
  const PlantStatistics now = current_counters();
  finished.steps += now.steps;
  finished.rhs_evaluations += now.rhs_evaluations;
  finished.jacobian_evaluations += now.jacobian_evaluations;
  finished.error_test_failures += now.error_test_failures;
  finished.nonlinear_iterations += now.nonlinear_iterations;
  finished.linear_setups += now.linear_setups;
  finished.root_function_evaluations += now.root_function_evaluations;
  check(CVodeReInit(cvode, time, y), "CVodeReInit", time);
}

void BenchPlant::Impl::erk_failed(int flag, double time) const {
  const std::string why = diagnose();
  std::ostringstream msg;
  if (!why.empty()) {
    msg << "the bench left the model's domain at t = " << time << " s: " << why;
  } else {
    msg << "ARKODE failed at t = " << time << " s with flag " << flag << " (" << ERKStepGetReturnFlagName(flag)
        << ")" << (last_cvode_message.empty() ? "" : ": " + last_cvode_message);
  }
  throw std::runtime_error(msg.str());
}

void BenchPlant::Impl::advance_erk(double t_end, double period_s) {
  set_modes_from_state();
  auto reset = [&](double time) {
    if (ERKStepReset(erk, time, y) < 0) erk_failed(-1, time);
    ERKStepSetStopTime(erk, t_end);
  };
  reset(t);
  ERKStepSetInitStep(erk, period_s);
  double reached = t;
  while (reached < t_end) {
    const int flag = ERKStepEvolve(erk, t_end, y, &reached, ARK_NORMAL);
    if (flag < 0) erk_failed(flag, reached);
    if (flag == ARK_ROOT_RETURN) {
      int found[2] = {0, 0};
      ERKStepGetRootInfo(erk, found);
      for (int valve = 0; valve < 2; ++valve) {
        if (found[valve] == 0) continue;
        ++root_events;
        if (options.heart_valves == HeartValveLaw::ideal) {
          ideal_open[valve] = found[valve] > 0;
        } else {
          mynard_passing[valve] = found[valve] > 0;
        }
      }
      reset(reached);
    }
  }
}

void BenchPlant::Impl::error_callback(int, const char*, const char*, char* message, void* user) {
  static_cast<Impl*>(user)->last_cvode_message = message;
}

void BenchPlant::Impl::start_sundials(Impl& s, const model::BenchParameters<double>& bench, const PlantOptions& options,
                                      const BenchState<double>& initial_state) {
  check(SUNContext_Create(nullptr, &s.context), "SUNContext_Create", 0.0);
  s.y = N_VNew_Serial(s.size, s.context);
  s.abs_tol = N_VNew_Serial(s.size, s.context);
  // Fused vector kernels: one pass instead of several calls for the linear
  // combinations CVODE forms each step (a short vector makes call overhead dominant).
  N_VEnableFusedOps_Serial(s.y, SUNTRUE);
  N_VConst(0.0, s.y);
  double* v = s.data();
  for (int i = 0; i < kStateSize; ++i) v[i] = initial_state[i];
  if (s.zeta_offset >= 0) {
    // Start each valve fully open or fully shut, on the side its pressure says.
    const auto p = model::bench_pressures(bench, initial_state);
    v[s.zeta_offset + kMitral] = model::mitral_forward_pa(p) > 0.0 ? 1.0 : 0.0;
    v[s.zeta_offset + kAortic] = model::aortic_forward_pa(p) > 0.0 ? 1.0 : 0.0;
  }

  // Absolute tolerances scaled to each component's natural size: the gas a
  // tank holds at atmospheric pressure, the tank's volume.
  const double rtol = options.relative_tolerance;
  double* atol = N_VGetArrayPointer(s.abs_tol);
  const double atm_mass_1 = bench.atmospheric_pressure_pa * bench.balance_tank_volume_m3 / bench.rt();
  auto atm_mass = [&](const model::LiquidTankGeometry<double>& t) {
    return bench.atmospheric_pressure_pa * t.total_volume_m3 / bench.rt();
  };
  atol[model::kBalanceGasMass] = rtol * atm_mass_1;
  atol[model::kLvGasMass] = rtol * atm_mass(bench.lv);
  atol[model::kLvLiquidVolume] = rtol * bench.lv.total_volume_m3;
  atol[model::kAoGasMass] = rtol * atm_mass(bench.ao);
  atol[model::kAoLiquidVolume] = rtol * bench.ao.total_volume_m3;
  atol[model::kLaGasMass] = rtol * atm_mass(bench.la);
  atol[model::kLaLiquidVolume] = rtol * bench.la.total_volume_m3;
  if (s.zeta_offset >= 0) atol[s.zeta_offset] = atol[s.zeta_offset + 1] = rtol;
  if (s.integral_offset >= 0) {
    for (int i = 0; i < 7; ++i) atol[s.integral_offset + i] = rtol * atm_mass(bench.lv);
    for (int i = 7; i < 10; ++i) atol[s.integral_offset + i] = rtol * bench.lv.total_volume_m3;
  }

  if (options.integrator == PlantIntegrator::arkode_erk) {
    // Explicit, order 4 (ARKODE's default table of that order), adaptive, with
    // root finding on the valve switches and a reset at each period (the
    // inputs jump there) and at each switch.
    s.erk = ERKStepCreate(Impl::rhs_callback, 0.0, s.y, s.context);
    if (!s.erk) throw std::runtime_error("ARKODE: ERKStepCreate failed");
    check(ERKStepSetUserData(s.erk, &s), "ERKStepSetUserData", 0.0);
    check(ERKStepSetErrHandlerFn(s.erk, Impl::error_callback, &s), "ERKStepSetErrHandlerFn", 0.0);
    check(ERKStepSVtolerances(s.erk, rtol, s.abs_tol), "ERKStepSVtolerances", 0.0);
    check(ERKStepSetOrder(s.erk, 4), "ERKStepSetOrder", 0.0);
    check(ERKStepRootInit(s.erk, 2, Impl::root_callback), "ERKStepRootInit", 0.0);
    check(ERKStepSetNoInactiveRootWarn(s.erk), "ERKStepSetNoInactiveRootWarn", 0.0);
    check(ERKStepSetMaxNumSteps(s.erk, 100000), "ERKStepSetMaxNumSteps", 0.0);
    s.set_modes_from_state();
    return;
  }
  s.cvode = CVodeCreate(CV_BDF, s.context);
  if (!s.cvode) throw std::runtime_error("CVODE: CVodeCreate failed");
  check(CVodeInit(s.cvode, Impl::rhs_callback, 0.0, s.y), "CVodeInit", 0.0);
  check(CVodeSetUserData(s.cvode, &s), "CVodeSetUserData", 0.0);
  // CVODE's own messages go into the exception, not straight to stderr.
  check(CVodeSetErrHandlerFn(s.cvode, Impl::error_callback, &s), "CVodeSetErrHandlerFn", 0.0);
  check(CVodeSVtolerances(s.cvode, rtol, s.abs_tol), "CVodeSVtolerances", 0.0);
  s.jacobian = SUNDenseMatrix(s.size, s.size, s.context);
  s.solver = SUNLinSol_Dense(s.y, s.jacobian, s.context);
  check(CVodeSetLinearSolver(s.cvode, s.solver, s.jacobian), "CVodeSetLinearSolver", 0.0);
  check(CVodeSetJacFn(s.cvode, Impl::jac_callback), "CVodeSetJacFn", 0.0);
  check(CVodeRootInit(s.cvode, 2, Impl::root_callback), "CVodeRootInit", 0.0);
  check(CVodeSetNoInactiveRootWarn(s.cvode), "CVodeSetNoInactiveRootWarn", 0.0);
  check(CVodeSetMaxNumSteps(s.cvode, 100000), "CVodeSetMaxNumSteps", 0.0);
  s.set_modes_from_state();
}

void BenchPlant::Impl::advance_cvode(Impl& s, double t_end, double period_s) {
  // A valve whose pressure difference hovers at zero can cross it twice
  // within one root search; re-read each ideal valve's side from the state,
  // so a missed crossing costs at most one period at ΔP ≈ 0 (no flow either way).
  const auto modes_before = s.ideal_open;
  if (s.options.heart_valves == HeartValveLaw::ideal) s.set_modes_from_state();
  if (s.options.restart_each_period || s.ideal_open != modes_before || s.restart_pending) {
    s.restart_pending = false;
    s.restart(s.t);
    if (s.options.restart_each_period) check(CVodeSetInitStep(s.cvode, period_s), "CVodeSetInitStep", s.t);
  }
  check(CVodeSetStopTime(s.cvode, t_end), "CVodeSetStopTime", s.t);
  double t_reached = s.t;
  bool restarted_after_failure = false;
  while (t_reached < t_end) {
    const int flag = CVode(s.cvode, t_end, s.y, &t_reached, CV_NORMAL);
    if ((flag == CV_ERR_FAILURE || flag == CV_CONV_FAILURE) && !restarted_after_failure) {
      // A hard input jump can defeat the error test of a high-order history;
      // start again from the last good point at order 1, once per period.
      restarted_after_failure = true;
      ++s.failure_restarts;
      s.restart(t_reached);
      check(CVodeSetStopTime(s.cvode, t_end), "CVodeSetStopTime", t_reached);
      continue;
    }
    if (flag < 0) {
      const std::string why = s.diagnose();
      if (!why.empty()) {
        std::ostringstream msg;
        msg << "the bench left the model's domain at t = " << t_reached << " s: " << why;
        throw std::runtime_error(msg.str());
      }
    }
    if (flag < 0 && !s.last_cvode_message.empty()) {
      std::ostringstream msg;
      msg << "CVODE failed at t = " << t_reached << " s: " << s.last_cvode_message;
      throw std::runtime_error(msg.str());
    }
    check(flag, "CVode", t_reached);
    if (flag == CV_ROOT_RETURN) {
      int found[2] = {0, 0};
      check(CVodeGetRootInfo(s.cvode, found), "CVodeGetRootInfo", t_reached);
      for (int valve = 0; valve < 2; ++valve) {
        if (found[valve] == 0) continue;
        ++s.root_events;
        if (s.options.heart_valves == HeartValveLaw::ideal) {
          s.ideal_open[valve] = found[valve] > 0;
        } else {
          s.mynard_passing[valve] = found[valve] > 0;
        }
      }
      // The right-hand side changed form: restart the multistep history.
      s.restart(t_reached);
      check(CVodeSetStopTime(s.cvode, t_end), "CVodeSetStopTime", t_reached);
    }
  }
}

BenchPlant::~BenchPlant() {
  Impl& s = *impl_;
  if (s.erk) ERKStepFree(&s.erk);
  if (s.cvode) CVodeFree(&s.cvode);
  if (s.solver) SUNLinSolFree(s.solver);
  if (s.jacobian) SUNMatDestroy(s.jacobian);
  if (s.abs_tol) N_VDestroy(s.abs_tol);
  if (s.y) N_VDestroy(s.y);
  if (s.context) SUNContext_Free(&s.context);
}

}  // namespace hmcl::sim
