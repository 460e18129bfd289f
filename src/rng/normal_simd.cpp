// The polar method's scale factors sqrt(-2 ln s / s) in SIMD lanes: portable_log
// (src/rng/portable_math.cpp) written out with Highway, operation for operation. Only IEEE
// +, -, *, /, sqrt and bit operations, no fused multiply-add (the file is compiled with
// -ffp-contract=off, CMakeLists.txt), so every target (SSSE3 ... AVX-512, scalar) gives the bits
// of the scalar code, and Stream::normals the same draws as Stream::normal: the stream contract
// does not change. Compiled once per x86 target through foreach_target.h, chosen at run time.

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "rng/normal_simd.cpp"  // found through this file's include path (src/)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cmath>
#include <cstdint>

#include "ploss/rng/portable_math.hpp"
#include "rng/normal_simd.hpp"

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::normal_simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// portable_log for normal x > 0: x = m 2^e from the bits, m in [sqrt(1/2), sqrt(2)), then
// f - s (f - 2 R) + e ln 2 with the same constants and the same order of operations.
template <class D, class V>
HWY_INLINE V PortableLogNormal(D d, V x) {
  const hn::RebindToSigned<D> di;
  using VI = hn::Vec<decltype(di)>;
  const VI bits = hn::BitCast(di, x);
  const VI biased = hn::ShiftRight<52>(bits);  // x > 0: no sign bit
  V m = hn::BitCast(d, hn::Or(hn::And(bits, hn::Set(di, 0x000FFFFFFFFFFFFFll)), hn::Set(di, 0x3FE0000000000000ll)));
  V e = hn::ConvertTo(d, hn::Sub(biased, hn::Set(di, 1022)));  // exact: |e| < 2^11
  const auto small = hn::Lt(m, hn::Set(d, 0.70710678118654752440));
  m = hn::IfThenElse(small, hn::Mul(m, hn::Set(d, 2.0)), m);
  e = hn::IfThenElse(small, hn::Sub(e, hn::Set(d, 1.0)), e);
  const V f = hn::Sub(m, hn::Set(d, 1.0));
  const V s = hn::Div(f, hn::Add(hn::Set(d, 2.0), f));
  const V s2 = hn::Mul(s, s);
  V r = hn::Set(d, 1.0 / 23.0);
  for (int k = 10; k >= 1; --k) r = hn::Add(hn::Mul(r, s2), hn::Set(d, 1.0 / (2.0 * k + 1.0)));
  r = hn::Mul(r, s2);
  const V log_m = hn::Sub(f, hn::Mul(s, hn::Sub(f, hn::Mul(hn::Set(d, 2.0), r))));
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  return hn::Add(hn::Mul(e, hn::Set(d, kLn2Hi)), hn::Add(log_m, hn::Mul(e, hn::Set(d, kLn2Lo))));
}

void PolarFactors(const double* s, double* f, int n) {
  const hn::ScalableTag<double> d;
  const int L = static_cast<int>(hn::Lanes(d));
  int i = 0;
  for (; i + L <= n; i += L) {
    const auto x = hn::LoadU(d, s + i);
    const auto lg = PortableLogNormal(d, x);
    hn::StoreU(hn::Sqrt(hn::Div(hn::Mul(hn::Set(d, -2.0), lg), x)), d, f + i);
  }
  for (; i < n; ++i) f[i] = std::sqrt(-2.0 * rng::portable_log(s[i]) / s[i]);  // the scalar normal()'s expression
}

}  // namespace ploss::detail::normal_simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace normal_simd {
HWY_EXPORT(PolarFactors);
void polar_factors(const double* s, double* f, int n) { HWY_DYNAMIC_DISPATCH(PolarFactors)(s, f, n); }
}  // namespace normal_simd
void polar_factors(const double* s, double* f, int n) { normal_simd::polar_factors(s, f, n); }
}  // namespace ploss::detail
#endif  // HWY_ONCE
