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
#include <cstddef>

#include <Random123/uniform.hpp>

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

// Stream::normal()'s candidate, in lanes: U = (1 | w >> 11) 2^-53 exactly (r123::u01fixedpt:
// the integer is below 2^53, so its conversion is exact), u = 2 U - 1, s = u u + v v, accepted
// when s < 1 and s != 0 (normal() rejects s >= 1 or s == 0; s is never NaN).
int PolarAccept(const std::uint64_t* w, int n, double* bu, double* bv, double* bs, double* bj) {
  const hn::ScalableTag<double> d;
  const hn::RebindToUnsigned<decltype(d)> du;
  const hn::RebindToSigned<decltype(d)> di;
  const int L = static_cast<int>(hn::Lanes(d));
  const auto one_bit = hn::Set(du, 1);
  const auto scale = hn::Set(d, 0x1p-53);
  const auto two = hn::Set(d, 2.0);
  const auto one = hn::Set(d, 1.0);
  const auto zero = hn::Zero(d);
  const auto lane = hn::Iota(d, 0.0);
  auto uniform = [&](hn::VFromD<decltype(du)> x) {
    return hn::Mul(hn::ConvertTo(d, hn::BitCast(di, hn::Or(hn::ShiftRight<11>(x), one_bit))), scale);
  };
  std::size_t acc = 0;
  int j = 0;
  for (; j + L <= n; j += L) {
    hn::VFromD<decltype(du)> a, b;
    hn::LoadInterleaved2(du, w + 2 * static_cast<std::size_t>(j), a, b);
    const auto u = hn::Sub(hn::Mul(two, uniform(a)), one);
    const auto v = hn::Sub(hn::Mul(two, uniform(b)), one);
    const auto s = hn::Add(hn::Mul(u, u), hn::Mul(v, v));
    const auto ok = hn::And(hn::Lt(s, one), hn::Ne(s, zero));
    hn::CompressStore(u, ok, d, bu + acc);
    hn::CompressStore(v, ok, d, bv + acc);
    hn::CompressStore(hn::Add(lane, hn::Set(d, static_cast<double>(j))), ok, d, bj + acc);
    acc += hn::CompressStore(s, ok, d, bs + acc);
  }
  for (; j < n; ++j) {  // normal()'s scalar expressions
    const double u = 2.0 * r123::u01fixedpt<double>(w[2 * static_cast<std::size_t>(j)]) - 1.0;
    const double v = 2.0 * r123::u01fixedpt<double>(w[2 * static_cast<std::size_t>(j) + 1]) - 1.0;
    const double s = u * u + v * v;
    if (s >= 1.0 || s == 0.0) continue;
    bu[acc] = u;
    bv[acc] = v;
    bs[acc] = s;
    bj[acc] = j;
    ++acc;
  }
  return static_cast<int>(acc);
}

}  // namespace ploss::detail::normal_simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace normal_simd {
HWY_EXPORT(PolarFactors);
HWY_EXPORT(PolarAccept);
void polar_factors(const double* s, double* f, int n) { HWY_DYNAMIC_DISPATCH(PolarFactors)(s, f, n); }
int polar_accept(const std::uint64_t* w, int n, double* u, double* v, double* s, double* j) {
  return HWY_DYNAMIC_DISPATCH(PolarAccept)(w, n, u, v, s, j);
}
}  // namespace normal_simd
int polar_accept(const std::uint64_t* w, int n, double* u, double* v, double* s, double* j) {
  return normal_simd::polar_accept(w, n, u, v, s, j);
}
void polar_factors(const double* s, double* f, int n) { normal_simd::polar_factors(s, f, n); }
}  // namespace ploss::detail
#endif  // HWY_ONCE
