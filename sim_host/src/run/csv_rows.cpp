// The CSV of a run (hmcl-sim --csv, docs/formats.md "CSV"): its columns, one
// row per control period built in place with printf's formatting, and the
// header line.
#include "csv_rows.hpp"

#include <array>
#include <bit>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <limits>
#include <string>
#include <string_view>

#include "hmcl/model/volume_elastance.hpp"
#include "hmcl/sim/run/run.hpp"
#include "hmcl/units.hpp"

namespace hmcl::sim {
namespace {

using units::m3_to_ml;
using units::pa_to_mmhg;

constexpr const char* kColumns[] = {
    "t_s", "v_ref_ml", "v_lv_ml", "v_lv_estimate_ml", "v_ao_ml", "v_la_ml",
    "p1_mmhg", "p_lv_gas_mmhg", "p_lv_mmhg", "p_ao_gas_mmhg", "p_ao_mmhg", "p_la_gas_mmhg", "p_la_mmhg",
    "p1_estimate_mmhg", "p_lv_gas_estimate_mmhg", "p_lv_estimate_mmhg", "p_ao_estimate_mmhg",
    "p_la_estimate_mmhg",
    "p_lv_active_mmhg", "p_lv_passive_mmhg", "c_g_kg_per_pa", "alpha_g_pa_per_kg",
    "q_mitral_ml_s", "q_aortic_ml_s", "q_systemic_ml_s", "mitral_open", "aortic_open",
    "g1_kg_per_pa_s", "g2_kg_per_pa_s", "g3_kg_per_pa_s", "g4_kg_per_pa_s", "g5_kg_per_pa_s",
    "g6_kg_per_pa_s", "g7_kg_per_pa_s", "beat", "status", "fault_code",
    "r_ao_dyn_s_cm5", "r_sys_dyn_s_cm5", "r_mitral_dyn_s_cm5",
    "r_ao_estimate_dyn_s_cm5", "r_sys_estimate_dyn_s_cm5", "r_mitral_estimate_dyn_s_cm5",
    "model_disagreement", "bench_event"};

}  // namespace

namespace detail {

// One CSV row built in place: cells formatted as printf formats them for the
// same conversion and precision ("%.6g" is number(v, general, 6), "%.5f" is
// number(v, fixed, 5)), nan, -nan and inf included: the usual values by an
// exact integer rounding of their binary value (below), the rest by
// std::to_chars, which gives printf's text too. Cells are separated by commas; the row ends with end_row().
class CsvRow {
 public:
  // The widest cell: a fixed-point -DBL_MAX with 6 decimals is 1 + 309 + 1 + 6 characters.
  static constexpr std::size_t kMaxCell = 320;

  void number(double value, std::chars_format format, int precision) {
    separate();
    const bool written = format == std::chars_format::fixed     ? fixed_exactly(value, precision)
                         : format == std::chars_format::general ? general_exactly(value, precision)
                                                                : false;
    if (written) return;
    end_ = std::to_chars(end_, end_ + kMaxCell, value, format, precision).ptr;
  }
  void integer(long long value) {
    separate();
    end_ = std::to_chars(end_, end_ + kMaxCell, value).ptr;
  }
  void end_row() { *end_++ = '\n'; }

  std::size_t cells() const { return cells_; }
  std::string_view text() const { return {buffer_.data(), std::size_t(end_ - buffer_.data())}; }

 private:
  void separate() {
    if (cells_++ > 0) *end_++ = ',';
  }

