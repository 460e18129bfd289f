#pragma once
// The Boers / Skoglar particle estimator of the posterior's differential entropy
// (eq: differential_entropy, DESIGN 2.3). With the propagated set (x_i, w_i), propagated particles
// x'_j and posterior weights w'_j:
//   H = - sum_j w'_j ln O(z | x'_j)                      (observation term)
//       - sum_j w'_j ln sum_i w_i T(x'_j | x_i, a)       (kernel term: O(N^2), log-sum-exp)
//       + ln sum_i w_i O(z | x'_i)                       (evidence term)
// No term of the double sum is skipped. Terms of the outer sums whose posterior weight is exactly
// 0 contribute 0 (the limit w ln w -> 0 and w * finite = 0), which also keeps -inf * 0 out.
//
// Threads: the kernel term is evaluated per j in parallel (OpenMP) into an array and then summed
// in index order, so the result is the same bits for any thread count.
#include <Eigen/Core>
#include <vector>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/core/log_sum_exp.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/models/concepts.hpp"

namespace ploss {

struct EntropyTerms {
  double observation = 0.0;  // - sum_j w'_j ln O(z | x'_j)
  double kernel = 0.0;       // - sum_j w'_j ln sum_i w_i T(x'_j | x_i, a)
  double evidence = 0.0;     // ln sum_i w_i O(z | x'_i)
  double value() const { return observation + kernel + evidence; }  // H
};

namespace detail {
// out_j = ln sum_i exp(logw_i) N(x'_j; mean_i, s2 I). `means` and `next` are N x d SoA matrices.
void isotropic_kernel_log_sums(const Eigen::MatrixXd& means, const Eigen::VectorXd& log_w, const Eigen::MatrixXd& next,
                               double s2, Eigen::VectorXd& out);
// - sum_j w_j v_j over the j with w_j > 0, summed in index order.
double weighted_neg_sum(const Eigen::VectorXd& w, const Eigen::VectorXd& v);
}  // namespace detail

// ln sum_i w_i T(x'_j | x_i, a) for every posterior particle j: the O(N^2) part.
template <TransitionModel T>
Eigen::VectorXd kernel_log_sums(const FilterStep& step, const T& motion) {
  const ParticleBelief& prior = step.prior;
  const ParticleBelief& post = step.posterior;
  const Eigen::VectorXd log_w = prior.log_weights();
  Eigen::VectorXd out(post.size());
  if constexpr (IsotropicGaussianTransition<T>) {
    if (const auto s2 = motion.isotropic_variance()) {
      Eigen::MatrixXd means(prior.size(), prior.dim());
      for (int i = 0; i < prior.size(); ++i) means.row(i) = motion.mean(prior.particle(i), step.action).transpose();
      detail::isotropic_kernel_log_sums(means, log_w, post.particles(), *s2, out);
      return out;
    }
  }
  std::vector<double> buf(static_cast<std::size_t>(prior.size()));
  for (int j = 0; j < post.size(); ++j) {
    const Vector xj = post.particle(j);
    for (int i = 0; i < prior.size(); ++i)
      buf[static_cast<std::size_t>(i)] = log_w[i] + motion.log_pdf(xj, prior.particle(i), step.action);
    out[j] = log_sum_exp(buf);
  }
  return out;
}

// The three terms of H for one filter step.
template <TransitionModel T>
EntropyTerms particle_entropy_terms(const FilterStep& step, const T& motion) {
  const Eigen::VectorXd& wp = step.posterior.weights();
  EntropyTerms t;
  t.observation = detail::weighted_neg_sum(wp, step.log_likelihood);
  t.kernel = detail::weighted_neg_sum(wp, kernel_log_sums(step, motion));
  t.evidence = step.log_evidence;
  return t;
}

// H (eq: differential_entropy).
template <TransitionModel T>
double particle_entropy(const FilterStep& step, const T& motion) {
  return particle_entropy_terms(step, motion).value();
}

// rho = -H: maximising the return minimises the uncertainty.
template <TransitionModel T>
class EntropyReward {
 public:
  explicit EntropyReward(T motion) : motion_(std::move(motion)) {}
  double operator()(const FilterStep& step) const { return -particle_entropy(step, motion_); }
  const T& motion() const { return motion_; }

 private:
  T motion_;
};

}  // namespace ploss
