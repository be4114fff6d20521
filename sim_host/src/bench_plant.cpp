#include "hmcl/sim/bench_plant.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hmcl::sim {
namespace {

using model::BenchState;
using model::GasConductances;
using model::HeartValveOpening;
using model::kStateSize;

constexpr int kMitral = 0;
constexpr int kAortic = 1;

void check(int flag, const char* call, double t) {
  if (flag < 0) {
    std::ostringstream msg;
    msg << "CVODE: " << call << " failed with flag " << flag << " (" << CVodeGetReturnFlagName(flag)
        << ") at t = " << t << " s";
    throw std::runtime_error(msg.str());
  }
}

}  // namespace

// Layout of the integrated vector: the seven bench states, then the two
// Mynard opening states (if used), then the flow integrals (if tracked).
struct BenchPlant::Impl {
  model::BenchParameters<double> bench;
  PlantOptions options;
  int zeta_offset = -1;     // ζ_m, ζ_a
  int integral_offset = -1;  // 7 gas + 3 liquid
  int size = kStateSize;

  SUNContext context = nullptr;
  N_Vector y = nullptr;
  N_Vector abs_tol = nullptr;
  SUNMatrix jacobian = nullptr;
  SUNLinearSolver solver = nullptr;
  void* cvode = nullptr;

  double t = 0.0;
  long step_index = 0;
  // Ideal valves: which side of zero the forward pressure difference is on.
  std::array<bool, 2> ideal_open{false, false};
  // Mynard valves: whether the opening state is past the flow threshold.
  std::array<bool, 2> mynard_passing{false, false};
  GasConductances<double> commanded = GasConductances<double>::Zero();
  GasConductances<double> period_start_conductance = GasConductances<double>::Zero();
  double period_start_time = 0.0;
  long root_events = 0;
  long failure_restarts = 0;
  bool restart_pending = false;
  // CVodeReInit zeroes CVODE's counters; they are summed here before each restart.
  PlantStatistics finished{};

  PlantStatistics current_counters() const {
    PlantStatistics st;
    CVodeGetNumSteps(cvode, &st.steps);
    CVodeGetNumRhsEvals(cvode, &st.rhs_evaluations);
    CVodeGetNumJacEvals(cvode, &st.jacobian_evaluations);
    CVodeGetNumErrTestFails(cvode, &st.error_test_failures);
    CVodeGetNumNonlinSolvIters(cvode, &st.nonlinear_iterations);
    CVodeGetNumLinSolvSetups(cvode, &st.linear_setups);
    CVodeGetNumGEvals(cvode, &st.root_function_evaluations);
    return st;
  }