  // round(|v|·10^decimals), exactly: v = m·2^e, so |v|·10^d = m·10^d·2^e,
  // rounded to the nearest integer with ties to even on the exact product,
  // as printf and to_chars round. False outside the range where that is
  // exact in 128 bits (not finite, subnormal, d outside [0, 22], |v| ≥ 2^10·2^53,
  // below 2^-90, or a result of 2^63 or more).
  static bool scaled_round(double value, int decimals, std::uint64_t& out) {
    if (decimals < 0 || decimals > 22) return false;
    const auto bits = std::bit_cast<std::uint64_t>(value);
    const int biased = int((bits >> 52) & 0x7FF);
    const std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1);
    unsigned __int128 pow10 = 1;
    for (int i = 0; i < decimals; ++i) pow10 *= 10;
    unsigned __int128 scaled = 0;
    if (biased == 0) {
      if (fraction != 0) return false;  // subnormal
    } else {
      if (biased == 0x7FF) return false;  // inf, nan
      const std::uint64_t m = fraction | (std::uint64_t{1} << 52);
      const int e = biased - 1075;  // |v| = m·2^e
      if (e >= 0) {
        if (e > 10 || decimals > 9) return false;
        scaled = (static_cast<unsigned __int128>(m) << e) * pow10;
      } else {
        const int k = -e;
        if (k > 142) return false;  // (|v| < 2^-90: left to to_chars)
        const unsigned __int128 product = static_cast<unsigned __int128>(m) * pow10;  // < 2^127
        if (k >= 128) {
          if (product >> 126) return false;
          scaled = 0;  // below half of 2^k: rounds to 0
        } else {
          scaled = product >> k;
          const unsigned __int128 rest = product - (scaled << k);
          const unsigned __int128 half = static_cast<unsigned __int128>(1) << (k - 1);
          if (rest > half || (rest == half && (scaled & 1) != 0)) ++scaled;
        }
      }
    }
    if (scaled >= (static_cast<unsigned __int128>(1) << 63)) return false;
    out = static_cast<std::uint64_t>(scaled);
    return true;
  }

  static std::uint64_t power_of_ten(int n) {
    std::uint64_t p = 1;
    for (int i = 0; i < n; ++i) p *= 10;
    return p;
  }

  // Writes q/10^decimals with its decimals; with `strip`, without trailing
  // zeros (and without the point if none are left), as %g does.
  void write_scaled(bool negative, std::uint64_t q, int decimals, bool strip) {
    if (negative) *end_++ = '-';
    const std::uint64_t p = power_of_ten(decimals);
    end_ = std::to_chars(end_, end_ + kMaxCell, q / p).ptr;
    std::uint64_t digits = q % p;
    int shown = decimals;
    if (strip) {
      while (shown > 0 && digits % 10 == 0) {
        digits /= 10;
        --shown;
      }
    }
    if (shown == 0) return;
    *end_++ = '.';
    for (int i = shown - 1; i >= 0; --i) {
      end_[i] = char('0' + digits % 10);
      digits /= 10;
    }
    end_ += shown;
  }

  // %.{precision}f of a value of the rows' usual size, exactly, without the
  // general conversion's cost (the rows' cells were most of a row's time).
  // False, and nothing written, where scaled_round is not exact.
  bool fixed_exactly(double value, int precision) {
    std::uint64_t q = 0;
    if (precision > 9 || !scaled_round(value, precision, q)) return false;
    write_scaled(std::signbit(value), q, precision, false);
    return true;
  }

  // %.{precision}g the same way: the decimal exponent X of the value rounded
  // to P significant digits picks the style; -4 ≤ X < P is fixed with
  // P − 1 − X decimals, trailing zeros removed; the exponential style
  // ("1.95403e-07") is written as d.ddddd with its exponent. False where
  // scaled_round is not exact (then to_chars writes the cell).
  bool general_exactly(double value, int precision) {
    const int p = precision == 0 ? 1 : precision;
    if (p > 17 || value == 0.0 || !std::isfinite(value)) return false;
    int x = int(std::floor(std::log10(std::abs(value))));
    std::uint64_t q = 0;
    for (int attempt = 0; attempt < 3; ++attempt) {
      if (!scaled_round(value, p - 1 - x, q)) return false;
      if (q >= power_of_ten(p)) {
        ++x;  // rounds up to the next power of ten, or log10 was low
      } else if (q < power_of_ten(p - 1)) {
        --x;  // log10 was high
      } else {
        break;
      }
      if (attempt == 2) return false;
    }
    // Rounding at the new exponent can reach 10^p again only from below it, at exactly 10^p.
    if (q == power_of_ten(p)) {
      q /= 10;
      ++x;
    }
    const bool negative = std::signbit(value);
    if (x >= -4 && x < p) {
      write_scaled(negative, q, p - 1 - x, true);
      return true;
    }
    write_scaled(negative, q, p - 1, true);
    *end_++ = 'e';
    *end_++ = x < 0 ? '-' : '+';
    const int ax = x < 0 ? -x : x;
    if (ax < 10) *end_++ = '0';
    end_ = std::to_chars(end_, end_ + 4, ax).ptr;
    return true;
  }

