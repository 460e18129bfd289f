// portable_log (src/rng/portable_math.cpp) in Highway lanes, operation for operation: only IEEE
// +, -, *, / and bit operations, no fused multiply-add (the including file must be compiled
// with -ffp-contract=off), so every SIMD target gives the scalar function's bits. For normal
// x > 0 only (no zero, subnormal, inf or NaN lanes). Included once per target by files that use
// foreach_target.h (Highway's per-target include guard).
#if defined(PLOSS_RNG_PORTABLE_LOG_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef PLOSS_RNG_PORTABLE_LOG_INL_H_
#undef PLOSS_RNG_PORTABLE_LOG_INL_H_
#else
#define PLOSS_RNG_PORTABLE_LOG_INL_H_
#endif

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// x = m 2^e from the bits, m in [sqrt(1/2), sqrt(2)), then f - s (f - 2 R) + e ln 2 with the
// same constants and the same order of operations as the scalar code.
template <class D, class V>
HWY_INLINE V PortableLogNormal(D d, V x) {
  const hn::RebindToSigned<D> di;
  const auto bits = hn::BitCast(di, x);
  const auto biased = hn::ShiftRight<52>(bits);  // x > 0: no sign bit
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

}  // namespace ploss::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // per-target include guard
