#include "ploss/bounds/entropy_analytic.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "ploss/core/error.hpp"

namespace ploss::detail {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// ln(e^a + e^b), exact for -inf arguments.
double log_add(double a, double b) {
  const double m = a > b ? a : b;
  if (m == -kInf) return -kInf;
  const double lo = a > b ? b : a;
  return m + std::log1p(std::exp(lo - m));
}

// Slack for "v is at most its supremum": rounding of the models' own log_pdf / max_log_pdf.
double slack(double sup) { return 1e-9 * (1.0 + std::fabs(sup)); }
// require with the message built only on failure: the checks below run once per particle.
template <class F>
void require_each(bool ok, const char* where, F&& what) {
  if (!ok) require(false, where, what());
}
}  // namespace

void check_entropy_bound_inputs(const FilterStep& step, std::span<const int> subset, int state_dim) {
  constexpr const char* kWhere = "entropy_bounds";
  const int n_prior = step.prior.size();
  require(n_prior >= 1, kWhere, "the step has no prior particles");
  require(step.posterior.size() == n_prior, kWhere,
          fmt::format("the step has {} prior but {} posterior particles", n_prior, step.posterior.size()));
  require(step.log_likelihood.size() == n_prior, kWhere,
          fmt::format("the step has {} particles but {} log-likelihoods", n_prior, step.log_likelihood.size()));
  require(step.prior.dim() == step.posterior.dim() && step.prior.dim() == state_dim, kWhere,
          fmt::format("dimension mismatch: prior {}, posterior {}, transition model {}", step.prior.dim(),
                      step.posterior.dim(), state_dim));
  require(!subset.empty(), kWhere, "the subset is empty (it needs at least one index)");
  std::vector<int> seen(static_cast<std::size_t>(n_prior), -1);  // position in subset, or -1
  for (std::size_t k = 0; k < subset.size(); ++k) {
    const int i = subset[k];
    require_each(i >= 0 && i < n_prior, kWhere, [&] {
      return fmt::format("subset index {} (at position {}) is out of range [0, {})", i, k, n_prior); });
    auto& first = seen[static_cast<std::size_t>(i)];
    require_each(first < 0, kWhere, [&] {
      return fmt::format("subset index {} is repeated (positions {} and {}); indices must be distinct", i, first, k); });
    first = static_cast<int>(k);
  }
}

EntropyBounds combine_entropy_bounds(const FilterStep& step, std::span<const int> subset,
                                     const Eigen::VectorXd& full_log_sums, const Eigen::VectorXd& subset_log_sums,
                                     const EntropyBoundParams& p) {
  constexpr const char* kWhere = "entropy_bounds";
  const double ln_mx = p.log_max_transition;
  const double ln_mz = p.log_max_observation;
  require(std::isfinite(ln_mx), kWhere, fmt::format("log_max_transition must be finite, got {}", ln_mx));
  require(std::isfinite(ln_mz), kWhere, fmt::format("log_max_observation must be finite, got {}", ln_mz));
  const int N = step.prior.size();
  const int n = static_cast<int>(subset.size());
  require(full_log_sums.size() == n && subset_log_sums.size() == N, kWhere, "kernel log-sum size mismatch");

  const Eigen::VectorXd& ll = step.log_likelihood;
  const Eigen::VectorXd& w = step.prior.weights();
  const Eigen::VectorXd& wp = step.posterior.weights();

  // Mz must bound every likelihood, Mx every S_j (<= Mx sum_i w_i = Mx): otherwise the bounds
  // would silently be wrong.
  for (int j = 0; j < N; ++j)
    require_each(!(ll[j] > ln_mz + slack(ln_mz)), kWhere, [&] {
      return fmt::format("log_max_observation {} is below the log-likelihood {} of particle {}: not a supremum",
                        ln_mz, ll[j], j); });
  for (int k = 0; k < n; ++k)
    require_each(!(full_log_sums[k] > ln_mx + slack(ln_mx)), kWhere, [&] {
      return fmt::format("log_max_transition {} is below ln S_j = {} of particle {}: not a supremum", ln_mx,
                        full_log_sums[k], subset[static_cast<std::size_t>(k)]); });

  std::vector<char> in_a(static_cast<std::size_t>(N), 0);
  std::vector<double> ev(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const int i = subset[static_cast<std::size_t>(k)];
    in_a[static_cast<std::size_t>(i)] = 1;
    ev[static_cast<std::size_t>(k)] = std::log(w[i]) + ll[i];  // ln w_i Z_i
  }
  const double ln_ev_a = log_sum_exp(std::span<const double>(ev));  // ln sum_{i in A} w_i Z_i
  double w_rest = 0.0;                      // 1 - W_A, summed over the complement in index order
  for (int i = 0; i < N; ++i)
    if (!in_a[static_cast<std::size_t>(i)]) w_rest += w[i];

  // Shared by both bounds: - sum_j w'_j ln Z_j (the same bits as particle_entropy's term).
  const double observation = weighted_neg_sum(wp, ll);

  // Lower kernel term: ln S_j on A, ln Mx elsewhere.
  Eigen::VectorXd v_low = Eigen::VectorXd::Constant(N, ln_mx);
  for (int k = 0; k < n; ++k) v_low[subset[static_cast<std::size_t>(k)]] = full_log_sums[k];
  const double kernel_low = weighted_neg_sum(wp, v_low);
  // Upper kernel term: ln S^A_j everywhere.
  const double kernel_up = weighted_neg_sum(wp, subset_log_sums);

  const double ev_up = w_rest > 0.0 ? log_add(ln_ev_a, ln_mz + std::log(w_rest)) : ln_ev_a;

  EntropyBounds b{observation + kernel_low + ln_ev_a, observation + kernel_up + ev_up};
  if (std::isnan(b.lower)) b.lower = -kInf;  // inf - inf: fall back to the trivial bound
  if (std::isnan(b.upper)) b.upper = kInf;
  return b;
}

