#include "ploss/filter/particle_filter.hpp"

#include <fmt/format.h>

#include "ploss/core/error.hpp"

namespace ploss::detail {

void check_params(const ParticleFilterParams& p) {
  require(p.ess_fraction > 0.0 && p.ess_fraction <= 1.0, "ParticleFilterParams",
          fmt::format("ess_fraction must be in (0, 1], got {}", p.ess_fraction));
  require(p.ess_collapse_fraction >= 0.0 && p.ess_collapse_fraction <= 1.0, "ParticleFilterParams",
          fmt::format("ess_collapse_fraction must be in [0, 1], got {}", p.ess_collapse_fraction));
}

ParticleBelief resample_for_step(const ParticleBelief& b, const ParticleFilterParams& p, rng::Stream& s,
                                 bool& resampled) {
  const int n = b.size();
  resampled = p.resampling == ParticleFilterParams::Resampling::kAlways || b.ess() < p.ess_fraction * n;
  if (!resampled) return b;
  const auto idx = low_variance_resample(std::span<const double>(b.weights().data(), n), n, s);
  ParticleBelief out(n, b.dim());
  for (int k = 0; k < n; ++k) out.mutable_particles().row(k) = b.particles().row(idx[static_cast<std::size_t>(k)]);
  return out;  // uniform weights
}

void weigh(FilterStep& step, const ParticleFilterParams& p) {
  const int n = step.prior.size();
  const Eigen::VectorXd lw = step.prior.log_weights() + step.log_likelihood;
  const double lse = log_sum_exp(lw);
  UpdateReport& r = step.report;
  r.max_log_likelihood = step.log_likelihood.maxCoeff();
  // exp(x) underflows to a subnormal / zero below ln(DBL_MIN).
  r.likelihood_underflow = r.max_log_likelihood < std::log(std::numeric_limits<double>::min());
  if (std::isfinite(lse)) {
    // std::exp per element (Eigen's vectorised exp clamps: exp(-inf) would not be 0).
    step.posterior.set_weights(lw.unaryExpr([lse](double v) { return std::exp(v - lse); }));
    step.log_evidence = lse;
  } else {
    r.no_support = true;
    step.posterior.set_weights(step.prior.weights());
    step.log_evidence = std::numeric_limits<double>::lowest();
  }
  r.posterior_ess = step.posterior.ess();
  r.ess_collapse = r.posterior_ess < p.ess_collapse_fraction * n;
}

}  // namespace ploss::detail
