// The bench's equations as the integrators call them: the right-hand side
// of docs/model.md §2 (tanks, gas valves, liquid paths) with the heart
// valves' opening (§4, ideal or Mynard) and the losses (leaks, Tank 1's
// relief valve), its analytic Jacobian for CVODE, the valve switches as
// root functions, and why a state left the model's domain.
#include "bench_plant_impl.hpp"

#include <sstream>
#include <string_view>

namespace hmcl::sim {

void BenchPlant::Impl::rhs(double time, const double* v, double* dv) const {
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
void BenchPlant::Impl::jac(double time, const double* v, SUNMatrix J) const {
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

void BenchPlant::Impl::roots(const double* v, double* g_out) const {
  if (options.heart_valves == HeartValveLaw::ideal) {
    const auto p = model::bench_pressures(bench, bench_state(v));
    g_out[kMitral] = model::mitral_forward_pa(p);
    g_out[kAortic] = model::aortic_forward_pa(p);
  } else {
    g_out[kMitral] = v[zeta_offset + kMitral] - model::mynard_flow_threshold(options.mitral);
    g_out[kAortic] = v[zeta_offset + kAortic] - model::mynard_flow_threshold(options.aortic);
  }
}

// Why the state is near the edge of the model, if it is: a cushion about
// to collapse (tank full of liquid) or a tank drained of gas.
std::string BenchPlant::Impl::diagnose() const {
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

int BenchPlant::Impl::rhs_callback(realtype time, N_Vector yv, N_Vector ydot, void* user) {
  const Impl* self = static_cast<const Impl*>(user);
  if (!self->physical(N_VGetArrayPointer(yv))) return 1;
  self->rhs(time, N_VGetArrayPointer(yv), N_VGetArrayPointer(ydot));
  return 0;
}

int BenchPlant::Impl::jac_callback(realtype time, N_Vector yv, N_Vector, SUNMatrix J, void* user, N_Vector,
                                   N_Vector, N_Vector) {
  static_cast<const Impl*>(user)->jac(time, N_VGetArrayPointer(yv), J);
  return 0;
}

int BenchPlant::Impl::root_callback(realtype, N_Vector yv, realtype* gout, void* user) {
  static_cast<const Impl*>(user)->roots(N_VGetArrayPointer(yv), gout);
  return 0;
}

}  // namespace hmcl::sim
