// The entropy kernel of reward/kernel_simd.cpp (its file comment: the algorithm, the pass chosen per
// lane, the reproducibility) with the lanes over the m replicates of a simplification instead of
// the posterior particles: m same-sized kernels interleaved, one replicate per lane, for the small
// n at which padding the posterior particles to whole vectors wastes most of the lanes. The same
// bits as one kernel call per replicate. Compiled once per x86 target through foreach_target.h,
// with no -march; the best target the CPU supports is chosen at run time by HWY_DYNAMIC_DISPATCH.

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "reward/kernel_replicates_simd.cpp"  // found through this file's include path (src/)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/reward/particle_entropy.hpp"
#include "reward/kernel_exp-inl.h"
#include "reward/kernel_simd.hpp"

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// kernel_simd.cpp's rows_impl with the lanes over replicates instead of posterior particles:
// lane l of a block is replicate rb + l, and for each posterior particle j the terms i = 0, 1,
// ..., n_in - 1 of that replicate are visited in order, each lane with its own mean and weight
// (loads instead of broadcasts). Every lane runs rows_impl's operations on its own replicate's values in
// rows_impl's order (the bound M' of its weights, S' in index order, the same tiny-sum fallback
// and the same assembly of out_j), so out is the same bits as one rows_impl call per replicate.
// With m replicates of n particles it evaluates ceil(m / L) L n^2 terms instead of m ceil(n / L)
// L n: no padding in j, which at small n is most of the lane waste. buf: n_in * L + n_in * L.
template <int kD, class T>
HWY_INLINE void rep_rows_impl(const RepArgs<T>& a, T* HWY_RESTRICT buf) {
  const hn::ScalableTag<T> d;
  const int L = static_cast<int>(hn::Lanes(d));
  const int n = a.n_in, mp = a.mp;
  const int dim = kD > 0 ? kD : a.d;
  constexpr int kMaxL = static_cast<int>(HWY_MAX_BYTES / sizeof(T));
  constexpr T kNegInf = -std::numeric_limits<T>::infinity();
  const std::ptrdiff_t ldm = static_cast<std::ptrdiff_t>(n) * mp, ldx = static_cast<std::ptrdiff_t>(a.n_out) * mp;
  T* HWY_RESTRICT lws = buf;
  T* HWY_RESTRICT vb = buf + static_cast<std::ptrdiff_t>(n) * L;
  const auto vh = hn::Set(d, a.h);
  const auto tiny = hn::Set(d, kTinySum<T>);
  for (int rb = 0; rb < mp; rb += L) {
    // Per lane: M' = max_i ln w_i, lws_i = ln w_i - M' (rows_impl's bound, lane by lane).
    auto mw = hn::Set(d, kNegInf);
    for (int i = 0; i < n; ++i) mw = hn::Max(mw, hn::Load(d, a.log_w + static_cast<std::ptrdiff_t>(i) * mp + rb));
    for (int i = 0; i < n; ++i)
      hn::Store(hn::Sub(hn::Load(d, a.log_w + static_cast<std::ptrdiff_t>(i) * mp + rb), mw), d,
                lws + static_cast<std::ptrdiff_t>(i) * L);
    HWY_ALIGN T mwb[kMaxL];
    hn::Store(mw, d, mwb);
    HWY_ALIGN double baseb[kMaxL];
    for (int l = 0; l < L; ++l) baseb[l] = a.c0 + static_cast<double>(mwb[l]);
    const T* HWY_RESTRICT mrb = a.means + rb;
    for (int j = 0; j < a.n_out; ++j) {
      const T* HWY_RESTRICT xj = a.next + static_cast<std::ptrdiff_t>(j) * mp + rb;
      auto s = hn::Zero(d);
      for (int i = 0; i < n; ++i) {
        const T* HWY_RESTRICT mi = mrb + static_cast<std::ptrdiff_t>(i) * mp;
        auto acc = hn::Zero(d);
        for (int k = 0; k < dim; ++k) {
          const auto r = hn::Sub(hn::Load(d, xj + k * ldx), hn::Load(d, mi + k * ldm));
          acc = hn::MulAdd(r, r, acc);
        }
        s = hn::Add(s, ExpNonPositive(d, hn::MulAdd(vh, acc, hn::Load(d, lws + static_cast<std::ptrdiff_t>(i) * L))));
      }
      const auto low = hn::Lt(s, tiny);
      const bool fallback = !hn::AllFalse(d, low);
      auto vmax = hn::Zero(d);
      auto s2 = hn::Set(d, T(1));
      if (HWY_UNLIKELY(fallback)) {
        vmax = hn::Set(d, kNegInf);
        for (int i = 0; i < n; ++i) {
          const T* HWY_RESTRICT mi = mrb + static_cast<std::ptrdiff_t>(i) * mp;
          auto acc = hn::Zero(d);
          for (int k = 0; k < dim; ++k) {
            const auto r = hn::Sub(hn::Load(d, xj + k * ldx), hn::Load(d, mi + k * ldm));
            acc = hn::MulAdd(r, r, acc);
          }
          const auto v = hn::MulAdd(vh, acc, hn::Load(d, lws + static_cast<std::ptrdiff_t>(i) * L));
          hn::Store(v, d, vb + static_cast<std::ptrdiff_t>(i) * L);
          vmax = hn::Max(vmax, v);
        }
        s2 = hn::Zero(d);
        for (int i = 0; i < n; ++i)
          s2 = hn::Add(s2, ExpNonPositive(d, hn::Sub(hn::Load(d, vb + static_cast<std::ptrdiff_t>(i) * L), vmax)));
      }
      double* oj = a.out + static_cast<std::ptrdiff_t>(j) * mp + rb;
      if constexpr (sizeof(T) == sizeof(double)) {
        const auto base = hn::Load(d, baseb);
        auto o = hn::Add(base, hn::Log(d, s));
        if (HWY_UNLIKELY(fallback)) o = hn::IfThenElse(low, hn::Add(base, hn::Add(vmax, hn::Log(d, s2))), o);
        hn::Store(o, d, oj);
      } else {
        HWY_ALIGN T sb[kMaxL], mb[kMaxL], s2b[kMaxL];
        hn::Store(s, d, sb);
        hn::Store(vmax, d, mb);
        hn::Store(s2, d, s2b);
        for (int l = 0; l < L; ++l)
          oj[l] = sb[l] < kTinySum<T> ? baseb[l] + (static_cast<double>(mb[l]) + std::log(static_cast<double>(s2b[l])))
                                      : baseb[l] + std::log(static_cast<double>(sb[l]));
      }
    }
  }
}

