#pragma once
// Local (cutoff) bounds on the Boers particle entropy H (reward/particle_entropy.hpp) for an
// isotropic Gaussian motion T(x' | x, a) = N(x'; mu(x, a), s2 I). They hold with probability one
// (nothing is drawn) and cost the kernel terms of each particle's neighbourhood instead of all N.
//
// With the propagated set (x_i, w_i), means mu_i = mu(x_i, a), propagated particles x'_j with
// posterior weights w'_j, Z_j = O(z | x'_j), S_j = sum_i w_i T(x'_j | x_i, a):
//   H = - sum_j w'_j ln Z_j - sum_j w'_j ln S_j + ln sum_i w_i Z_i
// The observation and evidence terms are O(N) and exact (as in entropy_kernel_bounds); only
// ln S_j is bounded. With r = cutoff (in motion standard deviations, sigma = sqrt(s2)), k0 =
// (2 pi s2)^(-d/2), a set of means near x'_j (its window) and the others in shells s = 0 .. K,
// every mean of shell s farther than rho_s + m_j from x'_j (rho_s = (r + s/2) sigma, m_j >= 0),
// W_s the weight of shell s:
//   S_j >= sum_{i in window} w_i T_ji                                  (the terms are positive)
//   S_j <= sum_{i in window} w_i T_ji + k0 sum_s W_s e^{-(rho_s + m_j)^2 / (2 s2)}   (T_ji = k0 e^{-|x'_j - mu_i|^2 / (2 s2)})
// so -ln S_j is bracketed termwise and H_low <= H <= H_up. When the windows hold every mean both
// ends are H, up to the order of the sums. The relative width per particle is at most
// k0 e^{-r^2/2} W_0 / S_j (W_0: the weight just outside the window): e^{-12.5} = 3.7e-6 at r = 5.
//
// The windows: the means by cells of sigma / 2 along the coordinate c1 of their largest spread;
// the propagated particles by the same cells, cut into strips of about sqrt(N B) particles, each
// ordered along a second coordinate cc and cut into blocks of B = kLocalBlock, compact in both.
// A block's window is the means within distance r sigma of its particles' bounding box,
// evaluated by the library's SIMD kernel on the gathered window (the block's
// particles in the lanes); m_j is x'_j's distance to the nearest face of that box. The means are
// found without a search of all N: per strip, those whose c1 cells can lie within rho_K of its c1
// range, ordered by cells along cc; per block, the run of those whose cc cells can lie within
// rho_K of its box; the rest are in shell K. A mean's distance to the box places it in the window
// or a shell: x'_j, at m_j inside the box, is farther from the mean by at least m_j more.
//
// Threads: the blocks run in parallel above 2^16 kernel terms; each block writes its own
// particles' sums and every sum is then taken in index order: the same bits for any thread count.
// The cell searches are a function of the values alone (counting sorts, ties in index order).
#include <Eigen/Core>
#include <limits>
#include <optional>

#include "ploss/bounds/entropy_analytic.hpp"
#include "ploss/core/error.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/models/concepts.hpp"

namespace ploss {

// The propagated particles per block of a window (four SIMD vectors of doubles on AVX-512): 8 and
// 16 evaluate fewer kernel terms but cost more (the kernel's per-call work over the window).
inline constexpr int kLocalBlock = 32;

// The local bounds' cost in exact-kernel terms: a window's term costs kLocalTermCost of one of
// the exact kernel's (smaller calls), and the cells, scans and gathers kLocalBookkeeping terms a
// particle (measured at N = 1000 on the light-dark world: docs/PERFORMANCE.md, "The tree search").
inline constexpr double kLocalTermCost = 1.25;
inline constexpr double kLocalBookkeeping = 230;
inline double local_bounds_cost(long long terms, int n) { return kLocalTermCost * static_cast<double>(terms) + kLocalBookkeeping * n; }

struct LocalEntropyBounds {
  EntropyBounds bounds{-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  long long kernel_terms = 0;  // the windows' transition-density evaluations (made, or that would be; 0 when
                               // the spread alone ruled them out)
  bool evaluated = false;      // false: the windows would cost more than max_cost; nothing was computed
};

namespace detail {
// The bounds from the propagated means (N x d, column-major) and the motion variance s2; the
// windows are computed first, and when their local_bounds_cost exceeds max_cost the kernel is not
// run (evaluated = false: the caller computes H instead); nor are the windows made when the
// means' ranges alone say so (2 r sigma against each coordinate's range). Throws Error on a bad step, means
// of the wrong shape, s2 not finite and > 0, or cutoff not > 0 (+inf: every window is everything).
LocalEntropyBounds local_entropy_bounds(const FilterStep& step, const Eigen::MatrixXd& means, double s2,
                                        double cutoff, double max_cost);
}  // namespace detail

// Whether the local bounds apply to this motion model: an isotropic Gaussian (isotropic_variance()).
template <TransitionModel T>
bool local_bounds_apply(const T& motion) {
  if constexpr (IsotropicGaussianTransition<T>) return motion.isotropic_variance().has_value();
  return false;
}

// H_low <= H <= H_up from the cutoff windows (above). Throws Error unless local_bounds_apply(motion).
template <TransitionModel T>
LocalEntropyBounds entropy_local_bounds(const FilterStep& step, const T& motion, double cutoff,
                                        double max_cost = std::numeric_limits<double>::infinity()) {
  if constexpr (IsotropicGaussianTransition<T>) {
    if (const auto s2 = motion.isotropic_variance()) {
      thread_local Eigen::MatrixXd means;  // grow-only scratch
      means.resize(step.prior.size(), step.prior.dim());
      if constexpr (HasBatchedMean<T>) {
        motion.mean_n(step.prior.particles(), step.action, means);  // one call, mean's bits
      } else {
        for (int i = 0; i < step.prior.size(); ++i) means.row(i) = motion.mean(step.prior.particle(i), step.action).transpose();
      }
      return detail::local_entropy_bounds(step, means, *s2, cutoff, max_cost);
    }
  }
  throw Error("entropy_local_bounds: the transition is not an isotropic Gaussian (no isotropic_variance())");
}

}  // namespace ploss
