// The entropy kernel's exponential in Highway lanes, e^x for x <= 0 (ExpNonPositive), and the
// threshold kTinySum below which a lane's one-pass sum is recomputed with its exact maximum (the
// algorithm: reward/kernel_simd.cpp's file comment). Included once per target by the kernel's
// files that use foreach_target.h, reward/kernel_simd.cpp and reward/kernel_replicates_simd.cpp
// (Highway's per-target include guard).
#if defined(PLOSS_REWARD_KERNEL_EXP_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef PLOSS_REWARD_KERNEL_EXP_INL_H_
#undef PLOSS_REWARD_KERNEL_EXP_INL_H_
#else
#define PLOSS_REWARD_KERNEL_EXP_INL_H_
#endif

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The polynomials of Highway 1.0.3's Exp (hwy/contrib/math/math-inl.h, Apache-2.0), written out
// here with the same coefficients and the same Estrin evaluation order (so the same bits) rather
// than called through Highway's internal namespace: e^r - 1 on |r| <= ln 2 / 2.
template <class D, class V>
HWY_INLINE V ExpPolyF64(D d, V x) {
  const V x2 = hn::Mul(x, x);
  const V x4 = hn::Mul(x2, x2);
  const V x8 = hn::Mul(x4, x4);
  const auto c = [&](double v) { return hn::Set(d, v); };
  const V e = hn::MulAdd(
      x8, hn::MulAdd(x2, c(+2.08860621107283687536341e-9), hn::MulAdd(c(+2.51112930892876518610661e-8), x, c(+2.75573911234900471893338e-7))),
      hn::MulAdd(x4,
                 hn::MulAdd(x2, hn::MulAdd(c(+2.75572362911928827629423e-6), x, c(+2.4801587159235472998791e-5)),
                            hn::MulAdd(c(+0.000198412698960509205564975), x, c(+0.00138888888889774492207962))),
                 hn::MulAdd(x2, hn::MulAdd(c(+0.00833333333331652721664984), x, c(+0.0416666666666665047591422)),
                            hn::MulAdd(c(+0.166666666666666851703837), x, c(+0.5)))));
  return hn::MulAdd(e, x2, x);
}
template <class D, class V>
HWY_INLINE V ExpPolyF32(D d, V x) {
  const V x2 = hn::Mul(x, x);
  const V x4 = hn::Mul(x2, x2);
  const auto c = [&](float v) { return hn::Set(d, v); };
  const V e = hn::MulAdd(x4, hn::MulAdd(c(+0.000198527617612853646278381f), x, c(+0.00139304355252534151077271f)),
                         hn::MulAdd(x2, hn::MulAdd(c(+0.00833336077630519866943359f), x, c(+0.0416664853692054748535156f)),
                                    hn::MulAdd(c(+0.166666671633720397949219f), x, c(+0.5f))));
  return hn::MulAdd(e, x2, x);
}

// e^x for x <= 0 (the only arguments the kernel has): Highway's Exp polynomial (1 ulp) with a
// cheaper reduction and reconstruction for this range: k = round(x / ln 2) by the 1.5 * 2^52
// shifter (no int conversions), r = x - k ln 2 in two FMA steps (Highway's split of ln 2), 2^k
// built from the shifter's low bits in one shift, and 0 below -708 (-87 in float), where e^x
// would be subnormal; -inf gives 0. Measured against std::exp: at most 1 ulp (bench --check);
// 1.5 times the throughput of Highway's Exp, which handles the whole range.
template <class D, class V>
HWY_INLINE V ExpNonPositive(D d, V x) {
  using T = hn::TFromD<D>;
  const hn::RebindToSigned<D> di;
  if constexpr (sizeof(T) == sizeof(double)) {
    const V kShift = hn::Set(d, 0x1.8p52);
    const V t = hn::MulAdd(x, hn::Set(d, 1.442695040888963407359924681), kShift);
    const V k = hn::Sub(t, kShift);  // round(x / ln 2), exact
    V r = hn::MulAdd(k, hn::Set(d, -0.6931471805596629565116018), x);
    r = hn::MulAdd(k, hn::Set(d, -0.28235290563031577122588448175e-12), r);
    const V p = hn::Add(ExpPolyF64(d, r), hn::Set(d, 1.0));
    // The low bits of t hold k (two's complement); (k + 1023) << 52 is 2^k for k >= -1022.
    const V scale = hn::BitCast(d, hn::ShiftLeft<52>(hn::Add(hn::BitCast(di, t), hn::Set(di, 1023))));
    return hn::IfThenElseZero(hn::Ge(x, hn::Set(d, -708.0)), hn::Mul(p, scale));
  } else {
    const V kShift = hn::Set(d, 0x1.8p23f);
    const V t = hn::MulAdd(x, hn::Set(d, 1.442695040888963407359924681f), kShift);
    const V k = hn::Sub(t, kShift);
    V r = hn::MulAdd(k, hn::Set(d, -0.693145751953125f), x);
    r = hn::MulAdd(k, hn::Set(d, -1.428606765330187045e-6f), r);
    const V p = hn::Add(ExpPolyF32(d, r), hn::Set(d, 1.0f));
    const V scale = hn::BitCast(d, hn::ShiftLeft<23>(hn::Add(hn::BitCast(di, t), hn::Set(di, 127))));
    return hn::IfThenElseZero(hn::Ge(x, hn::Set(d, -87.0f)), hn::Mul(p, scale));
  }
}

// Below this, a lane's one-pass sum S' = sum_i exp(v_i - M') may have lost precision to
// underflow (see kernel_simd.cpp's file comment) and the lane is recomputed with its exact maximum.
template <class T>
constexpr T kTinySum = sizeof(T) == sizeof(double) ? T(0x1p-600) : T(0x1p-60);

}  // namespace ploss::detail::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // PLOSS_REWARD_KERNEL_EXP_INL_H_
