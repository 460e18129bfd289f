// The O(N^2) isotropic Gaussian kernel log-sums of the particle entropy, vectorised with Highway
// (DESIGN 2.3 and 6; docs/PERFORMANCE.md). The file is compiled once per x86 target (SSSE3,
// SSE4, AVX2, AVX-512, ...) through foreach_target.h, with no -march, and the best target the CPU
// supports is chosen at run time by HWY_DYNAMIC_DISPATCH.
//
// Algorithm, per posterior particle j (exact in the sense of the maths: every one of the N terms
// enters, no cut-off):
//   pass 1: v_i = ln w_i - |x'_j - mu_i|^2 / (2 s2) for all i, into a per-thread buffer, and
//           M = max_i v_i (vector max, then the lanes);
//   pass 2: S = sum_i exp(v_i - M) with Highway's Exp (1 ulp), four vector accumulators;
//   out_j = c0 + M + ln S.
// Two passes rather than one with a bound: no cheap bound on max_i v_i is safe for a particle far
// from every mean (exp(v - bound) would underflow for every i), and pass 1 costs a few flops per
// term against the ~25 of the exponential. S >= 1 (the maximum contributes exp(0)), so ln S is
// finite. ln w_i = -inf (a zero weight) gives exp(-inf) = 0: Highway's Exp returns 0 below -1000.
//
// Reproducibility: out_j depends only on j's inputs and on the SIMD target (the lane count fixes
// the order of the additions), never on the thread count or the schedule; the caller sums the
// out_j in index order. A different target (another CPU) can change the last bits.
//
// No allocation in the hot loop: the per-thread buffers are thread_local and only grow.

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "reward/kernel_simd.cpp"  // found through this file's include path (src/)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <omp.h>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/reward/particle_entropy.hpp"

#ifndef PLOSS_KERNEL_SIMD_ARGS_ONCE
#define PLOSS_KERNEL_SIMD_ARGS_ONCE
namespace ploss::detail::simd {
// One call's inputs, in the lane type T (double, or float for the single-precision kernel).
// means: column-major n_in x d with leading dimension ld_means; next: column-major, ld_next.
template <class T>
struct Args {
  const T* means = nullptr;
  std::ptrdiff_t ld_means = 0;
  const T* log_w = nullptr;
  int n_in = 0;
  int d = 0;
  const T* next = nullptr;
  std::ptrdiff_t ld_next = 0;
  T h = 0;          // -1 / (2 s2)
  double c0 = 0;    // ln of the Gaussian's normaliser
  double* out = nullptr;
};
}  // namespace ploss::detail::simd
#endif

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Rows j in [j0, j1); buf holds at least n_in rounded up to the lane count.
template <int kD, class T>
HWY_INLINE void rows_impl(const Args<T>& a, int j0, int j1, T* HWY_RESTRICT buf) {
  const hn::ScalableTag<T> d;
  const std::size_t L = hn::Lanes(d);
  const std::size_t n = static_cast<std::size_t>(a.n_in);
  const std::size_t nfull = n / L * L;
  const std::size_t npad = (n + L - 1) / L * L;
  const int dim = kD > 0 ? kD : a.d;
  const T neg_inf = -std::numeric_limits<T>::infinity();
  // The last partial vector of the inputs, copied once and padded with mean 0 and ln w = -inf,
  // so that every term goes through the same vector arithmetic and padded lanes give v = -inf.
  constexpr std::size_t kMaxL = HWY_MAX_BYTES / sizeof(T);
  HWY_ALIGN T tail_m[kMaxDim * kMaxL];
  HWY_ALIGN T tail_lw[kMaxL];
  const bool has_tail = npad > nfull;
  if (has_tail) {
    for (std::size_t l = 0; l < L; ++l) {
      const std::size_t i = nfull + l;
      tail_lw[l] = i < n ? a.log_w[i] : neg_inf;
      for (int k = 0; k < dim; ++k) tail_m[k * L + l] = i < n ? a.means[k * a.ld_means + static_cast<std::ptrdiff_t>(i)] : T(0);
    }
  }
  const auto vh = hn::Set(d, a.h);
  for (int j = j0; j < j1; ++j) {
    T xj[kMaxDim];
    for (int k = 0; k < dim; ++k) xj[k] = a.next[j + k * a.ld_next];
    // Pass 1: v_i and their maximum.
    auto vmax = hn::Set(d, neg_inf);
    for (std::size_t i = 0; i < nfull; i += L) {
      auto acc = hn::Zero(d);
      for (int k = 0; k < dim; ++k) {
        const auto r = hn::Sub(hn::Set(d, xj[k]), hn::LoadU(d, a.means + k * a.ld_means + i));
        acc = hn::MulAdd(r, r, acc);
      }
      const auto v = hn::MulAdd(vh, acc, hn::LoadU(d, a.log_w + i));
      hn::StoreU(v, d, buf + i);
      vmax = hn::Max(vmax, v);
    }
    if (has_tail) {
      auto acc = hn::Zero(d);
      for (int k = 0; k < dim; ++k) {
        const auto r = hn::Sub(hn::Set(d, xj[k]), hn::Load(d, tail_m + k * L));
        acc = hn::MulAdd(r, r, acc);
      }
      const auto v = hn::MulAdd(vh, acc, hn::Load(d, tail_lw));
      hn::StoreU(v, d, buf + nfull);
      vmax = hn::Max(vmax, v);
    }
    const auto vm = hn::MaxOfLanes(d, vmax);  // every lane holds the maximum
    // Pass 2: sum of exp(v_i - m), four independent accumulators (fixed order).
    auto s0 = hn::Zero(d), s1 = hn::Zero(d), s2 = hn::Zero(d), s3 = hn::Zero(d);
    std::size_t i = 0;
    for (; i + 4 * L <= npad; i += 4 * L) {
      s0 = hn::Add(s0, hn::Exp(d, hn::Sub(hn::LoadU(d, buf + i), vm)));
      s1 = hn::Add(s1, hn::Exp(d, hn::Sub(hn::LoadU(d, buf + i + L), vm)));
      s2 = hn::Add(s2, hn::Exp(d, hn::Sub(hn::LoadU(d, buf + i + 2 * L), vm)));
      s3 = hn::Add(s3, hn::Exp(d, hn::Sub(hn::LoadU(d, buf + i + 3 * L), vm)));
    }
    for (; i < npad; i += L) s0 = hn::Add(s0, hn::Exp(d, hn::Sub(hn::LoadU(d, buf + i), vm)));
    const T s = hn::GetLane(hn::SumOfLanes(d, hn::Add(hn::Add(s0, s1), hn::Add(s2, s3))));
    a.out[j] = a.c0 + static_cast<double>(hn::GetLane(vm)) + std::log(static_cast<double>(s));
  }
}

