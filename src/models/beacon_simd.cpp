// The beacon model's log-likelihood over a whole particle set, vectorised with Highway: one
// particle per lane, the beacons broadcast (nearest-beacon search, the noise law, the floor,
// the Gaussian log density with portable_log). Compiled once per x86 target through
// foreach_target.h (as reward/kernel_simd.cpp), the best target chosen at run time. Only IEEE
// -, *, +, /, min / max and portable_log's operations: with -ffp-contract=off (CMakeLists.txt)
// the results are the same bits on every target and equal to the scalar loop at the end.

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "models/beacon_simd.cpp"  // found through this file's include path (src/)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <type_traits>

#include "models/beacon_simd.hpp"
#include "ploss/core/types.hpp"
#include "ploss/rng/portable_math.hpp"
#include "rng/portable_log-inl.h"

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::beacon_simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int LogPdfN(const BeaconLogPdfArgs& a) {
  const hn::ScalableTag<double> D;
  const int L = static_cast<int>(hn::Lanes(D));
  const double inf = std::numeric_limits<double>::infinity();
  const double half_d = 0.5 * static_cast<double>(a.d);
  const double* x = a.x;
  const double* bc = a.beacons;
  const std::ptrdiff_t ld = a.ld;
  const int nb = a.nb, d = a.d;
  int hits = 0;
  int j = 0;
  // Whole vectors; a last partial one (n >= L) is the vector that ends at particle n - 1: its
  // lanes before j recompute their particles' values, the same bits (lane-wise arithmetic), and
  // are not counted twice in `hits`. Below L particles, the scalar loop.
  // Two passes over chunks of 32 vectors: the nearest beacon, r2 and v into a buffer, then the
  // logarithm and the density. The second pass's iterations are short and independent, so the
  // out-of-order window holds several of them (portable_log is a chain of ~25 dependent
  // operations): in one pass, one vector's beacon search and logarithm filled it. The same
  // operations per lane as before, the same bits.
  const int n_vec = a.n >= L ? a.n + (L - a.n % L) % L : 0;
  constexpr int kChunkVectors = 32;
  constexpr int kMaxL = static_cast<int>(HWY_MAX_BYTES / sizeof(double));
  HWY_ALIGN double vbuf[kChunkVectors * kMaxL];
  HWY_ALIGN double r2buf[kChunkVectors * kMaxL];
  const auto floor = hn::Set(D, a.var_floor);
  for (int c0 = 0; c0 < n_vec; c0 += kChunkVectors * L) {
    const int c1 = std::min(n_vec, c0 + kChunkVectors * L);
    // Pass 1, with the dimension a constant for d = 2 (the scenarios'): the particle's
    // coordinates stay in registers over the beacons (the same operations in the same order).
    const auto pass1 = [&](auto dim_tag) {
      constexpr int kD = decltype(dim_tag)::value;  // 0: d at run time
      const int dd = kD > 0 ? kD : d;
      for (j = c0; j < c1; j += L) {
        const int j0 = j + L <= a.n ? j : a.n - L;  // the lanes j0 .. j0 + L - 1
        const auto fresh = hn::Not(hn::FirstN(D, static_cast<std::size_t>(j - j0)));  // lanes j .. j0 + L - 1
        const auto x0 = hn::LoadU(D, x + j0);
        auto best = hn::Set(D, inf);
        if constexpr (kD == 2) {
          const auto x1 = hn::LoadU(D, x + ld + j0);
          for (int b = 0; b < nb; ++b) {
            const auto d0 = hn::Sub(x0, hn::Set(D, bc[b]));
            const auto d1 = hn::Sub(x1, hn::Set(D, bc[nb + b]));
            best = hn::Min(best, hn::Add(hn::Mul(d0, d0), hn::Mul(d1, d1)));
          }
        } else {
          for (int b = 0; b < nb; ++b) {
            auto diff = hn::Sub(x0, hn::Set(D, bc[b]));
            auto acc = hn::Mul(diff, diff);
            for (int k = 1; k < dd; ++k) {
              diff = hn::Sub(hn::LoadU(D, x + k * ld + j0), hn::Set(D, bc[k * nb + b]));
              acc = hn::Add(acc, hn::Mul(diff, diff));
            }
            best = hn::Min(best, acc);
          }
        }
        auto diff = hn::Sub(hn::Set(D, a.z[0]), x0);
        auto r2 = hn::Mul(diff, diff);
        for (int k = 1; k < dd; ++k) {
          diff = hn::Sub(hn::Set(D, a.z[k]), hn::LoadU(D, x + k * ld + j0));
          r2 = hn::Add(r2, hn::Mul(diff, diff));
        }
        const auto law = hn::Mul(hn::Set(D, a.w), a.capped ? hn::Min(hn::Set(D, 1.0), best) : best);
        hits += static_cast<int>(hn::CountTrue(D, hn::And(fresh, hn::Le(law, floor))));
        hn::Store(hn::Max(floor, law), D, vbuf + (j - c0));
        hn::Store(r2, D, r2buf + (j - c0));
      }
    };
    if (d == 2)
      pass1(std::integral_constant<int, 2>{});
    else
      pass1(std::integral_constant<int, 0>{});
    for (j = c0; j < c1; j += L) {
      const int j0 = j + L <= a.n ? j : a.n - L;
      const auto v = hn::Load(D, vbuf + (j - c0));
      const auto lv = detail::HWY_NAMESPACE::PortableLogNormal(D, v);
      const auto out = hn::Sub(hn::Div(hn::Mul(hn::Set(D, -0.5), hn::Load(D, r2buf + (j - c0))), v),
                               hn::Mul(hn::Set(D, half_d), hn::Add(hn::Set(D, kLog2Pi), lv)));
      hn::StoreU(out, D, a.out + j0);
    }
  }
  j = n_vec;
  for (; j < a.n; ++j) {  // the same arithmetic, one particle at a time
    double best = inf;
    for (int b = 0; b < nb; ++b) {
      double diff = x[j] - bc[b];
      double acc = diff * diff;
      for (int k = 1; k < d; ++k) {
        diff = x[k * ld + j] - bc[k * nb + b];
        acc = acc + diff * diff;
      }
      best = acc < best ? acc : best;
    }
    double diff = a.z[0] - x[j];
    double r2 = diff * diff;
    for (int k = 1; k < d; ++k) {
      diff = a.z[k] - x[k * ld + j];
      r2 = r2 + diff * diff;
    }
    const double law = a.w * (a.capped ? std::min(1.0, best) : best);
    hits += law <= a.var_floor ? 1 : 0;
    const double v = std::max(a.var_floor, law);
    a.out[j] = -0.5 * r2 / v - half_d * (kLog2Pi + rng::portable_log(v));
  }
  return hits;
}

}  // namespace ploss::detail::beacon_simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace beacon_simd {
HWY_EXPORT(LogPdfN);
// Unqualified HWY_DYNAMIC_DISPATCH inside this namespace (works with HWY_COMPILE_ONLY_STATIC too).
int log_pdf_n(const BeaconLogPdfArgs& a) { return HWY_DYNAMIC_DISPATCH(LogPdfN)(a); }
}  // namespace beacon_simd

int beacon_log_pdf_n(const BeaconLogPdfArgs& a) { return beacon_simd::log_pdf_n(a); }
}  // namespace ploss::detail
#endif  // HWY_ONCE
