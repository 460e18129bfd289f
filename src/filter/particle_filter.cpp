#include "ploss/filter/particle_filter.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ploss/core/error.hpp"
#include "core/simd_exp.hpp"  // exp_nonpositive: the entropy kernel's SIMD exponential

namespace ploss::detail {

void check_params(const ParticleFilterParams& p) {
  // The messages are formatted only on failure: this runs once per filter step.
  if (!(p.ess_fraction > 0.0 && p.ess_fraction <= 1.0))
    require(false, "ParticleFilterParams", fmt::format("ess_fraction must be in (0, 1], got {}", p.ess_fraction));
  if (!(p.ess_collapse_fraction >= 0.0 && p.ess_collapse_fraction <= 1.0))
    require(false, "ParticleFilterParams",
            fmt::format("ess_collapse_fraction must be in [0, 1], got {}", p.ess_collapse_fraction));
}

namespace {
// True when w is exactly the uniform vector that ParticleBelief(n, d) holds (1.0 / n each).
bool exactly_uniform(const Eigen::VectorXd& w, int n) {
  if (w.size() != n) return false;
  const double u = 1.0 / n;
  for (int i = 0; i < n; ++i)
    if (w[i] != u) return false;
  return true;
}

// Per-thread scratch of weigh (grow-only).
std::vector<double>& weigh_scratch() {
  thread_local std::vector<double> lw;
  return lw;
}
}  // namespace

void resample_for_step_into(const ParticleBelief& b, const ParticleFilterParams& p, rng::Stream& s, bool& resampled,
                            ParticleBelief& out) {
  const int n = b.size();
  resampled = p.resampling == ParticleFilterParams::Resampling::kAlways || b.ess() < p.ess_fraction * n;
  if (!resampled) {
    out = b;
    return;
  }
  thread_local std::vector<int> idx;  // grow-only: no allocation per step
  idx.resize(static_cast<std::size_t>(n));
  low_variance_resample_into(std::span<const double>(b.weights().data(), static_cast<std::size_t>(n)), s, idx);
  // Uniform weights, as ParticleBelief(n, d) makes them; reuse out when it already has them.
  if (out.size() != n || out.dim() != b.dim() || !exactly_uniform(out.weights(), n)) out = ParticleBelief(n, b.dim());
  // x_k = y_idx[k], column by column (SoA: a gather per coordinate, not a strided row copy each).
  auto& x = out.mutable_particles();
  const auto& y = b.particles();
  for (Eigen::Index c = 0; c < y.cols(); ++c) {
    const double* yc = y.col(c).data();
    double* xc = x.col(c).data();
    for (int k = 0; k < n; ++k) xc[k] = yc[idx[static_cast<std::size_t>(k)]];
  }
}

ParticleBelief resample_for_step(const ParticleBelief& b, const ParticleFilterParams& p, rng::Stream& s,
                                 bool& resampled) {
  ParticleBelief out;
  resample_for_step_into(b, p, s, resampled, out);
  return out;  // uniform weights when resampled
}

void weigh(FilterStep& step, const ParticleFilterParams& p) {
  const int n = step.prior.size();
  // lw_i = ln w_i + ln O(z | x'_i) (the values of prior.log_weights() + log_likelihood), without
  // temporaries; ln w_i is computed once per run of equal weights (all of them after resampling).
  std::vector<double>& lwv = weigh_scratch();
  if (lwv.size() < static_cast<std::size_t>(n)) lwv.resize(static_cast<std::size_t>(n));
  double* lw = lwv.data();
  const double* w = step.prior.weights().data();
  const double* ll = step.log_likelihood.data();
  double last_w = std::numeric_limits<double>::quiet_NaN(), last_log = 0.0;
  double m = -std::numeric_limits<double>::infinity();
  bool nan = false;
  for (int i = 0; i < n; ++i) {
    if (!(w[i] == last_w)) {
      last_w = w[i];
      last_log = std::log(w[i]);
    }
    lw[i] = last_log + ll[i];
    m = lw[i] > m ? lw[i] : m;
    nan = nan || std::isnan(lw[i]);
  }
  UpdateReport& r = step.report;
  r.max_log_likelihood = step.log_likelihood.maxCoeff();
  // exp(x) underflows to a subnormal / zero below ln(DBL_MIN).
  r.likelihood_underflow = r.max_log_likelihood < std::log(std::numeric_limits<double>::min());
  if (!nan && std::isfinite(m)) {
    // One exponential per particle: e_i = exp(lw_i - m) <= 1 (the kernel's SIMD exponential,
    // 1 ulp, 0 below -708 and for -inf), ln Z = m + ln sum_i e_i (the log-sum-exp identity), and
    // w'_i = e_i / sum_i e_i (set_weights normalises).
    thread_local Eigen::VectorXd e;  // reused: set_weights copies it into the posterior's storage
    e.resize(n);
    for (int i = 0; i < n; ++i) lw[i] -= m;
    detail::exp_nonpositive(lw, e.data(), n);
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += e[i];  // >= 1: the largest term is exp(0)
    step.log_evidence = m + std::log(sum);
    step.posterior.set_weights(e);
  } else {
    // No finite log-weight (all -inf), or NaN / +inf: what log_sum_exp reports as non-finite.
    r.no_support = true;
    step.posterior.set_weights(step.prior.weights());
    step.log_evidence = std::numeric_limits<double>::lowest();
  }
  r.posterior_ess = step.posterior.ess();
  r.ess_collapse = r.posterior_ess < p.ess_collapse_fraction * n;
}

}  // namespace ploss::detail