template <class T>
HWY_INLINE void rows_dispatch_dim(const Args<T>& a, int j0, int j1, T* buf) {
  switch (a.d) {
    case 1: return rows_impl<1>(a, j0, j1, buf);
    case 2: return rows_impl<2>(a, j0, j1, buf);
    case 3: return rows_impl<3>(a, j0, j1, buf);
    default: return rows_impl<0>(a, j0, j1, buf);
  }
}

void RowsF64(const Args<double>& a, int j0, int j1, double* buf) { rows_dispatch_dim(a, j0, j1, buf); }
void RowsF32(const Args<float>& a, int j0, int j1, float* buf) { rows_dispatch_dim(a, j0, j1, buf); }

// The probe: out_j = sum_i exp(h |x_j - y_i|^2) for 2-D points, rows [j0, j1); n_y a multiple
// of nothing in particular (scalar tail). One fused loop, no max, no log.
void ProbeRowsF64(const double* x0, const double* x1, int j0, int j1, const double* y0, const double* y1, int n_y,
                  double h, double* out) {
  const hn::ScalableTag<double> d;
  const std::size_t L = hn::Lanes(d);
  const std::size_t n = static_cast<std::size_t>(n_y);
  const auto vh = hn::Set(d, h);
  for (int j = j0; j < j1; ++j) {
    const auto a0 = hn::Set(d, x0[j]), a1 = hn::Set(d, x1[j]);
    auto s0 = hn::Zero(d), s1 = hn::Zero(d);
    std::size_t i = 0;
    for (; i + 2 * L <= n; i += 2 * L) {
      const auto r0 = hn::Sub(a0, hn::LoadU(d, y0 + i)), r1 = hn::Sub(a1, hn::LoadU(d, y1 + i));
      const auto q0 = hn::Sub(a0, hn::LoadU(d, y0 + i + L)), q1 = hn::Sub(a1, hn::LoadU(d, y1 + i + L));
      s0 = hn::Add(s0, hn::Exp(d, hn::Mul(vh, hn::MulAdd(r0, r0, hn::Mul(r1, r1)))));
      s1 = hn::Add(s1, hn::Exp(d, hn::Mul(vh, hn::MulAdd(q0, q0, hn::Mul(q1, q1)))));
    }
    for (; i + L <= n; i += L) {
      const auto r0 = hn::Sub(a0, hn::LoadU(d, y0 + i)), r1 = hn::Sub(a1, hn::LoadU(d, y1 + i));
      s0 = hn::Add(s0, hn::Exp(d, hn::Mul(vh, hn::MulAdd(r0, r0, hn::Mul(r1, r1)))));
    }
    double s = hn::GetLane(hn::SumOfLanes(d, hn::Add(s0, s1)));
    for (; i < n; ++i) {
      const double r0 = x0[j] - y0[i], r1 = x1[j] - y1[i];
      s += std::exp(h * (r0 * r0 + r1 * r1));
    }
    out[j] = s;
  }
}

