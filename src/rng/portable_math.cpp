// Compiled with -ffp-contract=off (see CMakeLists.txt): the bits must not depend on FMA.
#include "ploss/rng/portable_math.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "box_muller.hpp"

namespace ploss::rng {

namespace {
// 1 / (2k + 1), k = 0..11, as the division rounds it.
constexpr std::array<double, 12> kInvOdd = [] {
  std::array<double, 12> c{};
  for (int k = 0; k < 12; ++k) c[static_cast<std::size_t>(k)] = 1.0 / (2.0 * k + 1.0);
  return c;
}();
}  // namespace

double portable_log(double x) {
  if (std::isnan(x) || x < 0.0) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0.0) return -std::numeric_limits<double>::infinity();
  if (std::isinf(x)) return x;

  // x = m 2^e, m in [0.5, 1), exact: from the bits for a normal x (what frexp gives, without the
  // library call), frexp for a subnormal.
  int e = 0;
  double m = 0.0;
  const std::uint64_t b = std::bit_cast<std::uint64_t>(x);
  const int biased = static_cast<int>(b >> 52);  // x > 0: no sign bit
  if (biased != 0) {
    e = biased - 1022;
    m = std::bit_cast<double>((b & 0x000FFFFFFFFFFFFFull) | 0x3FE0000000000000ull);
  } else {
    m = std::frexp(x, &e);
  }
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
  double r = kInvOdd[11];  // 1/23
  for (int k = 10; k >= 1; --k) r = r * s2 + kInvOdd[k];
  r *= s2;
  const double log_m = f - s * (f - 2.0 * r);
  // ln 2 is split so that e * kLn2Hi is exact and the rounding error stays in the small terms.
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 0x3FE62E42FEE00000: e * hi is exact
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  const double de = static_cast<double>(e);
  return de * kLn2Hi + (log_m + de * kLn2Lo);
}

void portable_sincos_turn(std::uint32_t x, double* sin_out, double* cos_out) {
  namespace bm = detail::box_muller;
  // 2 pi (x + 1/2) 2^-32 = q pi/2 + a, q = x >> 30, a = (r + 1/2) (pi/2) 2^-30, r = x mod 2^30.
  // In the upper half of the quadrant, a = pi/2 - phi with phi from r' = 2^30 - 1 - r, so that
  // 0 < phi < pi/4 always and (sin a, cos a) = (cos phi, sin phi). Exact integer steps.
  const std::uint32_t q = x >> 30;
  std::uint32_t r = x & 0x3FFFFFFFu;
  const bool upper = r >= 0x20000000u;
  if (upper) r = 0x3FFFFFFFu - r;
  const double phi = (static_cast<double>(r) + 0.5) * bm::kQuadrantStep;
  const double z = phi * phi;
  double ps = bm::kSin[bm::kSinTerms - 1];
  for (int k = bm::kSinTerms - 2; k >= 0; --k) ps = ps * z + bm::kSin[static_cast<std::size_t>(k)];
  double pc = bm::kCos[bm::kCosTerms - 1];
  for (int k = bm::kCosTerms - 2; k >= 0; --k) pc = pc * z + bm::kCos[static_cast<std::size_t>(k)];
  const double sin_phi = phi + phi * z * ps;
  const double cos_phi = 1.0 + z * pc;
  // Quadrant q: (sin, cos)(q pi/2 + a) = (s, c), (c, -s), (-s, -c), (-c, s) for q = 0..3.
  const bool swap = upper != ((q & 1u) != 0);
  const double sm = swap ? cos_phi : sin_phi, cm = swap ? sin_phi : cos_phi;
  *sin_out = (q & 2u) ? -sm : sm;
  *cos_out = ((q + 1u) & 2u) ? -cm : cm;
}

}  // namespace ploss::rng
