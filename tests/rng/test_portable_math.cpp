// portable_log: accurate to ~1 ulp of libm's log, and special values as specified.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "ploss/rng/portable_math.hpp"
#include "ploss/rng/stream.hpp"

using ploss::rng::portable_log;

TEST(PortableLog, MatchesLibmWithinTwoUlp) {
  ploss::rng::Stream s(11, ploss::rng::Purpose::kTest);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    // Log-uniform over about 600 decades, plus (0, 1) uniforms as the samplers use them.
    const double x = (i % 2) ? std::exp(s.uniform(-690.0, 690.0)) : s.uniform();
    const double ref = std::log(x);
    const double ulp = std::nextafter(std::fabs(ref), INFINITY) - std::fabs(ref);
    const double err = std::fabs(portable_log(x) - ref) / (ref == 0 ? 1e-300 : ulp);
    worst = std::max(worst, err);
  }
  // libm's log is itself within 1 ulp of the exact value.
  EXPECT_LE(worst, 2.0);
}

TEST(PortableLog, ExactAndSpecialValues) {
  EXPECT_EQ(portable_log(1.0), 0.0);
  EXPECT_NEAR(portable_log(2.0), 0.69314718055994530942, 1e-16);
  EXPECT_NEAR(portable_log(std::exp(1.0)), 1.0, 2e-16);
  EXPECT_NEAR(portable_log(std::numeric_limits<double>::denorm_min()), -744.44007192138126, 1e-12);
  EXPECT_EQ(portable_log(0.0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(portable_log(std::numeric_limits<double>::infinity()), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(portable_log(-1.0)));
  EXPECT_TRUE(std::isnan(portable_log(std::numeric_limits<double>::quiet_NaN())));
}

// portable_sincos_turn(x) against long double libm, with the angle reduced to the nearest quarter
// turn first (exactly: (x + 1/2) / 2^32 has 34 bits), so the reference keeps its relative accuracy
// near zeros of sin and cos. Every quadrant and both halves of each, their edges, and random words.
TEST(PortableSinCosTurn, WithinTwoUlp) {
  ploss::rng::Stream s(12, ploss::rng::Purpose::kTest);
  std::vector<std::uint32_t> xs;
  for (std::uint32_t q = 0; q < 8; ++q)
    for (std::int64_t dx : {0, 1, 2, -1, -2})
      xs.push_back(static_cast<std::uint32_t>(static_cast<std::int64_t>(q) * (std::int64_t{1} << 29) + dx));
  for (int i = 0; i < 200000; ++i) xs.push_back(static_cast<std::uint32_t>(s.next_u64()));
  double worst = 0;
  for (const std::uint32_t x : xs) {
    const long double t = (static_cast<long double>(x) + 0.5L) / 4294967296.0L;  // turns, exact
    const long double k = std::nearbyint(4.0L * t);
    const long double a = 2.0L * 3.14159265358979323846264338327950288L * (t - k / 4.0L);  // |a| <= pi/4
    const long double sa = std::sin(a), ca = std::cos(a);
    const int q = static_cast<int>(k) & 3;
    const long double ref_s = q == 0 ? sa : q == 1 ? ca : q == 2 ? -sa : -ca;
    const long double ref_c = q == 0 ? ca : q == 1 ? -sa : q == 2 ? -ca : sa;
    double got_s = 0, got_c = 0;
    ploss::rng::portable_sincos_turn(x, &got_s, &got_c);
    for (auto [got, ref] : {std::pair{got_s, ref_s}, std::pair{got_c, ref_c}}) {
      const double r = static_cast<double>(ref);
      const double ulp = std::nextafter(std::fabs(r), INFINITY) - std::fabs(r);
      worst = std::max(worst, static_cast<double>(std::fabs(static_cast<long double>(got) - ref)) / ulp);
    }
  }
  EXPECT_LE(worst, 2.0);
  // The identity of the header: a quarter turn on rotates (sin, cos) to (cos, -sin), exactly.
  for (int i = 0; i < 1000; ++i) {
    const auto x = static_cast<std::uint32_t>(xs[static_cast<std::size_t>(40 + i)]);
    double s0, c0, s1, c1;
    ploss::rng::portable_sincos_turn(x, &s0, &c0);
    ploss::rng::portable_sincos_turn(x + (std::uint32_t{1} << 30), &s1, &c1);
    EXPECT_EQ(s1, c0);
    EXPECT_EQ(c1, -s0);
  }
}
