// The O(N^2) isotropic Gaussian kernel log-sums of the particle entropy, vectorised with Highway
// (docs/METHOD.md, "The reward"; docs/PERFORMANCE.md, "The entropy kernel"). The file is compiled
// once per x86 target (SSSE3, SSE4, AVX2, AVX-512, ...) through foreach_target.h, with no -march,
// and the best target the CPU supports is chosen at run time by HWY_DYNAMIC_DISPATCH.
//
// Layout: L posterior particles j at a time, one per SIMD lane (L = 8 doubles with AVX-512), and
// the N prior terms i visited in index order, each broadcast to all lanes. Each lane's sum runs
// over i = 0, 1, ..., N-1 in order: no horizontal reduction, and no padding in i.
//
// Algorithm per lane j: one pass with a known bound, exact in the sense of the maths (every one
// of the N terms enters; nothing is cut off):
//   M' = max_i ln w_i, which bounds v_ij = ln w_i - |x'_j - mu_i|^2 / (2 s2) from above for every
//        j (computed once per call, O(N));
//   S' = sum_i exp(v_ij - M')   (Highway's Exp, 1 ulp; every exponent is <= 0, so S' <= N);
//   out_j = c0 + M' + ln S'     (Highway's Log, 4 ulp; c0 = ln of the Gaussian's normaliser).
// log-sum-exp is exact for any shift; the shift only has to keep the dominant terms from
// underflowing. That fails only when x'_j is far from every mean (v_ij - M' < -708 for all i:
// a distance above 11.9 for s2 = 0.1): when S' < 2^-600 the lane is recomputed with two passes,
// its exact maximum first: with u_ij = v_ij - M' and M_j = max_i u_ij, S = sum_i exp(u_ij - M_j)
// >= 1 and out_j = c0 + M' + (M_j + ln S). The choice of pass per lane depends only on
// the lane's own values. The one pass costs what the plain kernel probe costs (a load-free
// exponential per term); the two-pass form, the first version, stored every v and read it back.
// ln w_i = -inf (a zero weight) gives exp(-inf) = 0: Highway's Exp returns 0 below -1000.
//
// Reproducibility: out_j depends only on x'_j, the means, the weights and on whether the target
// has FMA (AVX2 and AVX-512 give the same bits; SSE4/SSSE3, without FMA, differ in the last
// bits), never on the thread count, the schedule, the lane count or which lanes share a block;
// the caller sums the out_j in index order.
//
// No allocation in the hot loop: the per-thread buffers are thread_local and only grow.
//
// The same kernel with the replicates of a simplification in the lanes instead of the posterior
// particles: kernel_replicates_simd.cpp. What both use: the exponential and the tiny-sum threshold
// (kernel_exp-inl.h, per target), the call inputs and the scratch (kernel_simd.hpp).

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "reward/kernel_simd.cpp"  // found through this file's include path (src/)
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <omp.h>

#include "ploss/core/error.hpp"
#include "ploss/reward/particle_entropy.hpp"
#include "reward/kernel_exp-inl.h"
#include "reward/kernel_hooks.hpp"
#include "reward/kernel_simd.hpp"

