// Compiled with -ffp-contract=off (see CMakeLists.txt): the bits must not depend on FMA.
#include "ploss/rng/portable_math.hpp"

#include <cmath>
#include <limits>

namespace ploss::rng {

double portable_log(double x) {
  if (std::isnan(x) || x < 0.0) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0.0) return -std::numeric_limits<double>::infinity();
  if (std::isinf(x)) return x;

  int e = 0;
  double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1), exact (also for subnormals)
  constexpr double kSqrtHalf = 0.70710678118654752440;
  if (m < kSqrtHalf) {  // bring m into [sqrt(1/2), sqrt(2)) so that |s| <= 0.1716
    m *= 2.0;
    e -= 1;
  }
  // ln m = ln(1 + f) = 2 atanh(s), s = f / (2 + f), and 2 atanh(s) = 2 s + 2 s R with
  // R = s^2/3 + s^4/5 + ...; since 2 s = f - s f, ln(1 + f) = f - s (f - 2 R): the large term f is
  // exact and only the small correction is rounded. With s^2 <= 0.0295, 11 terms of R leave a
  // truncation error below 1e-19 relative.
  const double f = m - 1.0;
  const double s = f / (2.0 + f);
  const double s2 = s * s;
  double r = 1.0 / 23.0;
  for (int k = 10; k >= 1; --k) r = r * s2 + 1.0 / (2.0 * k + 1.0);
  r *= s2;
  const double log_m = f - s * (f - 2.0 * r);
  // ln 2 is split so that e * kLn2Hi is exact and the rounding error stays in the small terms.
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 0x3FE62E42FEE00000: e * hi is exact
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  const double de = static_cast<double>(e);
  return de * kLn2Hi + (log_m + de * kLn2Lo);
}

}  // namespace ploss::rng
