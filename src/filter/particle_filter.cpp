#include "ploss/filter/particle_filter.hpp"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstdint>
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
  // The bits of 1.0 / n (a positive normal double: == is equality of bits), in one vectorised
  // integer pass without an early exit (the weights are uniform but on the first step).
  const auto u = std::bit_cast<std::uint64_t>(1.0 / n);
  std::uint64_t differ = 0;
  for (int i = 0; i < n; ++i) differ |= std::bit_cast<std::uint64_t>(w[i]) ^ u;
  return differ == 0;
}

// True when every w[i] has the bits of w[0] (n >= 1), in one vectorised integer pass (a -0.0
// beside a +0.0 counts as different: the caller's general path handles it).
bool same_bits(const double* w, int n) {
  const auto w0 = std::bit_cast<std::uint64_t>(w[0]);
  std::uint64_t differ = 0;
  for (int i = 1; i < n; ++i) differ |= std::bit_cast<std::uint64_t>(w[i]) ^ w0;
  return differ == 0;
}

// True when some v[i] is NaN, from the bits in one vectorised pass: |u| + (2^52 - 1) reaches
// bit 63 iff |u| > 0x7ff0000000000000 (exponent all ones, mantissa not zero).
bool any_nan(const double* v, int n) {
  constexpr std::uint64_t M = 0x7fffffffffffffffULL, F = 0x000fffffffffffffULL;
  std::uint64_t bad = 0;
  for (int i = 0; i < n; ++i) bad |= (std::bit_cast<std::uint64_t>(v[i]) & M) + F;
  return (bad >> 63) != 0;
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
  // temporaries; ln w_i is computed once per run of equal weights (all of them after resampling),
  // and kept across calls: the same 1 / n step after step (std::log once per change, same bits).
  std::vector<double>& lwv = weigh_scratch();
  if (lwv.size() < static_cast<std::size_t>(n)) lwv.resize(static_cast<std::size_t>(n));
  double* lw = lwv.data();
  const double* w = step.prior.weights().data();
  const double* ll = step.log_likelihood.data();
  thread_local double kept_w = std::numeric_limits<double>::quiet_NaN(), kept_log = 0.0;
  UpdateReport& r = step.report;
  r.max_log_likelihood = step.log_likelihood.maxCoeff();
  // exp(x) underflows to a subnormal / zero below ln(DBL_MIN).
  static const double log_min = std::log(std::numeric_limits<double>::min());
  r.likelihood_underflow = r.max_log_likelihood < log_min;
  double m = -std::numeric_limits<double>::infinity();  // max_i lw_i
  bool nan = false;
  if (same_bits(w, n)) {
    // Equal weights (after every resampling), in vectorised passes: lw_i = L + ll_i with one
    // L = ln w_0 > -inf (equal weights summing to 1), so lw_i is NaN iff ll_i is, and, rounding
    // being monotonic, max_i fl(L + ll_i) = fl(L + max_i ll_i): the loop's m (the sign of a zero
    // aside, which changes no lw_i - m, no exp and no m + ln sum below). lw_i - m is formed
    // from the rounded lw_i, as the loop below does.
    if (!(w[0] == kept_w)) {
      kept_w = w[0];
      kept_log = std::log(w[0]);
    }
    const double L = kept_log;
    nan = any_nan(ll, n);
    if (!nan) {
      m = L + r.max_log_likelihood;
      if (std::isfinite(m))
        for (int i = 0; i < n; ++i) lw[i] = (L + ll[i]) - m;
    }
  } else {
    double last_w = kept_w, last_log = kept_log;
    for (int i = 0; i < n; ++i) {
      if (!(w[i] == last_w)) {
        last_w = w[i];
        last_log = std::log(w[i]);
      }
      lw[i] = last_log + ll[i];
      m = lw[i] > m ? lw[i] : m;
      nan = nan || std::isnan(lw[i]);
    }
    kept_w = last_w;
    kept_log = last_log;
    if (!nan && std::isfinite(m))
      for (int i = 0; i < n; ++i) lw[i] -= m;
  }
  if (!nan && std::isfinite(m)) {
    // One exponential per particle: e_i = exp(lw_i - m) <= 1 (the kernel's SIMD exponential,
    // 1 ulp, 0 below -708 and for -inf), ln Z = m + ln sum_i e_i (the log-sum-exp identity), and
    // w'_i = e_i / sum_i e_i (set_weights normalises).
    thread_local Eigen::VectorXd e;  // reused: set_weights copies it into the posterior's storage
    e.resize(n);
    const double sum = detail::exp_nonpositive_sum(lw, e.data(), n);  // >= 1: the largest term is exp(0)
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