  void restart(double time) {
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

  double* data() const { return N_VGetArrayPointer(y); }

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

  void rhs(double time, const double* v, double* dv) const {
    const BenchState<double> x = bench_state(v);
    const auto p = model::bench_pressures(bench, x);
    const auto g = conductances_at(time);
    const auto flows = model::bench_flows(bench, p, g, opening(v));
    Eigen::Map<BenchState<double>>{dv} = model::bench_state_rate(flows);
    if (zeta_offset >= 0) {
      dv[zeta_offset + kMitral] =
          model::mynard_opening_rate(options.mitral, v[zeta_offset + kMitral], model::mitral_forward_pa(p));
      dv[zeta_offset + kAortic] =
          model::mynard_opening_rate(options.aortic, v[zeta_offset + kAortic], model::aortic_forward_pa(p));
    }
    if (integral_offset >= 0) {
      for (int i = 0; i < layout::kGasValveCount; ++i) dv[integral_offset + i] = flows.gas_kg_per_s[i];
      dv[integral_offset + 7] = flows.mitral_m3_per_s;
      dv[integral_offset + 8] = flows.aortic_m3_per_s;
      dv[integral_offset + 9] = flows.systemic_m3_per_s;
    }
  }

  // Analytic Jacobian, within the current valve mode.
  void jac(double time, const double* v, SUNMatrix J) const {
    SUNMatZero(J);
    const BenchState<double> x = bench_state(v);
    const auto g = conductances_at(time);
    const auto theta = opening(v);
    const auto dp_dx = model::pressure_jacobian(bench, x);
    const auto df_dp = model::rate_pressure_jacobian(bench, g, theta);
    const model::StateMatrix<double> df_dx = df_dp * dp_dx;
    for (int r = 0; r < kStateSize; ++r)
      for (int c = 0; c < kStateSize; ++c) SM_ELEMENT_D(J, r, c) = df_dx(r, c);

    const auto p = model::bench_pressures(bench, x);
    const double forward[2] = {model::mitral_forward_pa(p), model::aortic_forward_pa(p)};
    // Rows of ∂(forward ΔP)/∂x: mitral P_LA − P_LV, aortic P_LV − P_AO.
    const Eigen::Matrix<double, 1, kStateSize> d_forward[2] = {
        dp_dx.row(model::kLaPressure) - dp_dx.row(model::kLvPressure),
        dp_dx.row(model::kLvPressure) - dp_dx.row(model::kAoPressure)};

    if (zeta_offset >= 0) {
      const model::MynardValveParameters<double>* params[2] = {&options.mitral, &options.aortic};
      const double resistance[2] = {bench.mitral_resistance_pa_s_per_m3,
                                    bench.aortic_resistance_pa_s_per_m3};
      // Volume rows the valve flow enters (+) and leaves (−).
      const int into[2] = {model::kLvLiquidVolume, model::kAoLiquidVolume};
      const int from[2] = {model::kLaLiquidVolume, model::kLvLiquidVolume};
      for (int valve = 0; valve < 2; ++valve) {
        const int zi = zeta_offset + valve;
        const double zeta = v[zi];
        const auto& vp = *params[valve];
        // ζ̇ = (1−ζ)K_vo ΔP or ζ K_vc ΔP.
        const bool opening_now = forward[valve] > 0.0;
        const double dzeta_dzeta =
            opening_now ? -vp.opening_rate_per_pa_s * forward[valve] : vp.closing_rate_per_pa_s * forward[valve];
        const double dzeta_ddp =
            opening_now ? (1.0 - zeta) * vp.opening_rate_per_pa_s : zeta * vp.closing_rate_per_pa_s;
        SM_ELEMENT_D(J, zi, zi) = dzeta_dzeta;
        for (int c = 0; c < kStateSize; ++c) SM_ELEMENT_D(J, zi, c) = dzeta_ddp * d_forward[valve][c];
        // Flow Q = θ(ζ)·ΔP/R depends on ζ through θ.
        if (mynard_passing[valve] && zeta < 1.0) {
          constexpr double kRad = 3.14159265358979323846 / 180.0;
          const double phi_max = vp.max_leaflet_angle_deg * kRad;
          const double area_max = 1.0 - std::cos(phi_max);
          const double area = 1.0 - std::cos(zeta * phi_max);
          const double dtheta = 2.0 * area * std::sin(zeta * phi_max) * phi_max / (area_max * area_max);
          const double dq = dtheta * forward[valve] / resistance[valve];
          SM_ELEMENT_D(J, into[valve], zi) += dq;
          SM_ELEMENT_D(J, from[valve], zi) -= dq;
        }
      }
    }
    if (integral_offset >= 0) {
      // Gas flows g_i·ΔP_i and the three liquid flows, as rows of ∂/∂x.
      const auto& dpx = dp_dx;
      auto row_of = [&](int r, const Eigen::Matrix<double, 1, kStateSize>& d) {
        for (int c = 0; c < kStateSize; ++c) SM_ELEMENT_D(J, r, c) = d[c];
      };
      const int io = integral_offset;
      for (int valve = 0; valve < model::kGasValveCount; ++valve) {
        // g·(P_from − P_to), a boundary's pressure being constant.
        const int from = model::node(model::kGasValveLinks[valve].from).pressure;
        const int to = model::node(model::kGasValveLinks[valve].to).pressure;
        if (from == model::kBoundary) {
          row_of(io + valve, -g[valve] * dpx.row(to));
        } else if (to == model::kBoundary) {
          row_of(io + valve, g[valve] * dpx.row(from));
        } else {
          row_of(io + valve, g[valve] * (dpx.row(from) - dpx.row(to)));
        }
      }
      row_of(io + 7, theta.mitral / bench.mitral_resistance_pa_s_per_m3 * d_forward[kMitral]);
      row_of(io + 8, theta.aortic / bench.aortic_resistance_pa_s_per_m3 * d_forward[kAortic]);
      row_of(io + 9, (dpx.row(model::kAoPressure) - dpx.row(model::kLaPressure)) /
                         bench.systemic_resistance_pa_s_per_m3);
      if (zeta_offset >= 0) {
        // Flow integrals of the Mynard valves also depend on ζ.
        for (int valve = 0; valve < 2; ++valve) {
          const int into = valve == kMitral ? model::kLvLiquidVolume : model::kAoLiquidVolume;
          SM_ELEMENT_D(J, io + 7 + valve, zeta_offset + valve) = SM_ELEMENT_D(J, into, zeta_offset + valve);
        }
      }
    }
  }

  void roots(const double* v, double* g_out) const {
    if (options.heart_valves == HeartValveLaw::ideal) {
      const auto p = model::bench_pressures(bench, bench_state(v));
      g_out[kMitral] = model::mitral_forward_pa(p);
      g_out[kAortic] = model::aortic_forward_pa(p);
    } else {
      g_out[kMitral] = v[zeta_offset + kMitral] - model::mynard_flow_threshold(options.mitral);
      g_out[kAortic] = v[zeta_offset + kAortic] - model::mynard_flow_threshold(options.aortic);
    }
  }

  // Valve modes from the state itself, for a (re)start.
  void set_modes_from_state() {
    const double* v = data();
    const auto p = model::bench_pressures(bench, bench_state(v));
    ideal_open = {model::mitral_forward_pa(p) > 0.0, model::aortic_forward_pa(p) > 0.0};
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

  // Why the state is near the edge of the model, if it is: a cushion about
  // to collapse (tank full of liquid) or a tank drained of gas.
  std::string diagnose() const {
    const double* v = data();
    std::ostringstream out;
    for (int t = 0; t < model::kLiquidTankCount; ++t) {
      const std::string_view name = model::kLiquidTankNames[t];
      const double liquid = v[model::kLiquidTanks[t].liquid_volume], volume = bench.tank(t).total_volume_m3;
      if (liquid > 0.98 * volume) {
        out << name << " tank nearly full of liquid (" << liquid * 1e6 << " of " << volume * 1e6
            << " ml): its gas cushion collapsed";
        return out.str();
      }
      if (liquid < 0.0) {
        out << name << " tank ran dry";
        return out.str();
      }
    }
    return {};
  }

  std::string last_cvode_message;
  static void error_callback(int, const char*, const char*, char* message, void* user) {
    static_cast<Impl*>(user)->last_cvode_message = message;
  }

  static int rhs_callback(realtype time, N_Vector yv, N_Vector ydot, void* user) {
    const Impl* self = static_cast<const Impl*>(user);
    if (!self->physical(N_VGetArrayPointer(yv))) return 1;
    self->rhs(time, N_VGetArrayPointer(yv), N_VGetArrayPointer(ydot));
    return 0;
  }
  static int jac_callback(realtype time, N_Vector yv, N_Vector, SUNMatrix J, void* user, N_Vector,
                          N_Vector, N_Vector) {
    static_cast<const Impl*>(user)->jac(time, N_VGetArrayPointer(yv), J);
    return 0;
  }
  static int root_callback(realtype, N_Vector yv, realtype* gout, void* user) {
    static_cast<const Impl*>(user)->roots(N_VGetArrayPointer(yv), gout);
    return 0;
  }
};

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

BenchPlant::~BenchPlant() {
  Impl& s = *impl_;
  if (s.cvode) CVodeFree(&s.cvode);
  if (s.solver) SUNLinSolFree(s.solver);
  if (s.jacobian) SUNMatDestroy(s.jacobian);
  if (s.abs_tol) N_VDestroy(s.abs_tol);
  if (s.y) N_VDestroy(s.y);
  if (s.context) SUNContext_Free(&s.context);
}

void BenchPlant::set_resistances(double mitral, double aortic, double systemic) {
  Impl& s = *impl_;
  s.bench.mitral_resistance_pa_s_per_m3 = mitral;
  s.bench.aortic_resistance_pa_s_per_m3 = aortic;
  s.bench.systemic_resistance_pa_s_per_m3 = systemic;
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