const char* TargetNameHere() { return hwy::TargetName(HWY_TARGET); }

}  // namespace ploss::detail::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace simd {
HWY_EXPORT(RowsF64);
HWY_EXPORT(RowsF32);
HWY_EXPORT(ProbeRowsF64);
HWY_EXPORT(TargetNameHere);

// Below this many kernel terms a call runs on the calling thread: a fork/join costs more than
// the work (the simplified path's n <= 175 filters), and results do not depend on it anyway.
constexpr double kParallelTerms = 1 << 16;

template <class T>
std::vector<T>& scratch(int slot) {
  thread_local std::vector<T> bufs[3];
  return bufs[slot];
}

// Runs rows(j0, j1, buf) over [0, n_out), in parallel when the call is big enough and not already
// inside a parallel region; each thread has its own buffer of buf_len.
template <class T, class F>
void for_rows(int n_out, int n_in, std::size_t buf_len, F&& rows) {
  const bool parallel = static_cast<double>(n_out) * n_in >= kParallelTerms && !omp_in_parallel() &&
                        omp_get_max_threads() > 1;
  if (!parallel) {
    auto& buf = scratch<T>(0);
    if (buf.size() < buf_len) buf.resize(buf_len);
    rows(0, n_out, buf.data());
    return;
  }
#pragma omp parallel
  {
    auto& buf = scratch<T>(0);
    if (buf.size() < buf_len) buf.resize(buf_len);
    const int nt = omp_get_num_threads(), t = omp_get_thread_num();
    // Static contiguous blocks (schedule(static) without a chunk): each j is computed the same
    // way whichever thread owns it.
    const int j0 = static_cast<int>(static_cast<long long>(n_out) * t / nt);
    const int j1 = static_cast<int>(static_cast<long long>(n_out) * (t + 1) / nt);
    rows(j0, j1, buf.data());
  }
}

constexpr std::size_t kMaxLanes = 64;  // >= any target's lane count for float (AVX-512: 16)
}  // namespace simd

