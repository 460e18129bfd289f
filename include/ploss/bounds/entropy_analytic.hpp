#pragma once
// Analytical bounds on the Boers particle entropy H (reward/particle_entropy.hpp) from a particle
// subset (docs/METHOD.md, "Bounds on the return"; Sztyglic & Indelman). They hold with probability
// one, not just with high probability: H_low <= H <= H_up for every subset.
//
// With the propagated set (x_i, w_i), the propagated particles x'_j with posterior weights w'_j,
// Z_j = O(z | x'_j), T_ji = T(x'_j | x_i, a), S_j = sum_i w_i T_ji, and a subset A of n indices
// (the same indices select prior particles i and posterior particles j), S^A_j = sum_{i in A}
// w_i T_ji, W_A = sum_{i in A} w_i, Mx = sup T, Mz = sup O:
//   H     = - sum_j w'_j ln Z_j - sum_j w'_j ln S_j + ln sum_i w_i Z_i
//   H_low = ln sum_{i in A} w_i Z_i - sum_{j not in A} w'_j ln(Mx Z_j) - sum_{j in A} w'_j ln(Z_j S_j)
//   H_up  = ln(sum_{i in A} w_i Z_i + Mz (1 - W_A)) - sum_j w'_j ln(Z_j S^A_j)
// Why they are bounds (w, w' >= 0, so each inequality is termwise):
//   - S_j <= Mx sum_i w_i = Mx, so -ln S_j >= -ln Mx: replacing ln S_j by ln Mx for j not in A lowers H.
//   - sum_{i in A} w_i Z_i <= sum_i w_i Z_i: the subset evidence lowers H's evidence term.
//   - S^A_j <= S_j (fewer non-negative terms), so -ln S^A_j >= -ln S_j: raises H's kernel term.
//   - sum_{i not in A} w_i Z_i <= Mz sum_{i not in A} w_i = Mz (1 - W_A): raises H's evidence term.
// With A = all N indices both equal H. Each costs O(nN) kernel evaluations: S_j for the n
// posterior particles of A against all N prior particles, and S^A_j for all N posterior particles
// against the n prior particles of A.
//
// Numerics: everything is in the log domain (log-sum-exp); 1 - W_A is computed as the sum of the
// weights outside A, which is >= 0 by construction and exactly 0 when A is everything. Posterior
// terms with w'_j == 0 contribute 0 (as in particle_entropy). A kernel sum that is exactly zero
// (S^A_j = 0 for some j with w'_j > 0, e.g. zero prior weights on all of A) makes H_up = +inf, a
// valid if useless bound; a 0 * inf that would make a bound NaN is replaced by the trivial bound
// (-inf for the lower, +inf for the upper).
//
// Threads: the isotropic fast path evaluates rows in parallel (detail::isotropic_kernel_log_sums);
// every sum is then taken in index order, so the result is the same bits for any thread count.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "ploss/core/log_sum_exp.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/models/concepts.hpp"
#include "ploss/reward/particle_entropy.hpp"

