#include "hmcl/sim/plant/bench_plant.hpp"

#include <arkode/arkode_erkstep.h>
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

  PlantStatistics current_counters() const {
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

  void rhs(double time, const double* v, double* dv) const {
    const BenchState<double> x = bench_state(v);
    const auto p = model::bench_pressures(bench, x);
    const auto g = conductances_at(time);
    const auto flows = model::bench_flows(bench, p, g, opening(v));
    Eigen::Map<BenchState<double>>{dv} = model::bench_state_rate(flows) + losses_rate(x, p);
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
    if (relief_open(p)) {
      SM_ELEMENT_D(J, model::kBalanceGasMass, model::kBalanceGasMass) -=
          options.relief_valve_kg_per_pa_s * dp_dx(model::kBalancePressure, model::kBalanceGasMass);
    }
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


  // ---- rk4 ---------------------------------------------------------------
  // Within one interval the modes (ideal_open, mynard_passing) are fixed, so
  // the right-hand side is smooth there; a mode changes only at a located
  // switch. Mynard's dζ/dt is linear in ζ for a given sign of ΔP:
  //   ΔP > 0: 1 − ζ(τ) = (1 − ζ0)·exp(−K_vo ∫ΔP),  ΔP ≤ 0: ζ(τ) = ζ0·exp(K_vc ∫ΔP),
  // and is stiff for an explicit step (K·ΔP up to ~1e6 s⁻¹), so ζ is
  // advanced by that solution with ∫ΔP from the stages' ΔP (Simpson's rule
  // over the step, the trapezoid to its midpoint): exact in ζ, fourth order
  // in the pressures, stable at any K.

  double theta_of(int valve, double zeta) const {
    if (options.heart_valves == HeartValveLaw::ideal) return ideal_open[valve] ? 1.0 : 0.0;
    if (!mynard_passing[valve]) return 0.0;
    const auto& p = valve == kMitral ? options.mitral : options.aortic;
    return model::mynard_flow_coefficient(p, std::max(zeta, model::mynard_flow_threshold(p)));
  }

  double zeta_after(int valve, double zeta0, double pressure_integral) const {
    const auto& p = valve == kMitral ? options.mitral : options.aortic;
    if (ideal_open[valve]) return 1.0 - (1.0 - zeta0) * std::exp(-p.opening_rate_per_pa_s * pressure_integral);
    return zeta0 * std::exp(p.closing_rate_per_pa_s * pressure_integral);
  }

  struct Stage {
    BenchState<double> rate;
    std::array<double, 2> forward;  // ΔP of the mitral and aortic valves
    model::BenchFlows<double> flows;
    BenchState<double> leak;  // losses_rate of the stage's state
  };

  // Pressures and ΔP of a stage's state; false if the state is outside the model.
  bool stage_pressures(const BenchState<double>& x, Stage& st, model::BenchPressures<double>& p) const {
    double v[kStateSize];
    Eigen::Map<BenchState<double>>{v} = x;
    if (!physical(v)) return false;
    p = model::bench_pressures(bench, x);
    st.forward = {model::mitral_forward_pa(p), model::aortic_forward_pa(p)};
    st.leak = losses_rate(x, p);
    return true;
  }

  void stage_rate(double time, const model::BenchPressures<double>& p, const std::array<double, 2>& zeta,
                  Stage& st) const {
    const HeartValveOpening<double> theta{theta_of(kMitral, zeta[kMitral]), theta_of(kAortic, zeta[kAortic])};
    st.flows = model::bench_flows(bench, p, conductances_at(time), theta);
    st.rate = model::bench_state_rate(st.flows) + st.leak;
  }

  // One RK4 step of length h from y0 (the layout of `fixed`) into y1.
  // False if a stage left the model's domain.
  bool rk_step(const double* y0, double t0, double h, double* y1) {
    fixed_rhs += 4;  // (the four stages, counted even if one leaves the domain)
    const bool mynard = zeta_offset >= 0;
    const BenchState<double> x0 = bench_state(y0);
    std::array<double, 2> z0{0.0, 0.0};
    if (mynard) z0 = {y0[zeta_offset + kMitral], y0[zeta_offset + kAortic]};
    auto zeta_at = [&](const std::array<double, 2>& integral) {
      if (!mynard) return z0;
      return std::array<double, 2>{zeta_after(kMitral, z0[kMitral], integral[kMitral]),
                                   zeta_after(kAortic, z0[kAortic], integral[kAortic])};
    };
    Stage s1, s2, s3, s4;
    model::BenchPressures<double> p;
    if (!stage_pressures(x0, s1, p)) return false;
    stage_rate(t0, p, z0, s1);
    const BenchState<double> x2 = x0 + (0.5 * h) * s1.rate;
    if (!stage_pressures(x2, s2, p)) return false;
    stage_rate(t0 + 0.5 * h, p,
               zeta_at({0.25 * h * (s1.forward[0] + s2.forward[0]), 0.25 * h * (s1.forward[1] + s2.forward[1])}), s2);
    const BenchState<double> x3 = x0 + (0.5 * h) * s2.rate;
    if (!stage_pressures(x3, s3, p)) return false;
    stage_rate(t0 + 0.5 * h, p,
               zeta_at({0.25 * h * (s1.forward[0] + s3.forward[0]), 0.25 * h * (s1.forward[1] + s3.forward[1])}), s3);
    const BenchState<double> x4 = x0 + h * s3.rate;
    if (!stage_pressures(x4, s4, p)) return false;
    auto simpson = [&](int i) {
      return h / 6.0 * (s1.forward[i] + 2.0 * s2.forward[i] + 2.0 * s3.forward[i] + s4.forward[i]);
    };
    const std::array<double, 2> integral{simpson(kMitral), simpson(kAortic)};
    const std::array<double, 2> z4 = zeta_at(integral);
    stage_rate(t0 + h, p, z4, s4);
    const BenchState<double> x1 = x0 + (h / 6.0) * (s1.rate + 2.0 * (s2.rate + s3.rate) + s4.rate);
    Eigen::Map<BenchState<double>>{y1} = x1;
    if (mynard) {
      y1[zeta_offset + kMitral] = z4[kMitral];
      y1[zeta_offset + kAortic] = z4[kAortic];
    }
    if (integral_offset >= 0) {
      auto combine = [&](auto flow) { return h / 6.0 * (flow(s1) + 2.0 * (flow(s2) + flow(s3)) + flow(s4)); };
      for (int i = 0; i < layout::kGasValveCount; ++i) {
        y1[integral_offset + i] = y0[integral_offset + i] + combine([i](const Stage& s) { return s.flows.gas_kg_per_s[i]; });
      }
      y1[integral_offset + 7] = y0[integral_offset + 7] + combine([](const Stage& s) { return s.flows.mitral_m3_per_s; });
      y1[integral_offset + 8] = y0[integral_offset + 8] + combine([](const Stage& s) { return s.flows.aortic_m3_per_s; });
      y1[integral_offset + 9] =
          y0[integral_offset + 9] + combine([](const Stage& s) { return s.flows.systemic_m3_per_s; });
    }
    return true;
  }

  // Event functions: 0, 1 the forward ΔP of the mitral and aortic valve
  // (the ideal valve's switch; the Mynard law's); 2, 3 the Mynard opening
  // state minus its flow threshold. Each is "past" (true) on the side its
  // mode says; an event is a mismatch.
  static constexpr int kEventCount = 4;
  double event_value(const double* v, int e) const {
    if (e < 2) {
      const auto p = model::bench_pressures(bench, bench_state(v));
      return e == kMitral ? model::mitral_forward_pa(p) : model::aortic_forward_pa(p);
    }
    const int valve = e - 2;
    return v[zeta_offset + valve] - model::mynard_flow_threshold(valve == kMitral ? options.mitral : options.aortic);
  }
  bool event_side(int e, double value) const { return e < 2 ? value > 0.0 : value >= 0.0; }
  bool event_mode(int e) const { return e < 2 ? ideal_open[e] : mynard_passing[e - 2]; }
  void flip(int e) {
    if (e < 2) {
      ideal_open[e] = !ideal_open[e];
    } else {
      mynard_passing[e - 2] = !mynard_passing[e - 2];
    }
  }
  int event_count() const { return zeta_offset >= 0 ? 4 : 2; }

  // The step length τ ∈ (0, h] at which event e's function crosses to the
  // side opposite its mode, by the Illinois variant of regula falsi on
  // τ ↦ g(rk_step(y0, τ)), to 1e-12 of the step; the end returned is the
  // one just past the crossing, so the new mode agrees with the state there.
  double locate(int e, const double* y0, double t0, double h, double g_end) {
    double lo = 0.0, g_lo = event_value(y0, e), hi = h, g_hi = g_end;
    std::array<double, kMaxSize> trial{};
    int side = 0;
    for (int it = 0; it < 60 && hi - lo > 1e-12 * h; ++it) {
      double tau = (g_hi != g_lo) ? lo + (hi - lo) * g_lo / (g_lo - g_hi) : 0.5 * (lo + hi);
      if (!(tau > lo && tau < hi)) tau = 0.5 * (lo + hi);
      ++fixed_event_evaluations;
      if (!rk_step(y0, t0, tau, trial.data())) {
        hi = tau;  // (a trial outside the model: look earlier)
        g_hi = 0.5 * (g_lo + g_hi);
        continue;
      }
      const double g = event_value(trial.data(), e);
      if (event_side(e, g) == event_mode(e)) {
        lo = tau;
        g_lo = g;
        if (side == -1) g_hi *= 0.5;
        side = -1;
      } else {
        hi = tau;
        g_hi = g;
        if (side == 1) g_lo *= 0.5;
        side = 1;
      }
    }
    return hi;
  }

  [[noreturn]] void left_domain(double time) const {
    const std::string why = diagnose();
    std::ostringstream msg;
    msg << "the bench left the model's domain at t = " << time << " s"
        << (why.empty() ? ": a fixed-step stage reached a state outside it" : ": " + why);
    throw std::runtime_error(msg.str());
  }

  static constexpr int kMaxEventsPerPeriod = 16;

  // An upper bound of the liquid side's fastest rate (Gershgorin on the
  // volumes' Jacobian, every path taken as open): a tank's bottom pressure
  // moves by c_t = P_gas/V_gas + k_t per unit of liquid, each path passes
  // 1/R of a pressure difference. Near a cushion's collapse c_t grows
  // without bound and a fixed step would go unstable (RK4's limit is
  // h·λ ≈ 2.8); normal beats are at h·λ ≈ 0.4 (docs/performance.md).
  double liquid_rate_bound(const double* v) const {
    const model::BenchPressures<double> p = model::bench_pressures(bench, bench_state(v));
    std::array<double, model::kLiquidTankCount> c{};
    for (int t = 0; t < model::kLiquidTankCount; ++t) {
      const auto& tank = bench.tank(t);
      const double gas_volume = tank.total_volume_m3 - v[model::kLiquidTanks[t].liquid_volume];
      c[std::size_t(t)] = p[model::kLiquidTanks[t].gas_pressure] / gas_volume + bench.head_per_volume(tank);
    }
    const double conductance[3] = {1.0 / bench.mitral_resistance_pa_s_per_m3, 1.0 / bench.aortic_resistance_pa_s_per_m3,
                                   1.0 / bench.systemic_resistance_pa_s_per_m3};
    double bound = 0.0;
    for (int t = 0; t < model::kLiquidTankCount; ++t) {
      double row = 0.0;
      for (int p = 0; p < model::kLiquidPathCount; ++p) {
        const auto& path = model::kLiquidPaths[p];
        if (path.from != t && path.to != t) continue;
        const int other = path.from == t ? path.to : path.from;
        row += (c[std::size_t(t)] + c[std::size_t(other)]) * conductance[p];
      }
      bound = std::max(bound, row);
    }
    return bound;
  }
  static constexpr double kStableRk4StepRate = 1.5;  // h·λ kept at or below this

  // Integrates from t to t_target: RK4 steps, each split where a valve
  // switches, and shortened where the liquid side is stiff.
  void integrate_fixed(double t_target) {
    std::array<double, kMaxSize> trial{}, past{};
    double h_max = t_target - t;
    const double stable_h = kStableRk4StepRate / liquid_rate_bound(fixed.data());
    if (stable_h < h_max) {
      if (stable_h < 1e-3 * h_max) left_domain(t);
      h_max = (t_target - t) / std::ceil((t_target - t) / stable_h);
    }
    int halvings = 0;
    while (t < t_target) {
      const double remaining = t_target - t;
      const bool to_target = h_max >= remaining;
      const double h = to_target ? remaining : h_max;
      if (!rk_step(fixed.data(), t, h, trial.data())) {
        // Too long a step near a cushion's collapse: halve it (the domain
        // error names the state if it still fails).
        if (++halvings > 30) left_domain(t);
        h_max = 0.5 * h;
        continue;
      }
      ++fixed_steps;
      int first = -1;
      double tau_first = h;
      if (events_this_period < kMaxEventsPerPeriod) {
        for (int e = 0; e < event_count(); ++e) {
          const double g = event_value(trial.data(), e);
          if (event_side(e, g) == event_mode(e)) continue;
          const double tau = locate(e, fixed.data(), t, h, g);
          if (first < 0 || tau < tau_first) {
            first = e;
            tau_first = tau;
          }
        }
      }
      if (first < 0) {
        std::copy(trial.begin(), trial.begin() + size, fixed.begin());
        t = to_target ? t_target : t + h;
        if (events_this_period >= kMaxEventsPerPeriod) set_modes_from_state();
        continue;
      }
      // Step to just past the first switch, change that valve's mode, go on.
      if (!rk_step(fixed.data(), t, tau_first, past.data())) left_domain(t);
      std::copy(past.begin(), past.begin() + size, fixed.begin());
      t = (to_target && tau_first >= h) ? t_target : t + tau_first;
      flip(first);
      ++root_events;
      ++events_this_period;
    }
  }

  void advance_fixed(double t_end, double period_s) {
    set_modes_from_state();
    events_this_period = 0;
    const int n = std::max(1, options.substeps_per_period);
    const double start = t;
    for (int i = 1; i <= n; ++i) integrate_fixed(i == n ? t_end : start + period_s * double(i) / double(n));
  }

  // ---- arkode_erk ----------------------------------------------------------
  [[noreturn]] void erk_failed(int flag, double time) const {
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

  void advance_erk(double t_end, double period_s) {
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
