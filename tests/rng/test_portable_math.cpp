// portable_log: accurate to ~1 ulp of libm's log, and special values as specified.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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