HWY_BEFORE_NAMESPACE();
namespace ploss::detail::simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Rows j in [j0, j1), L posterior particles at a time (one per lane); buf holds
// (n_in rounded up to L) * (L + 1) values. Inside a block the terms i = 0, 1, ..., n_in - 1 are
// visited in order and broadcast, so each lane's sum runs in index order: no horizontal
// reduction, and a lane's result depends only on its own inputs (not on its block-mates, the
// lane count or the thread split), given the target's FMA or not.
template <int kD, class T>
HWY_INLINE void rows_impl(const Args<T>& a, int j0, int j1, T* HWY_RESTRICT buf) {
  const hn::ScalableTag<T> d;
  const int L = static_cast<int>(hn::Lanes(d));
  const int n = a.n_in;
  const int dim = kD > 0 ? kD : a.d;
  constexpr int kMaxL = static_cast<int>(HWY_MAX_BYTES / sizeof(T));
  constexpr T kNegInf = -std::numeric_limits<T>::infinity();
  HWY_ALIGN T xb[kMaxDim * kMaxL];  // the block's coordinates, padded with its last particle
  const T* HWY_RESTRICT means = a.means;
  // The bound: M' = max_i ln w_i >= max_i v_ij for every j (h |x - mu|^2 <= 0). Shifted weights
  // lws_i = ln w_i - M' <= 0, so every exponent is <= 0 and S' <= N.
  T mw = kNegInf;
  for (int i = 0; i < n; ++i) mw = a.log_w[i] > mw ? a.log_w[i] : mw;
  T* HWY_RESTRICT lws = buf;
  for (int i = 0; i < n; ++i) lws[i] = a.log_w[i] - mw;
  T* HWY_RESTRICT vb = buf + (n + L - 1) / L * L;  // v of the exact two-pass fallback
  const double base = a.c0 + static_cast<double>(mw);
  const auto vh = hn::Set(d, a.h);
  const auto tiny = hn::Set(d, kTinySum<T>);
  for (int jb = j0; jb < j1; jb += L) {
    const int cnt = j1 - jb < L ? j1 - jb : L;
    for (int k = 0; k < dim; ++k)
      for (int l = 0; l < L; ++l) xb[k * L + l] = a.next[k * a.ld_next + jb + (l < cnt ? l : cnt - 1)];
    // One pass: S' = sum_i exp(lws_i + h |x_j - mu_i|^2), in index order.
    auto s = hn::Zero(d);
    for (int i = 0; i < n; ++i) {
      auto acc = hn::Zero(d);
      for (int k = 0; k < dim; ++k) {
        const auto r = hn::Sub(hn::Load(d, xb + k * L), hn::Set(d, means[k * a.ld_means + i]));
        acc = hn::MulAdd(r, r, acc);
      }
      s = hn::Add(s, ExpNonPositive(d, hn::MulAdd(vh, acc, hn::Set(d, lws[i]))));
    }
    // Lanes whose S' is tiny (x'_j far from every mean): two passes with the exact maximum.
    const auto low = hn::Lt(s, tiny);
    const bool fallback = !hn::AllFalse(d, low);
    auto vmax = hn::Zero(d);
    auto s2 = hn::Set(d, T(1));
    if (HWY_UNLIKELY(fallback)) {
      vmax = hn::Set(d, kNegInf);
      for (int i = 0; i < n; ++i) {
        auto acc = hn::Zero(d);
        for (int k = 0; k < dim; ++k) {
          const auto r = hn::Sub(hn::Load(d, xb + k * L), hn::Set(d, means[k * a.ld_means + i]));
          acc = hn::MulAdd(r, r, acc);
        }
        const auto v = hn::MulAdd(vh, acc, hn::Set(d, lws[i]));
        hn::Store(v, d, vb + static_cast<std::ptrdiff_t>(i) * L);
        vmax = hn::Max(vmax, v);
      }
      s2 = hn::Zero(d);
      for (int i = 0; i < n; ++i)
        s2 = hn::Add(s2, ExpNonPositive(d, hn::Sub(hn::Load(d, vb + static_cast<std::ptrdiff_t>(i) * L), vmax)));
    }
    // out_j = c0 + M' + ln S' (one pass) or c0 + M' + (M_j + ln S_j) (fallback lanes); S >= 1.
    if constexpr (sizeof(T) == sizeof(double)) {
      auto o = hn::Add(hn::Set(d, base), hn::Log(d, s));
      if (HWY_UNLIKELY(fallback)) o = hn::IfThenElse(low, hn::Add(hn::Set(d, base), hn::Add(vmax, hn::Log(d, s2))), o);
      HWY_ALIGN double ob[kMaxL];
      hn::Store(o, d, ob);
      for (int l = 0; l < cnt; ++l) a.out[jb + l] = ob[l];
    } else {
      HWY_ALIGN T sb[kMaxL], mb[kMaxL], s2b[kMaxL];
      hn::Store(s, d, sb);
      hn::Store(vmax, d, mb);
      hn::Store(s2, d, s2b);
      for (int l = 0; l < cnt; ++l)
        a.out[jb + l] = sb[l] < kTinySum<T>
                            ? base + (static_cast<double>(mb[l]) + std::log(static_cast<double>(s2b[l])))
                            : base + std::log(static_cast<double>(sb[l]));
    }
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

// The probe: out_j = sum_i exp(h |x_j - y_i|^2) for 2-D points, rows [j0, j1), laid out like
// the kernel (j in lanes, i broadcast, index order), with one pass: no buffer, no max, no log.
void ProbeRowsF64(const double* x0, const double* x1, int j0, int j1, const double* y0, const double* y1, int n_y,
                  double h, double* out) {
  const hn::ScalableTag<double> d;
  const int L = static_cast<int>(hn::Lanes(d));
  constexpr int kMaxL = static_cast<int>(HWY_MAX_BYTES / sizeof(double));
  HWY_ALIGN double xb[2 * kMaxL];
  HWY_ALIGN double ob[kMaxL];
  const auto vh = hn::Set(d, h);
  for (int jb = j0; jb < j1; jb += L) {
    const int cnt = j1 - jb < L ? j1 - jb : L;
    for (int l = 0; l < L; ++l) {
      xb[l] = x0[jb + (l < cnt ? l : cnt - 1)];
      xb[L + l] = x1[jb + (l < cnt ? l : cnt - 1)];
    }
    const auto a0 = hn::Load(d, xb), a1 = hn::Load(d, xb + L);
    auto s = hn::Zero(d);
    for (int i = 0; i < n_y; ++i) {
      const auto r0 = hn::Sub(a0, hn::Set(d, y0[i])), r1 = hn::Sub(a1, hn::Set(d, y1[i]));
      s = hn::Add(s, ExpNonPositive(d, hn::Mul(vh, hn::MulAdd(r0, r0, hn::Mul(r1, r1)))));
    }
    hn::Store(s, d, ob);
    for (int l = 0; l < cnt; ++l) out[jb + l] = ob[l];
  }
}

// out[i] = ExpNonPositive(in[i]); in may be out. The n % L last elements go through one masked
// vector (its other lanes 0; lane-wise arithmetic: the same bits as one element per vector,
// which cost a whole vector each, 7 of 29 at n = 175 in double on AVX-512).
template <typename T>
void ExpArray(const T* in, T* out, int n) {
  const hn::ScalableTag<T> d;
  const int L = static_cast<int>(hn::Lanes(d));
  int i = 0;
  for (; i + L <= n; i += L) hn::StoreU(ExpNonPositive(d, hn::LoadU(d, in + i)), d, out + i);
  if (i < n) {
    const auto m = hn::FirstN(d, static_cast<std::size_t>(n - i));
    hn::BlendedStore(ExpNonPositive(d, hn::MaskedLoad(m, d, in + i)), m, d, out + i);
  }
}
void ExpArrayF64(const double* in, double* out, int n) { ExpArray(in, out, n); }
// ExpArray's values, and their sum (((0 + out[0]) + out[1]) + ...) in index order. The serial
// chain of additions runs one vector behind the exponentials (the lanes of vector k are added
// while vector k + 1 is computed, from memory its store has reached), so that the two overlap
// instead of the chain running after the whole array (the filter's weigh: ln Z = m + ln sum).
double ExpSumF64(const double* in, double* out, int n) {
  const hn::ScalableTag<double> d;
  const int L = static_cast<int>(hn::Lanes(d));
  double sum = 0.0;
  int i = 0;
  for (; i + L <= n; i += L) {
    hn::StoreU(ExpNonPositive(d, hn::LoadU(d, in + i)), d, out + i);
    for (int k = i - L; k < i; k += 1)
      if (k >= 0) sum += out[k];
  }
  if (i < n) {
    const auto m = hn::FirstN(d, static_cast<std::size_t>(n - i));
    hn::BlendedStore(ExpNonPositive(d, hn::MaskedLoad(m, d, in + i)), m, d, out + i);
  }
  for (int k = i - L < 0 ? 0 : i - L; k < n; ++k) sum += out[k];
  return sum;
}
void ExpArrayF32(const float* in, float* out, int n) { ExpArray(in, out, n); }

const char* TargetNameHere() { return hwy::TargetName(HWY_TARGET); }
int LanesF64() { return static_cast<int>(hn::Lanes(hn::ScalableTag<double>())); }
int LanesF32() { return static_cast<int>(hn::Lanes(hn::ScalableTag<float>())); }

}  // namespace ploss::detail::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace ploss::detail {
namespace simd {
HWY_EXPORT(RowsF64);
HWY_EXPORT(RowsF32);
HWY_EXPORT(ProbeRowsF64);
HWY_EXPORT(ExpArrayF64);
HWY_EXPORT(ExpSumF64);
HWY_EXPORT(ExpArrayF32);
HWY_EXPORT(TargetNameHere);
HWY_EXPORT(LanesF64);
HWY_EXPORT(LanesF32);

// The dispatched entry points. HWY_DYNAMIC_DISPATCH is used unqualified, inside this namespace,
// so that it also works when only the static target is compiled (HWY_COMPILE_ONLY_STATIC, which
// the PLOSS_NATIVE build sets: with -march=native Highway 1.0.3 cannot add dynamic targets).
auto rows_f64() { return HWY_DYNAMIC_DISPATCH(RowsF64); }
auto rows_f32() { return HWY_DYNAMIC_DISPATCH(RowsF32); }
auto probe_rows_f64() { return HWY_DYNAMIC_DISPATCH(ProbeRowsF64); }
int lanes_f64() { return HWY_DYNAMIC_DISPATCH(LanesF64)(); }
int lanes_f32() { return HWY_DYNAMIC_DISPATCH(LanesF32)(); }
void exp_array(const double* in, double* out, int n) { HWY_DYNAMIC_DISPATCH(ExpArrayF64)(in, out, n); }
double exp_sum(const double* in, double* out, int n) { return HWY_DYNAMIC_DISPATCH(ExpSumF64)(in, out, n); }
void exp_array(const float* in, float* out, int n) { HWY_DYNAMIC_DISPATCH(ExpArrayF32)(in, out, n); }
const char* target_name() { return HWY_DYNAMIC_DISPATCH(TargetNameHere)(); }

// Below this many kernel terms a call runs on the calling thread: a fork/join costs more than
// the work (the simplified path's n <= 175 filters), and results do not depend on it anyway.
constexpr double kParallelTerms = 1 << 16;

// Runs rows(j0, j1, buf) over [0, n_out), in parallel when the call is big enough and not already
// inside a parallel region (even a team of one: its caller chose the thread count); each thread
// has its own buffer of buf_len values. The split points are multiples of the lane count (fewer
// padded lanes); results do not depend on them.
template <class T, class F>
void for_rows(int n_out, int n_in, int lanes, std::size_t buf_len, F&& rows) {
  const bool parallel = static_cast<double>(n_out) * n_in >= kParallelTerms && omp_get_level() == 0 &&
                        omp_get_max_threads() > 1;
  if (!parallel) {
    rows(0, n_out, scratch<T>(0).get(buf_len));
    return;
  }
  const long long blocks = (n_out + lanes - 1) / lanes;
#pragma omp parallel
  {
    T* buf = scratch<T>(0).get(buf_len);
    const int nt = omp_get_num_threads(), t = omp_get_thread_num();
    const long long b0 = blocks * t / nt, b1 = blocks * (t + 1) / nt;
    const int j0 = static_cast<int>(std::min<long long>(b0 * lanes, n_out));
    const int j1 = static_cast<int>(std::min<long long>(b1 * lanes, n_out));
    if (j1 > j0) rows(j0, j1, buf);
  }
}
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
  const auto fn = simd::rows_f64();
  const int lanes = simd::lanes_f64();
  simd::for_rows<double>(v.n_out, v.n_in, lanes, (static_cast<std::size_t>(v.n_in) + lanes) * (lanes + 1),
                         [&](int j0, int j1, double* buf) { fn(a, j0, j1, buf); });
}

void kernel_f32(const KernelView& v) {
  const int n_in = v.n_in, n_out = v.n_out, d = v.d;
  // Single-precision copies, centred on the mean of the means (in double) so that the float
  // coordinates are of the size of the belief's spread, not of its position.
  float* fm = simd::scratch<float>(1).get(static_cast<std::size_t>(n_in) * (d + 1));
  float* fx = simd::scratch<float>(2).get(static_cast<std::size_t>(n_out) * d);
  for (int k = 0; k < d; ++k) {
    const double* mk_in = v.means + k * v.ld_means;
    const double* xk_in = v.next + k * v.ld_next;
    double c = 0;
    for (int i = 0; i < n_in; ++i) c += mk_in[i];
    c /= n_in;
    float* mk = fm + static_cast<std::size_t>(k) * n_in;
    float* xk = fx + static_cast<std::size_t>(k) * n_out;
    for (int i = 0; i < n_in; ++i) mk[i] = static_cast<float>(mk_in[i] - c);
    for (int j = 0; j < n_out; ++j) xk[j] = static_cast<float>(xk_in[j] - c);
  }
  float* lw = fm + static_cast<std::size_t>(d) * n_in;
  for (int i = 0; i < n_in; ++i) lw[i] = static_cast<float>(v.log_w[i]);  // -inf stays -inf
  simd::Args<float> a;
  a.means = fm;
  a.ld_means = n_in;
  a.log_w = lw;
  a.n_in = n_in;
  a.d = d;
  a.next = fx;
  a.ld_next = n_out;
  a.h = static_cast<float>(-0.5 / v.s2);
  a.c0 = -0.5 * d * (kLog2Pi + std::log(v.s2));
  a.out = v.out;
  const auto fn = simd::rows_f32();
  const int lanes = simd::lanes_f32();
  simd::for_rows<float>(n_out, n_in, lanes, (static_cast<std::size_t>(n_in) + lanes) * (lanes + 1),
                        [&](int j0, int j1, float* buf) { fn(a, j0, j1, buf); });
}

KernelView view_of(const Eigen::MatrixXd& means, const Eigen::VectorXd& log_w, const Eigen::MatrixXd& next, double s2,
                   Eigen::VectorXd& out, const char* where) {
  if (means.cols() != next.cols() || means.rows() != log_w.size()) throw Error(std::string(where) + ": size mismatch");
  out.resize(next.rows());
  return {means.data(), means.rows(), log_w.data(), static_cast<int>(means.rows()), static_cast<int>(means.cols()),
          next.data(), next.rows(), static_cast<int>(next.rows()), s2, out.data()};
}
}  // namespace

