// The polar method's scale factors sqrt(-2 ln s / s) in SIMD lanes: portable_log
// (src/rng/portable_math.cpp) written out with Highway (rng/portable_log-inl.h), operation for
// operation. Only IEEE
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
#include "rng/portable_log-inl.h"

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::normal_simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void PolarFactors(const double* s, double* f, int n) {
  const hn::ScalableTag<double> d;
  const int L = static_cast<int>(hn::Lanes(d));
  int i = 0;
  for (; i + L <= n; i += L) {
    const auto x = hn::LoadU(d, s + i);
    const auto lg = detail::HWY_NAMESPACE::PortableLogNormal(d, x);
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
