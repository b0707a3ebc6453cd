// The inline rounding against the C library's lround / llround: the same integer for every
// value, halves and their neighbours included.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "semesh/util/numeric.hpp"

using namespace semesh;

TEST(Numeric, RoundHalfAwayMatchesLroundOnHalvesAndTheirNeighbours) {
  for (int k = -5000; k <= 5000; ++k) {
    const float half = static_cast<float>(k) + 0.5f;
    for (float x : {half, std::nextafter(half, -1e9f), std::nextafter(half, 1e9f), static_cast<float>(k), std::nextafter(static_cast<float>(k), 1e9f),
                    std::nextafter(static_cast<float>(k), -1e9f)})
      ASSERT_EQ(roundHalfAway(x), std::lround(x)) << x;
    const double half_d = static_cast<double>(k) * 1e6 + 0.5;
    for (double x : {half_d, std::nextafter(half_d, -1e18), std::nextafter(half_d, 1e18)}) ASSERT_EQ(roundHalfAway(x), std::llround(x)) << x;
  }
  for (float x : {0.49999997f, -0.49999997f, 0.5f, -0.5f, 8388607.5f, -8388607.5f, 8388608.0f, 1e20f, -1e20f, 0.0f, -0.0f})
    EXPECT_EQ(roundHalfAway(x), std::lround(x)) << x;
  for (double x : {0.49999999999999994, -0.49999999999999994, 4503599627370495.5, -4503599627370495.5, 4503599627370496.0, 1e17})
    EXPECT_EQ(roundHalfAway(x), std::llround(x)) << x;
}

TEST(Numeric, RoundHalfAwayMatchesLroundOnRandomValues) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> pixel(-3000.0f, 3000.0f);
  std::uniform_real_distribution<double> nanoseconds(-2e9, 2e9);
  for (int i = 0; i < 1000000; ++i) {
    const float x = pixel(rng);
    ASSERT_EQ(roundHalfAway(x), std::lround(x)) << x;
    const double t = nanoseconds(rng);
    ASSERT_EQ(roundHalfAway(t), std::llround(t)) << t;
  }
}
