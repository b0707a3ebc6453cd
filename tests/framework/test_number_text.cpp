// appendGeneral against glibc's printf "%.*g", an independent implementation of the same
// text: every value must come out byte for byte the same.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include "semesh/util/number_text.hpp"

using namespace semesh;

namespace {

std::string printfG(double v, int precision) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::string general(double v, int precision) {
  std::string s;
  appendGeneral(s, v, precision);
  return s;
}

}  // namespace

TEST(NumberText, MatchesPrintfOnEdgeValues) {
  const double values[] = {0.0, -0.0, 1.0, -1.0, 0.5, 0.1, 0.0001, 0.00009999995, 0.000099999, 0.00005, 9.9999995, 9.99999949,
                           99999995.0, 999999.95, 1e9, 999999999.0, 123456789.0, 1e-7, 1.5e-300, 1e300, 0.125, 0.375, 2.5, 1234567.5,
                           std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN(), 12.0, 1200.0, 0.012, 1.0 / 3.0, 2.0 / 3.0};
  for (int precision = 0; precision <= 17; ++precision)
    for (double v : values)
      for (double s : {1.0, -1.0}) EXPECT_EQ(general(s * v, precision), printfG(s * v, precision)) << s * v << " at precision " << precision;
}

TEST(NumberText, AppendsToWhatIsThere) {
  std::string s = "(";
  appendGeneral(s, 1.25, 7);
  s += ", ";
  appendGeneral(s, -0.5, 5);
  EXPECT_EQ(s, "(1.25, -0.5");
}

// The exporters' numbers: float coordinates, normals and scores, at the precisions they use.
TEST(NumberText, MatchesPrintfOnRandomFloats) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(1.0, 10.0);
  std::uniform_int_distribution<int> decade(-7, 10);
  std::size_t checked = 0;
  for (int i = 0; i < 200000; ++i) {
    const float f = static_cast<float>(mantissa(rng) * std::pow(10.0, decade(rng)) * (i % 2 ? -1.0 : 1.0));
    for (int precision : {4, 5, 6, 7, 9}) {
      ASSERT_EQ(general(f, precision), printfG(f, precision)) << f << " at precision " << precision;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 1000000u);
}

// Doubles with few significant digits lie on or near the rounding halves the fast path
// must hand over to the exact one.
TEST(NumberText, MatchesPrintfNearRoundingHalves) {
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<long long> digits(1, 99999999);
  std::uniform_int_distribution<int> decade(-12, 4);
  for (int i = 0; i < 150000; ++i) {
    const double v = static_cast<double>(digits(rng)) * std::pow(10.0, decade(rng)) + (i % 3 == 0 ? 0.5 * std::pow(10.0, decade(rng)) : 0.0);
    for (int precision = 1; precision <= 9; ++precision) ASSERT_EQ(general(v, precision), printfG(v, precision)) << v << " at " << precision;
  }
}

TEST(NumberText, MatchesPrintfOnRandomBitPatterns) {
  std::mt19937_64 rng(13);
  for (int i = 0; i < 100000; ++i) {
    const std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    for (int precision : {1, 3, 6, 7, 9, 12}) ASSERT_EQ(general(v, precision), printfG(v, precision)) << v << " at " << precision;
  }
}