namespace {
void kernel_f64(const KernelView& v) {
  simd::Args<double> a;
  a.means = v.means;
  a.ld_means = v.ld_means;
  a.log_w = v.log_w;
  a.n_in = v.n_in;
  a.d = v.d;
  a.next = v.next;
  a.ld_next = v.ld_next;
  a.h = -0.5 / v.s2;
  a.c0 = -0.5 * v.d * (kLog2Pi + std::log(v.s2));
  a.out = v.out;
  const auto fn = HWY_DYNAMIC_DISPATCH(simd::RowsF64);
  simd::for_rows<double>(v.n_out, v.n_in, static_cast<std::size_t>(v.n_in) + simd::kMaxLanes,
                         [&](int j0, int j1, double* buf) { fn(a, j0, j1, buf); });
}

void kernel_f32(const KernelView& v) {
  const int n_in = v.n_in, n_out = v.n_out, d = v.d;
  // Single-precision copies, centred on the mean of the means (in double) so that the float
  // coordinates are of the size of the belief's spread, not of its position.
  auto& fm = simd::scratch<float>(1);
  auto& fx = simd::scratch<float>(2);
  if (fm.size() < static_cast<std::size_t>(n_in) * (d + 1)) fm.resize(static_cast<std::size_t>(n_in) * (d + 1));
  if (fx.size() < static_cast<std::size_t>(n_out) * d) fx.resize(static_cast<std::size_t>(n_out) * d);
  for (int k = 0; k < d; ++k) {
    const double* mk_in = v.means + k * v.ld_means;
    const double* xk_in = v.next + k * v.ld_next;
    double c = 0;
    for (int i = 0; i < n_in; ++i) c += mk_in[i];
    c /= n_in;
    float* mk = fm.data() + static_cast<std::size_t>(k) * n_in;
    float* xk = fx.data() + static_cast<std::size_t>(k) * n_out;
    for (int i = 0; i < n_in; ++i) mk[i] = static_cast<float>(mk_in[i] - c);
    for (int j = 0; j < n_out; ++j) xk[j] = static_cast<float>(xk_in[j] - c);
  }
  float* lw = fm.data() + static_cast<std::size_t>(d) * n_in;
  for (int i = 0; i < n_in; ++i) lw[i] = static_cast<float>(v.log_w[i]);  // -inf stays -inf
  simd::Args<float> a;
  a.means = fm.data();
  a.ld_means = n_in;
  a.log_w = lw;
  a.n_in = n_in;
  a.d = d;
  a.next = fx.data();
  a.ld_next = n_out;
  a.h = static_cast<float>(-0.5 / v.s2);
  a.c0 = -0.5 * d * (kLog2Pi + std::log(v.s2));
  a.out = v.out;
  const auto fn = HWY_DYNAMIC_DISPATCH(simd::RowsF32);
  simd::for_rows<float>(n_out, n_in, static_cast<std::size_t>(n_in) + simd::kMaxLanes,
                        [&](int j0, int j1, float* buf) { fn(a, j0, j1, buf); });
}

KernelView view_of(const Eigen::MatrixXd& means, const Eigen::VectorXd& log_w, const Eigen::MatrixXd& next, double s2,
                   Eigen::VectorXd& out, const char* where) {
  require(means.cols() == next.cols() && means.rows() == log_w.size(), where, "size mismatch");
  out.resize(next.rows());
  return {means.data(), means.rows(), log_w.data(), static_cast<int>(means.rows()), static_cast<int>(means.cols()),
          next.data(), next.rows(), static_cast<int>(next.rows()), s2, out.data()};
}
}  // namespace

void isotropic_kernel_log_sums(const KernelView& v, KernelPrecision precision) {
  require(v.d >= 1 && v.d <= kMaxDim, "isotropic_kernel_log_sums", "dimension out of range");
  if (v.n_out <= 0) return;
  if (precision == KernelPrecision::kFloat)
    kernel_f32(v);
  else
    kernel_f64(v);
}

void isotropic_kernel_log_sums(const Eigen::MatrixXd& means, const Eigen::VectorXd& log_w, const Eigen::MatrixXd& next,
                               double s2, Eigen::VectorXd& out) {
  isotropic_kernel_log_sums(view_of(means, log_w, next, s2, out, "isotropic_kernel_log_sums"), KernelPrecision::kDouble);
}

void isotropic_kernel_log_sums_f32(const Eigen::MatrixXd& means, const Eigen::VectorXd& log_w,
                                   const Eigen::MatrixXd& next, double s2, Eigen::VectorXd& out) {
  isotropic_kernel_log_sums(view_of(means, log_w, next, s2, out, "isotropic_kernel_log_sums_f32"),
                            KernelPrecision::kFloat);
}

void gaussian_kernel_probe(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, double s2, Eigen::VectorXd& out) {
  require(x.cols() == 2 && y.cols() == 2, "gaussian_kernel_probe", "the probe is 2-D");
  const int n_out = static_cast<int>(x.rows()), n_in = static_cast<int>(y.rows());
  out.resize(n_out);
  const double h = -0.5 / s2;
  const auto fn = HWY_DYNAMIC_DISPATCH(simd::ProbeRowsF64);
  simd::for_rows<double>(n_out, n_in, 0, [&](int j0, int j1, double*) {
    fn(x.col(0).data(), x.col(1).data(), j0, j1, y.col(0).data(), y.col(1).data(), n_in, h, out.data());
  });
}

const char* kernel_simd_target() { return HWY_DYNAMIC_DISPATCH(simd::TargetNameHere)(); }

}  // namespace ploss::detail
#endif  // HWY_ONCE