namespace ploss {

struct EntropyBounds {
  double lower;  // H_low
  double upper;  // H_up
};

struct EntropyBoundParams {
  double log_max_transition;   // ln Mx = ln sup T(x' | x, a)
  double log_max_observation;  // ln Mz = ln sup O(z | x)
};

namespace detail {
// Throws Error unless the step is consistent (N >= 1 prior and posterior particles, N
// log-likelihoods, equal dimensions), `state_dim` matches it, and `subset` holds distinct
// indices in [0, N) with size >= 1 (the message names the bad index).
void check_entropy_bound_inputs(const FilterStep& step, std::span<const int> subset, int state_dim);

// Combines the kernel log-sums into the bounds. full_log_sums[k] = ln S_{subset[k]} (all N prior
// particles), k < n; subset_log_sums[j] = ln S^A_j, j < N. Throws Error if a parameter is not
// finite or is below a value it claims to bound (a log-likelihood above ln Mz, a ln S_j above
// ln Mx, beyond rounding).
EntropyBounds combine_entropy_bounds(const FilterStep& step, std::span<const int> subset,
                                     const Eigen::VectorXd& full_log_sums, const Eigen::VectorXd& subset_log_sums,
                                     const EntropyBoundParams& p);

// The two sets of kernel log-sums the bounds need (see combine_entropy_bounds). Inputs unchecked.
template <TransitionModel T>
void entropy_bound_kernel_log_sums(const FilterStep& step, std::span<const int> subset, const T& motion,
                                   Eigen::VectorXd& full_log_sums, Eigen::VectorXd& subset_log_sums) {
  const ParticleBelief& prior = step.prior;
  const ParticleBelief& post = step.posterior;
  const int N = prior.size();
  const int n = static_cast<int>(subset.size());
  const int d = prior.dim();
  const Eigen::VectorXd log_w = prior.log_weights();
  Eigen::VectorXd log_w_sub(n);
  for (int k = 0; k < n; ++k) log_w_sub[k] = log_w[subset[static_cast<std::size_t>(k)]];
  if constexpr (IsotropicGaussianTransition<T>) {
    if (const auto s2 = motion.isotropic_variance()) {
      Eigen::MatrixXd means(N, d);
      if constexpr (HasBatchedMean<T>) {
        motion.mean_n(prior.particles(), step.action, means);  // one call, mean's bits
      } else {
        for (int i = 0; i < N; ++i) means.row(i) = motion.mean(prior.particle(i), step.action).transpose();
      }
      Eigen::MatrixXd means_sub(n, d), next_sub(n, d);
      for (int k = 0; k < n; ++k) {
        const int idx = subset[static_cast<std::size_t>(k)];
        means_sub.row(k) = means.row(idx);
        next_sub.row(k) = post.particles().row(idx);
      }
      isotropic_kernel_log_sums(means, log_w, next_sub, *s2, full_log_sums);        // S_j, j in A
      isotropic_kernel_log_sums(means_sub, log_w_sub, post.particles(), *s2, subset_log_sums);  // S^A_j
      return;
    }
  }
  if constexpr (HasPairLogPdf<T>) {
    Eigen::MatrixXd next_sub(n, d), prior_sub(n, d), L;
    for (int k = 0; k < n; ++k) {
      const int idx = subset[static_cast<std::size_t>(k)];
      next_sub.row(k) = post.particles().row(idx);
      prior_sub.row(k) = prior.particles().row(idx);
    }
    if (motion.log_pdf_nm(next_sub, prior.particles(), step.action, L)) {  // the loops below, two calls
      std::vector<double> row(static_cast<std::size_t>(N));
      full_log_sums.resize(n);
      for (int k = 0; k < n; ++k) {
        for (int i = 0; i < N; ++i) row[static_cast<std::size_t>(i)] = log_w[i] + L(k, i);
        full_log_sums[k] = log_sum_exp(std::span<const double>(row.data(), row.size()));
      }
      motion.log_pdf_nm(post.particles(), prior_sub, step.action, L);
      subset_log_sums.resize(N);
      for (int j = 0; j < N; ++j) {
        for (int k = 0; k < n; ++k) row[static_cast<std::size_t>(k)] = log_w_sub[k] + L(j, k);
        subset_log_sums[j] = log_sum_exp(std::span<const double>(row.data(), static_cast<std::size_t>(n)));
      }
      return;
    }
  }
  std::vector<Vector> xs(static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) xs[static_cast<std::size_t>(i)] = prior.particle(i);
  std::vector<double> buf(static_cast<std::size_t>(N));
  full_log_sums.resize(n);
  for (int k = 0; k < n; ++k) {
    const Vector xj = post.particle(subset[static_cast<std::size_t>(k)]);
    for (int i = 0; i < N; ++i)
      buf[static_cast<std::size_t>(i)] = log_w[i] + motion.log_pdf(xj, xs[static_cast<std::size_t>(i)], step.action);
    full_log_sums[k] = log_sum_exp(std::span<const double>(buf.data(), static_cast<std::size_t>(N)));
  }
  subset_log_sums.resize(N);
  for (int j = 0; j < N; ++j) {
    const Vector xj = post.particle(j);
    for (int k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(subset[static_cast<std::size_t>(k)]);
      buf[static_cast<std::size_t>(k)] = log_w_sub[k] + motion.log_pdf(xj, xs[i], step.action);
    }
    subset_log_sums[j] = log_sum_exp(std::span<const double>(buf.data(), static_cast<std::size_t>(n)));
  }
}

// The kernel-only bounds (entropy_kernel_bounds below) from the same two sets of log-sums.
// Throws Error if ln Mx is not finite or below some ln S_j beyond rounding.
EntropyBounds combine_entropy_kernel_bounds(const FilterStep& step, std::span<const int> subset,
                                            const Eigen::VectorXd& full_log_sums,
                                            const Eigen::VectorXd& subset_log_sums, double log_max_transition);
// H_low = obs + evidence - sum_j w'_j ln_s_up[j] and H_up = the same with ln_s_low: the entropy's
// exact O(N) terms with bounds ln_s_low[j] <= ln S_j <= ln_s_up[j] on its kernel term (a NaN end,
// from inf - inf, becomes the trivial bound). Inputs unchecked (N values each).
EntropyBounds entropy_from_log_sum_bounds(const FilterStep& step, const Eigen::VectorXd& ln_s_low,
                                          const Eigen::VectorXd& ln_s_up);
}  // namespace detail

// H_low <= H <= H_up from the particle subset `subset` (distinct indices in [0, N), size >= 1;
// throws Error otherwise, naming the bad index). p gives ln Mx and ln Mz. O(nN).
template <TransitionModel T>
EntropyBounds entropy_bounds(const FilterStep& step, std::span<const int> subset, const T& motion,
                             const EntropyBoundParams& p) {
  detail::check_entropy_bound_inputs(step, subset, motion.state_dim());
  Eigen::VectorXd full, sub;
  detail::entropy_bound_kernel_log_sums(step, subset, motion, full, sub);
  return detail::combine_entropy_bounds(step, subset, full, sub, p);
}

// The same, with ln Mx = motion.max_log_pdf() and ln Mz = obs.max_log_pdf().
template <TransitionModel T, class O>
  requires HasMaxLogPdf<T> && HasMaxLogPdf<O>
EntropyBounds entropy_bounds(const FilterStep& step, std::span<const int> subset, const T& motion, const O& obs) {
  return entropy_bounds(step, subset, motion,
                        EntropyBoundParams{static_cast<double>(motion.max_log_pdf()),
                                           static_cast<double>(obs.max_log_pdf())});
}

// Tighter bounds for a step that holds every log-likelihood (a filter step always does): the
// observation term and the evidence ln sum_i w_i Z_i are O(N) and are kept exact, so only the
// kernel term is bounded, termwise:
//   j in A:      ln S_j exactly (all N prior particles);
//   j not in A:  ln S^A_j <= ln S_j = ln(S^A_j + sum_{i not in A} w_i T_ji) <= ln(S^A_j + Mx (1 - W_A)).
//   H_low = obs + evidence - sum_{j in A} w'_j ln S_j - sum_{j not in A} w'_j ln(S^A_j + Mx (1 - W_A))
//   H_up  = obs + evidence - sum_{j in A} w'_j ln S_j - sum_{j not in A} w'_j ln S^A_j
// Both need only Mx (no Mz: the sensor's sharpness never enters), and at A = everything both are
// H (up to the summation order). The same O(nN) kernel evaluations as entropy_bounds.
template <TransitionModel T>
EntropyBounds entropy_kernel_bounds(const FilterStep& step, std::span<const int> subset, const T& motion,
                                    double log_max_transition) {
  detail::check_entropy_bound_inputs(step, subset, motion.state_dim());
  Eigen::VectorXd full, sub;
  detail::entropy_bound_kernel_log_sums(step, subset, motion, full, sub);
  return detail::combine_entropy_kernel_bounds(step, subset, full, sub, log_max_transition);
}

}  // namespace ploss