void isotropic_kernel_log_sums(const KernelView& v, KernelPrecision precision) {
  if (v.d < 1 || v.d > kMaxDim) throw Error("isotropic_kernel_log_sums: dimension out of range");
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
  if (x.cols() != 2 || y.cols() != 2) throw Error("gaussian_kernel_probe: the probe is 2-D");
  const int n_out = static_cast<int>(x.rows()), n_in = static_cast<int>(y.rows());
  out.resize(n_out);
  const double h = -0.5 / s2;
  const auto fn = simd::probe_rows_f64();
  const int lanes = simd::lanes_f64();
  simd::for_rows<double>(n_out, n_in, lanes, 0, [&](int j0, int j1, double*) {
    fn(x.col(0).data(), x.col(1).data(), j0, j1, y.col(0).data(), y.col(1).data(), n_in, h, out.data());
  });
}

void exp_nonpositive(const double* in, double* out, int n) { simd::exp_array(in, out, n); }
double exp_nonpositive_sum(const double* in, double* out, int n) { return simd::exp_sum(in, out, n); }
void exp_nonpositive(const float* in, float* out, int n) { simd::exp_array(in, out, n); }

const char* kernel_simd_target() { return simd::target_name(); }

}  // namespace ploss::detail
#endif  // HWY_ONCE
