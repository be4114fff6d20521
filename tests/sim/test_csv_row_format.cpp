// The CSV rows of hmcl-sim are formatted with std::to_chars: each cell must be
// the text the printf conversion it replaced gave, to the byte.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "csv_table.hpp"
#include "hmcl/sim/run/run.hpp"

namespace {

using hmcl::sim::detail::format_csv_number;

struct Conversion {
  const char* printf_format;
  std::chars_format format;
  int precision;
};

// Every conversion the rows use.
constexpr Conversion kConversions[] = {
    {"%.6f", std::chars_format::fixed, 6},   {"%.5f", std::chars_format::fixed, 5},
    {"%.6g", std::chars_format::general, 6}, {"%.5g", std::chars_format::general, 5},
    {"%.3g", std::chars_format::general, 3},
};

std::string with_printf(const char* format, double value) {
  char buf[512];
  const int n = std::snprintf(buf, sizeof buf, format, value);
  return std::string(buf, std::size_t(n));
}

void expect_as_printf(double value) {
  for (const Conversion& c : kConversions) {
    EXPECT_EQ(format_csv_number(value, c.format, c.precision), with_printf(c.printf_format, value))
        << c.printf_format << " of " << value;
  }
}

TEST(CsvRowFormat, TrickyValuesAsPrintf) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> values = {
      0.0, -0.0, 1.0, -1.0, 1e-300, -1e-300, 1e300, -1e300, 123456.5, 1234567.0, 0.5, 1.5, 2.5,
      0.0000005, -0.0000005, 0.00000049999, 0.000001, 1e-5, 1e-4, 9.9999995, 99999.95, 999999.5, 0.000123456789,
      -0.0000001,  // rounds to -0.000000 in %f
      999.9995, 0.12345650, 1.0000005, 9.5, 0.95, 0.995, 123456.0, 1e15, 1e16, 1e17, 1e22, 1e23,
      std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(), std::numeric_limits<double>::min(),
      std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::epsilon(),
      nan, -nan, std::copysign(nan, -1.0), std::copysign(nan, 1.0), inf, -inf};
  for (double v : values) expect_as_printf(v);
  // The signs printf gives NaN on glibc, which the rows must keep.
  EXPECT_EQ(format_csv_number(std::copysign(nan, -1.0), std::chars_format::general, 6), "-nan");
  EXPECT_EQ(format_csv_number(std::copysign(nan, 1.0), std::chars_format::fixed, 6), "nan");
  EXPECT_EQ(format_csv_number(-inf, std::chars_format::fixed, 5), "-inf");
}

TEST(CsvRowFormat, RandomValuesAsPrintf) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> mantissa(-10.0, 10.0);
  std::uniform_int_distribution<int> exponent(-30, 30);
  for (int i = 0; i < 20000; ++i) expect_as_printf(mantissa(rng) * std::pow(10.0, exponent(rng)));
  // Values on a 6-digit rounding boundary, where a wrong rounding shows.
  std::uniform_int_distribution<long> digits(0, 9999999);
  for (int i = 0; i < 20000; ++i) expect_as_printf((double(digits(rng)) + 0.5) * std::pow(10.0, exponent(rng) % 8 - 7));
  // Exact ties of the fixed conversions (k/2^n with few bits: 0.125, 2.5e-6
  // is not one, but 0.0000005 rounded from binary is near one), and any bits.
  std::uniform_int_distribution<long> small(-4000000, 4000000);
  std::uniform_int_distribution<int> shift(0, 24);
  for (int i = 0; i < 20000; ++i) expect_as_printf(std::ldexp(double(small(rng)), -shift(rng)));
  std::uniform_int_distribution<std::uint64_t> any_bits;
  for (int i = 0; i < 20000; ++i) expect_as_printf(std::bit_cast<double>(any_bits(rng)));
}

// A whole run: every row has as many cells as the header names, and none is
// empty; with expect_nan, some cell is a NaN.
void expect_rectangular_csv(const std::string& args, const std::string& path, bool expect_nan = false) {
  const auto r = hmcl::test::run_tool("hmcl-sim", args + " --quiet --csv " + path);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const hmcl::test::CsvRows rows = hmcl::test::read_csv(path);
  ASSERT_GT(rows.size(), 100u);
  const std::size_t width = rows.front().size();
  // The header is csv_header()'s: the one list of columns (kColumns in csv_rows.cpp).
  const std::string header = hmcl::sim::csv_header();
  EXPECT_EQ(width, std::size_t(std::count(header.begin(), header.end(), ',')) + 1);
  EXPECT_GE(width, 45u) << "the columns of docs/formats.md, bench_event last";
  bool saw_nan = false;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), width) << "row " << i;
    for (const std::string& cell : rows[i]) {
      ASSERT_FALSE(cell.empty()) << "row " << i;
      saw_nan = saw_nan || cell.find("nan") != std::string::npos;
    }
  }
  if (expect_nan) {
    EXPECT_TRUE(saw_nan) << args;
  }
}

TEST(CsvRowFormat, ClosedLoopRunHasWholeRows) {
  expect_rectangular_csv("--scenario pv --duration 6", ::testing::TempDir() + "csv_row_format_pv.csv");
}

TEST(CsvRowFormat, OpenLoopRunWithNanEstimatesHasWholeRows) {
  expect_rectangular_csv("--scenario pv --set drive=open_loop --duration 6",
                         ::testing::TempDir() + "csv_row_format_open.csv", true);
}

}  // namespace