template <class T>
HWY_INLINE void rep_dispatch_dim(const RepArgs<T>& a, T* buf) {
  switch (a.d) {
    case 1: return rep_rows_impl<1>(a, buf);
    case 2: return rep_rows_impl<2>(a, buf);
    case 3: return rep_rows_impl<3>(a, buf);
    default: return rep_rows_impl<0>(a, buf);
  }
}
void RepRowsF64(const RepArgs<double>& a, double* buf) { rep_dispatch_dim(a, buf); }
void RepRowsF32(const RepArgs<float>& a, float* buf) { rep_dispatch_dim(a, buf); }

}  // namespace ploss::detail::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace simd {
HWY_EXPORT(RepRowsF64);
HWY_EXPORT(RepRowsF32);

// HWY_DYNAMIC_DISPATCH unqualified, inside this namespace, as in kernel_simd.cpp (so that it also
// works when only the static target is compiled).
auto rep_rows_f64() { return HWY_DYNAMIC_DISPATCH(RepRowsF64); }
auto rep_rows_f32() { return HWY_DYNAMIC_DISPATCH(RepRowsF32); }
}  // namespace simd

namespace {
// The replicate-lane kernel: interleave the m inputs (in T, centred per replicate for float as
// kernel_simd.cpp's kernel_f32 centres one call), run RepRows, scatter the outputs.
template <class T>
void replicate_kernel(std::span<const ReplicateKernelInput> reps, int n_in, int n_out, int d, double s2) {
  constexpr bool kF32 = sizeof(T) == sizeof(float);
  const int m = static_cast<int>(reps.size());
  const int L = kF32 ? simd::lanes_f32() : simd::lanes_f64();
  const int mp = (m + L - 1) / L * L;
  const std::size_t ni = static_cast<std::size_t>(n_in), no = static_cast<std::size_t>(n_out);
  const std::size_t ump = static_cast<std::size_t>(mp);
  T* mb = simd::scratch<T>(1).get(ni * ump * static_cast<std::size_t>(d + 1));  // means, then log w
  T* lw = mb + ni * ump * static_cast<std::size_t>(d);
  T* xb = simd::scratch<T>(2).get(no * ump * static_cast<std::size_t>(d));
  double* ob = simd::scratch<double>(3).get(no * ump);
  // The interleaved copies, particle by particle with the replicates innermost: each row of
  // mp values is written in order (contiguous stores; the loads run along m arrays). Replicates
  // r >= m (the padding) copy the last one.
  thread_local std::vector<const ReplicateKernelInput*> in;
  thread_local std::vector<double> centre;  // kernel_f32's centres: per replicate and coordinate
  in.resize(ump);
  for (int r = 0; r < mp; ++r) in[static_cast<std::size_t>(r)] = &reps[static_cast<std::size_t>(r < m ? r : m - 1)];
  if constexpr (kF32) {
    centre.resize(ump * static_cast<std::size_t>(d));
    for (int r = 0; r < mp; ++r)
      for (int k = 0; k < d; ++k) {
        const double* mk = in[static_cast<std::size_t>(r)]->means + k * in[static_cast<std::size_t>(r)]->ld_means;
        double c = 0;  // kernel_f32's centre: the mean of this replicate's means
        for (int i = 0; i < n_in; ++i) c += mk[i];
        centre[static_cast<std::size_t>(r) * static_cast<std::size_t>(d) + static_cast<std::size_t>(k)] = c / n_in;
      }
  }
  auto centre_of = [&](int r, int k) {
    return kF32 ? centre[static_cast<std::size_t>(r) * static_cast<std::size_t>(d) + static_cast<std::size_t>(k)] : 0.0;
  };
  thread_local std::vector<const double*> colm, colx;  // coordinate k's column of each replicate
  colm.resize(ump);
  colx.resize(ump);
  for (int k = 0; k < d; ++k) {
    for (int r = 0; r < mp; ++r) {
      const ReplicateKernelInput& x = *in[static_cast<std::size_t>(r)];
      colm[static_cast<std::size_t>(r)] = x.means + k * x.ld_means;
      colx[static_cast<std::size_t>(r)] = x.next + k * x.ld_next;
    }
    for (int i = 0; i < n_in; ++i) {
      T* mo = mb + static_cast<std::size_t>(k) * ni * ump + static_cast<std::size_t>(i) * ump;
      for (int r = 0; r < mp; ++r) {
        const double v = colm[static_cast<std::size_t>(r)][i];
        mo[r] = kF32 ? static_cast<T>(v - centre_of(r, k)) : static_cast<T>(v);
      }
    }
    for (int j = 0; j < n_out; ++j) {
      T* xo = xb + static_cast<std::size_t>(k) * no * ump + static_cast<std::size_t>(j) * ump;
      for (int r = 0; r < mp; ++r) {
        const double v = colx[static_cast<std::size_t>(r)][j];
        xo[r] = kF32 ? static_cast<T>(v - centre_of(r, k)) : static_cast<T>(v);
      }
    }
  }
  for (int i = 0; i < n_in; ++i) {
    T* lo = lw + static_cast<std::size_t>(i) * ump;
    for (int r = 0; r < mp; ++r) lo[r] = static_cast<T>(in[static_cast<std::size_t>(r)]->log_w[i]);
  }
  simd::RepArgs<T> a;
  a.means = mb;
  a.log_w = lw;
  a.n_in = n_in;
  a.d = d;
  a.mp = mp;
  a.next = xb;
  a.n_out = n_out;
  a.h = static_cast<T>(-0.5 / s2);
  a.c0 = -0.5 * d * (kLog2Pi + std::log(s2));
  a.out = ob;
  T* buf = simd::scratch<T>(0).get(2 * ni * static_cast<std::size_t>(L));
  if constexpr (kF32)
    simd::rep_rows_f32()(a, buf);
  else
    simd::rep_rows_f64()(a, buf);
  for (int r = 0; r < m; ++r) {
    double* o = reps[static_cast<std::size_t>(r)].out;
    for (int j = 0; j < n_out; ++j) o[j] = ob[static_cast<std::size_t>(j) * ump + static_cast<std::size_t>(r)];
  }
}
}  // namespace

