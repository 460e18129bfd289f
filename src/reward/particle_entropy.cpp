#include "ploss/reward/particle_entropy.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include "ploss/core/error.hpp"
#include "reward/kernel_hooks.hpp"

namespace ploss::detail {

// The SIMD kernels (isotropic_kernel_log_sums, its _f32 variant, the probe) are in kernel_simd.cpp,
// the replicate-lane kernel (isotropic_kernel_log_sums_replicates) in kernel_replicates_simd.cpp.

// The scalar kernel the SIMD one replaced (std::exp per term), kept as a reference for the tests
// and the benchmarks (docs/PERFORMANCE.md).
void isotropic_kernel_log_sums_reference(const Eigen::MatrixXd& means, const Eigen::VectorXd& log_w,
                                         const Eigen::MatrixXd& next, double s2, Eigen::VectorXd& out) {
  require(means.cols() == next.cols() && means.rows() == log_w.size(), "isotropic_kernel_log_sums_reference",
          "size mismatch");
  const int n_in = static_cast<int>(means.rows());
  const int n_out = static_cast<int>(next.rows());
  const int d = static_cast<int>(means.cols());
  out.resize(n_out);
  const double c0 = -0.5 * d * (kLog2Pi + std::log(s2));  // ln of the Gaussian's normaliser
  const double h = -0.5 / s2;
  const double* lw = log_w.data();
#pragma omp parallel
  {
    std::vector<double> buf(static_cast<std::size_t>(n_in));  // one per thread, reused for every j
#pragma omp for schedule(static)
    for (int j = 0; j < n_out; ++j) {
      // v_i = ln w_i - |x'_j - m_i|^2 / (2 s2); ln sum exp v = m + ln sum exp(v - m).
      for (int i = 0; i < n_in; ++i) buf[static_cast<std::size_t>(i)] = 0.0;
      for (int k = 0; k < d; ++k) {
        const double xk = next(j, k);
        const double* mk = means.col(k).data();
        for (int i = 0; i < n_in; ++i) {
          const double r = xk - mk[i];
          buf[static_cast<std::size_t>(i)] += r * r;
        }
      }
      double m = -std::numeric_limits<double>::infinity();
      for (int i = 0; i < n_in; ++i) {
        const double v = lw[i] + h * buf[static_cast<std::size_t>(i)];
        buf[static_cast<std::size_t>(i)] = v;
        m = v > m ? v : m;
      }
      double s = 0.0;
      for (int i = 0; i < n_in; ++i) s += std::exp(buf[static_cast<std::size_t>(i)] - m);
      out[j] = c0 + m + std::log(s);
    }
  }
}

double weighted_neg_sum(const double* w, const double* v, int n) {
  double s = 0.0;
  for (int j = 0; j < n; ++j)
    if (w[j] > 0.0) s -= w[j] * v[j];
  return s;
}

void weighted_neg_sums(std::span<const double* const> w, std::span<const double* const> v, int n, double* out) {
  // Eight sums at a time, each in weighted_neg_sum's order: eight independent chains of
  // subtractions instead of one after the other (each waits on its last subtraction). Skipping
  // a term and subtracting +0.0 give the same bits (s - (+0.0) = s for every s, -0.0 included),
  // so the select needs no branch.
  constexpr std::size_t B = 8;
  const std::size_t m = w.size();
  std::size_t r0 = 0;
  for (; r0 + B <= m; r0 += B) {
    double s[B] = {};
    for (int j = 0; j < n; ++j)
      for (std::size_t q = 0; q < B; ++q) {
        const double wj = w[r0 + q][j];
        s[q] -= wj > 0.0 ? wj * v[r0 + q][j] : 0.0;
      }
    for (std::size_t q = 0; q < B; ++q) out[r0 + q] = s[q];
  }
  for (; r0 < m; ++r0) out[r0] = weighted_neg_sum(w[r0], v[r0], n);
}

double weighted_neg_sum(const Eigen::VectorXd& w, const Eigen::VectorXd& v) {
  require(w.size() == v.size(), "weighted_neg_sum", "size mismatch");
  return weighted_neg_sum(w.data(), v.data(), static_cast<int>(w.size()));
}

EntropyWorkspace& entropy_workspace() {
  thread_local EntropyWorkspace ws;
  return ws;
}

}  // namespace ploss::detail
