// The low-variance resampler's running sums and their counts, one running sum per lane (Highway, compiled once per x86
// target through foreach_target.h, the best chosen at run time). Each lane takes the estimate
// (c - r) M and corrects it by one point each way against the walk's doubles r + k * step (a
// subtraction, a multiply, an add: -ffp-contract=off, CMakeLists.txt, keeps them unfused, so
// they are the same doubles as the scalar code's). A lane whose estimate is off by more (rare:
// the estimate is off by one at most but for rounding at a point) is redone by the scalar
// points_at_or_below.

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "filter/resample_simd.cpp"  // found through this file's include path (src/)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cstdint>

#include "filter/resample_simd.hpp"

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::resample_simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void RunningSumCounts(const double* w, int n, double r, double step, int m, int* ct) {
  const hn::ScalableTag<double> D;
  const hn::Rebind<std::int32_t, decltype(D)> DI;
  const int L = static_cast<int>(hn::Lanes(D));
  const auto vr = hn::Set(D, r), vstep = hn::Set(D, step), vm = hn::Set(D, static_cast<double>(m));
  const auto zero = hn::Zero(D), one = hn::Set(D, 1.0);
  constexpr int kMaxL = static_cast<int>(HWY_MAX_BYTES / sizeof(double));
  HWY_ALIGN double cb[kMaxL];
  double c = 0.0;
  int i = 0;
  for (; i + L <= n; i += L) {
    // The running sums of this vector's L particles (the serial chain, in the walk's order);
    // the counts below depend on them only, so they overlap the next vector's chain.
    for (int q = 0; q < L; ++q) cb[q] = c = i + q == 0 ? w[0] : c + w[i + q];
    const auto cv = hn::Load(D, cb);
    const auto t = hn::Mul(hn::Sub(cv, vr), vm);
    // t >= 0 (false for NaN) ? (t >= M ? M : trunc(t) + 1) : 0, as the scalar code's int k
    auto k = hn::IfThenElse(hn::Ge(t, zero), hn::IfThenElse(hn::Ge(t, vm), vm, hn::Add(hn::Trunc(t), one)), zero);
    // k -= k > 0 && r + (k - 1) step > c; k += k < M && r + k step <= c (k - 1, k exact doubles)
    const auto km1 = hn::Sub(k, one);
    k = hn::IfThenElse(hn::And(hn::Gt(k, zero), hn::Gt(hn::Add(vr, hn::Mul(km1, vstep)), cv)), km1, k);
    k = hn::IfThenElse(hn::And(hn::Lt(k, vm), hn::Le(hn::Add(vr, hn::Mul(k, vstep)), cv)), hn::Add(k, one), k);
    // Still off (another point on the wrong side): the scalar loops, for this vector's lanes.
    const auto below_bad = hn::And(hn::Gt(k, zero), hn::Gt(hn::Add(vr, hn::Mul(hn::Sub(k, one), vstep)), cv));
    const auto above_bad = hn::And(hn::Lt(k, vm), hn::Le(hn::Add(vr, hn::Mul(k, vstep)), cv));
    hn::StoreU(hn::DemoteTo(DI, k), DI, ct + i);
    if (HWY_UNLIKELY(!hn::AllFalse(D, hn::Or(below_bad, above_bad))))
      for (int q = 0; q < L; ++q) ct[i + q] = points_at_or_below(cb[q], r, step, m);
  }
  for (; i < n; ++i) {
    c = i == 0 ? w[0] : c + w[i];
    ct[i] = points_at_or_below(c, r, step, m);
  }
}

}  // namespace ploss::detail::resample_simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace resample_simd {
HWY_EXPORT(RunningSumCounts);
}  // namespace resample_simd
void running_sum_counts(const double* w, int n, double r, double step, int m, int* ct) {
  HWY_DYNAMIC_DISPATCH(resample_simd::RunningSumCounts)(w, n, r, step, m, ct);
}
}  // namespace ploss::detail
#endif  // HWY_ONCE