void isotropic_kernel_log_sums_replicates(std::span<const ReplicateKernelInput> reps, int n_in, int n_out, int d,
                                          double s2, KernelPrecision precision) {
  if (d < 1 || d > kMaxDim) throw Error("isotropic_kernel_log_sums_replicates: dimension out of range");
  if (reps.empty() || n_out <= 0 || n_in <= 0) return;
  if (precision == KernelPrecision::kFloat)
    replicate_kernel<float>(reps, n_in, n_out, d, s2);
  else
    replicate_kernel<double>(reps, n_in, n_out, d, s2);
}

int replicate_kernel_lanes(KernelPrecision precision) {
  return precision == KernelPrecision::kFloat ? simd::lanes_f32() : simd::lanes_f64();
}

bool replicate_lanes_pay(int m, int n_in, int n_out, KernelPrecision precision) {
  const long long L = precision == KernelPrecision::kFloat ? simd::lanes_f32() : simd::lanes_f64();
  // Lane-terms evaluated: ceil(m / L) L n_out n_in with replicates in lanes, against
  // m ceil(n_out / L) L n_in with posterior particles in lanes (one call per replicate).
  const long long rep = (m + L - 1) / L * L * n_out, per_call = m * ((n_out + L - 1) / L * L);
  (void)n_in;
  return m >= 2 && rep < per_call;
}

}  // namespace ploss::detail
#endif  // HWY_ONCE