  std::array<char, std::size(kColumns) * (kMaxCell + 1) + 1> buffer_;
  char* end_ = buffer_.data();
  std::size_t cells_ = 0;
};

// One cell as CsvRow writes it, for the tests.
std::string format_csv_number(double value, std::chars_format format, int precision) {
  CsvRow row;
  row.number(value, format, precision);
  return std::string(row.text());
}

}  // namespace detail

void write_row(std::FILE* f, double t, const model::BenchParameters<double>& bench,
               const model::BenchParameters<double>& plant_bench, const model::BenchState<double>& x,
               const model::BenchPressures<double>& p, const model::BenchFlows<double>& flows,
               const model::HeartValveOpening<double>& theta, const DriveStep& d, unsigned bench_event) {
  using units::pa_s_m3_to_dyn_s_cm5;
  constexpr auto fixed = std::chars_format::fixed;
  constexpr auto general = std::chars_format::general;
  const double atm = bench.atmospheric_pressure_pa;
  const auto split = model::lv_pressure_split(bench, p[model::kLvGasPressure], x[model::kLvLiquidVolume]);
  const double c_g = model::collective_capacitance(bench, p[model::kLvGasPressure], p[model::kLvPressure]);

  detail::CsvRow row;  // the cells in the order of kColumns
  auto gauge = [&](int ch) { row.number(pa_to_mmhg(p[ch] - atm), fixed, 5); };
  auto estimate = [&](int ch) { row.number(pa_to_mmhg(d.estimated_pressures_pa[ch] - atm), general, 5); };
  row.number(t, fixed, 6);
  row.number(m3_to_ml(d.v_ref_m3), general, 6);
  row.number(m3_to_ml(x[model::kLvLiquidVolume]), fixed, 6);
  row.number(m3_to_ml(d.v_lv_estimate_m3), general, 6);
  row.number(m3_to_ml(x[model::kAoLiquidVolume]), fixed, 6);
  row.number(m3_to_ml(x[model::kLaLiquidVolume]), fixed, 6);
  for (int ch : {model::kBalancePressure, model::kLvGasPressure, model::kLvPressure, model::kAoGasPressure,
                 model::kAoPressure, model::kLaGasPressure, model::kLaPressure}) {
    gauge(ch);
  }
  for (int ch : {model::kBalancePressure, model::kLvGasPressure, model::kLvPressure, model::kAoPressure,
                 model::kLaPressure}) {
    estimate(ch);
  }
  row.number(pa_to_mmhg(split.active_gauge_pa), fixed, 5);
  row.number(pa_to_mmhg(split.passive_pa), fixed, 5);
  row.number(c_g, general, 6);
  row.number(1.0 / c_g, general, 6);
  row.number(m3_to_ml(flows.mitral_m3_per_s), fixed, 5);
  row.number(m3_to_ml(flows.aortic_m3_per_s), fixed, 5);
  row.number(m3_to_ml(flows.systemic_m3_per_s), fixed, 5);
  row.number(theta.mitral, general, 3);
  row.number(theta.aortic, general, 3);
  for (int v = 0; v < layout::kGasValveCount; ++v) row.number(d.conductances[v], general, 6);
  row.integer(d.beat_index);
  row.integer(d.status);
  row.integer(d.fault_code);
  row.number(pa_s_m3_to_dyn_s_cm5(plant_bench.aortic_resistance_pa_s_per_m3), general, 6);
  row.number(pa_s_m3_to_dyn_s_cm5(plant_bench.systemic_resistance_pa_s_per_m3), general, 6);
  row.number(pa_s_m3_to_dyn_s_cm5(plant_bench.mitral_resistance_pa_s_per_m3), general, 6);
  row.number(pa_s_m3_to_dyn_s_cm5(d.r_ao_estimate_pa_s_per_m3), general, 6);
  row.number(pa_s_m3_to_dyn_s_cm5(d.r_sys_estimate_pa_s_per_m3), general, 6);
  row.number(pa_s_m3_to_dyn_s_cm5(d.r_mitral_estimate_pa_s_per_m3), general, 6);
  row.integer(d.model_disagreement ? 1 : 0);
  row.integer(bench_event);
  row.end_row();
  assert(row.cells() == std::size(kColumns));
  const std::string_view text = row.text();
  std::fwrite(text.data(), 1, text.size(), f);
}

std::string csv_header() {
  std::string h;
  for (const char* c : kColumns) {
    h += h.empty() ? "" : ",";
    h += c;
  }
  return h + "\n";
}

}  // namespace hmcl::sim