EntropyBounds combine_entropy_kernel_bounds(const FilterStep& step, std::span<const int> subset,
                                            const Eigen::VectorXd& full_log_sums,
                                            const Eigen::VectorXd& subset_log_sums, double log_max_transition) {
  constexpr const char* kWhere = "entropy_kernel_bounds";
  const double ln_mx = log_max_transition;
  require(std::isfinite(ln_mx), kWhere, fmt::format("log_max_transition must be finite, got {}", ln_mx));
  const int N = step.prior.size();
  const int n = static_cast<int>(subset.size());
  require(full_log_sums.size() == n && subset_log_sums.size() == N, kWhere, "kernel log-sum size mismatch");
  for (int k = 0; k < n; ++k)
    require_each(!(full_log_sums[k] > ln_mx + slack(ln_mx)), kWhere, [&] {
      return fmt::format("log_max_transition {} is below ln S_j = {} of particle {}: not a supremum", ln_mx,
                        full_log_sums[k], subset[static_cast<std::size_t>(k)]); });
  const Eigen::VectorXd& w = step.prior.weights();
  std::vector<char> in_a(static_cast<std::size_t>(N), 0);
  for (int k = 0; k < n; ++k) in_a[static_cast<std::size_t>(subset[static_cast<std::size_t>(k)])] = 1;
  double w_rest = 0.0;  // 1 - W_A, summed over the complement in index order
  for (int i = 0; i < N; ++i)
    if (!in_a[static_cast<std::size_t>(i)]) w_rest += w[i];
  const double ln_rest = w_rest > 0.0 ? ln_mx + std::log(w_rest) : -kInf;  // ln(Mx (1 - W_A))
  Eigen::VectorXd ln_s_up(N), ln_s_low(N);  // bounds on ln S_j
  for (int j = 0; j < N; ++j) {
    ln_s_up[j] = w_rest > 0.0 ? log_add(subset_log_sums[j], ln_rest) : subset_log_sums[j];
    ln_s_low[j] = subset_log_sums[j];
  }
  for (int k = 0; k < n; ++k) ln_s_up[subset[static_cast<std::size_t>(k)]] = ln_s_low[subset[static_cast<std::size_t>(k)]] = full_log_sums[k];
  return entropy_from_log_sum_bounds(step, ln_s_low, ln_s_up);
}

EntropyBounds entropy_from_log_sum_bounds(const FilterStep& step, const Eigen::VectorXd& ln_s_low,
                                          const Eigen::VectorXd& ln_s_up) {
  const Eigen::VectorXd& wp = step.posterior.weights();
  const double known = weighted_neg_sum(wp, step.log_likelihood) + step.log_evidence;  // obs + evidence
  // H = known - sum_j w'_j ln S_j: the upper ln S_j give H_low, the lower H_up.
  EntropyBounds b{known + weighted_neg_sum(wp, ln_s_up), known + weighted_neg_sum(wp, ln_s_low)};
  if (std::isnan(b.lower)) b.lower = -kInf;
  if (std::isnan(b.upper)) b.upper = kInf;
  return b;
}

}  // namespace ploss::detail
