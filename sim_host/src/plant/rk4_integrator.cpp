// plant.integrator = rk4 (docs/model.md §8): classic fourth-order Runge-Kutta,
// a fixed number of substeps per control period, each step split where a
// heart valve switches (located by regula falsi on its event function) and
// shortened where the liquid side is stiff.
#include "bench_plant_impl.hpp"

#include <algorithm>
#include <sstream>

namespace hmcl::sim {

// Within one interval the modes (ideal_open, mynard_passing) are fixed, so
// the right-hand side is smooth there; a mode changes only at a located
// switch. Mynard's dζ/dt is linear in ζ for a given sign of ΔP:
//   ΔP > 0: 1 − ζ(τ) = (1 − ζ0)·exp(−K_vo ∫ΔP),  ΔP ≤ 0: ζ(τ) = ζ0·exp(K_vc ∫ΔP),
// and is stiff for an explicit step (K·ΔP up to ~1e6 s⁻¹), so ζ is
// advanced by that solution with ∫ΔP from the stages' ΔP (Simpson's rule
// over the step, the trapezoid to its midpoint): exact in ζ, fourth order
// in the pressures, stable at any K.

double BenchPlant::Impl::theta_of(int valve, double zeta) const {
  if (options.heart_valves == HeartValveLaw::ideal) return ideal_open[valve] ? 1.0 : 0.0;
  if (!mynard_passing[valve]) return 0.0;
  const auto& p = valve == kMitral ? options.mitral : options.aortic;
  return model::mynard_flow_coefficient(p, std::max(zeta, model::mynard_flow_threshold(p)));
}

double BenchPlant::Impl::zeta_after(int valve, double zeta0, double pressure_integral) const {
  const auto& p = valve == kMitral ? options.mitral : options.aortic;
  if (ideal_open[valve]) return 1.0 - (1.0 - zeta0) * std::exp(-p.opening_rate_per_pa_s * pressure_integral);
  return zeta0 * std::exp(p.closing_rate_per_pa_s * pressure_integral);
}

struct BenchPlant::Impl::Stage {
  BenchState<double> rate;
  std::array<double, 2> forward;  // ΔP of the mitral and aortic valves
  model::BenchFlows<double> flows;
  BenchState<double> leak;  // losses_rate of the stage's state
};

// Pressures and ΔP of a stage's state; false if the state is outside the model.
bool BenchPlant::Impl::stage_pressures(const BenchState<double>& x, Stage& st, model::BenchPressures<double>& p) const {
  double v[kStateSize];
  Eigen::Map<BenchState<double>>{v} = x;
  if (!physical(v)) return false;
  p = model::bench_pressures(bench, x);
  st.forward = {model::mitral_forward_pa(p), model::aortic_forward_pa(p)};
  st.leak = losses_rate(x, p);
  return true;
}

void BenchPlant::Impl::stage_rate(double time, const model::BenchPressures<double>& p,
                                  const std::array<double, 2>& zeta, Stage& st) const {
  const HeartValveOpening<double> theta{theta_of(kMitral, zeta[kMitral]), theta_of(kAortic, zeta[kAortic])};
  st.flows = model::bench_flows(bench, p, conductances_at(time), theta);
  st.rate = model::bench_state_rate(st.flows) + st.leak;
}

// One RK4 step of length h from y0 (the layout of `fixed`) into y1.
// False if a stage left the model's domain.
bool BenchPlant::Impl::rk_step(const double* y0, double t0, double h, double* y1) {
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

double BenchPlant::Impl::event_value(const double* v, int e) const {
  if (e < 2) {
    const auto p = model::bench_pressures(bench, bench_state(v));
    return e == kMitral ? model::mitral_forward_pa(p) : model::aortic_forward_pa(p);
  }
  const int valve = e - 2;
  return v[zeta_offset + valve] - model::mynard_flow_threshold(valve == kMitral ? options.mitral : options.aortic);
}

bool BenchPlant::Impl::event_side(int e, double value) const { return e < 2 ? value > 0.0 : value >= 0.0; }

bool BenchPlant::Impl::event_mode(int e) const { return e < 2 ? ideal_open[e] : mynard_passing[e - 2]; }

void BenchPlant::Impl::flip(int e) {
  if (e < 2) {
    ideal_open[e] = !ideal_open[e];
  } else {
    mynard_passing[e - 2] = !mynard_passing[e - 2];
  }
}

int BenchPlant::Impl::event_count() const { return zeta_offset >= 0 ? 4 : 2; }

// The step length τ ∈ (0, h] at which event e's function crosses to the
// side opposite its mode, by the Illinois variant of regula falsi on
// τ ↦ g(rk_step(y0, τ)), to 1e-12 of the step; the end returned is the
// one just past the crossing, so the new mode agrees with the state there.
double BenchPlant::Impl::locate(int e, const double* y0, double t0, double h, double g_end) {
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

void BenchPlant::Impl::left_domain(double time) const {
  const std::string why = diagnose();
  std::ostringstream msg;
  msg << "the bench left the model's domain at t = " << time << " s"
      << (why.empty() ? ": a fixed-step stage reached a state outside it" : ": " + why);
  throw std::runtime_error(msg.str());
}

// An upper bound of the liquid side's fastest rate (Gershgorin on the
// volumes' Jacobian, every path taken as open): a tank's bottom pressure
// moves by c_t = P_gas/V_gas + k_t per unit of liquid, each path passes
// 1/R of a pressure difference. Near a cushion's collapse c_t grows
// without bound and a fixed step would go unstable (RK4's limit is
// h·λ ≈ 2.8); normal beats are at h·λ ≈ 0.4 (docs/performance.md).
double BenchPlant::Impl::liquid_rate_bound(const double* v) const {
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

// Integrates from t to t_target: RK4 steps, each split where a valve
// switches, and shortened where the liquid side is stiff.
void BenchPlant::Impl::integrate_fixed(double t_target) {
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

void BenchPlant::Impl::advance_fixed(double t_end, double period_s) {
  set_modes_from_state();
  events_this_period = 0;
  const int n = std::max(1, options.substeps_per_period);
  const double start = t;
  for (int i = 1; i <= n; ++i) integrate_fixed(i == n ? t_end : start + period_s * double(i) / double(n));
}

}  // namespace hmcl::sim
