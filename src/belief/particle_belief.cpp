#include "ploss/belief/particle_belief.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <fmt/format.h>

#include "ploss/core/error.hpp"
#include "ploss/core/log_sum_exp.hpp"

namespace ploss {

namespace {
// True when every v[i] is finite (and, with non_negative, not below 0; -0.0 is allowed), from
// the bits, in one branch-free integer pass the compiler vectorises (Eigen's allFinite() and
// all() on a comparison run element by element with a branch each: 10 % of a 1500-particle
// filter step). Bit 63 of (u & E) + 2^52 is set iff the exponent is all ones (inf, NaN); bit 63
// of u & ((u & M) + M) iff the sign is set and the magnitude is not zero (a negative number).
bool all_finite(const double* v, Eigen::Index n, bool non_negative) {
  constexpr std::uint64_t E = 0x7ff0000000000000ULL, M = 0x7fffffffffffffffULL, U = 0x0010000000000000ULL;
  const std::uint64_t neg = non_negative ? ~0ULL : 0ULL;
  std::uint64_t bad = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto u = std::bit_cast<std::uint64_t>(v[i]);
    bad |= ((u & E) + U) | (u & ((u & M) + M) & neg);
  }
  return (bad >> 63) == 0;
}
}  // namespace

ParticleBelief::ParticleBelief(int n, int dim) {
  if (n < 1) detail::require(false, "ParticleBelief", fmt::format("need at least 1 particle, got {}", n));
  if (!(dim >= 1 && dim <= kMaxDim))
    detail::require(false, "ParticleBelief", fmt::format("dimension must be in [1, {}], got {}", kMaxDim, dim));
  x_ = Particles::Zero(n, dim);
  w_ = Eigen::VectorXd::Constant(n, 1.0 / n);
}

ParticleBelief::ParticleBelief(Particles particles) : x_(std::move(particles)) {
  detail::require(x_.rows() >= 1, "ParticleBelief", "need at least 1 particle");
  w_ = Eigen::VectorXd::Constant(x_.rows(), 1.0 / static_cast<double>(x_.rows()));
  validate();
}

ParticleBelief::ParticleBelief(Particles particles, Eigen::VectorXd weights) : x_(std::move(particles)) {
  set_weights(std::move(weights));
}

ParticleBelief ParticleBelief::from_log_weights(Particles particles, const Eigen::VectorXd& log_weights) {
  detail::require(log_weights.size() == particles.rows(), "ParticleBelief::from_log_weights",
                  fmt::format("{} log-weights for {} particles", log_weights.size(), particles.rows()));
  const double lse = log_sum_exp(log_weights);
  detail::require(std::isfinite(lse), "ParticleBelief::from_log_weights",
                  "log-weights must not be NaN or +inf and not all -inf");
  ParticleBelief b;
  b.x_ = std::move(particles);
  // std::exp per element: Eigen's vectorised exp clamps its argument, so exp(-inf) would give
  // 5.6e-309 instead of 0 and a zero-density particle would stay alive.
  b.w_ = log_weights.unaryExpr([lse](double v) { return std::exp(v - lse); });
  b.w_ /= b.w_.sum();  // the largest term is exp(0) = 1, so the sum is >= 1: no division by 0
  b.validate();
  return b;
}

void ParticleBelief::set_weights(const Eigen::VectorXd& weights) {
  // Messages are formatted only on failure: this runs once per filter step.
  if (weights.size() != x_.rows())
    detail::require(false, "ParticleBelief", fmt::format("{} weights for {} particles", weights.size(), x_.rows()));
  detail::require(all_finite(weights.data(), weights.size(), true), "ParticleBelief", "weights must be finite and >= 0");
  const double total = weights.sum();
  detail::require(total > 0, "ParticleBelief", "weights sum to 0");
  w_ = weights / total;
  validate();
}

void ParticleBelief::copy_weights(const ParticleBelief& o) {
  if (o.size() != size())
    detail::require(false, "ParticleBelief", fmt::format("{} weights for {} particles", o.size(), size()));
  w_ = o.w_;
}

void ParticleBelief::validate() const {
  detail::require(x_.rows() >= 1, "ParticleBelief", "need at least 1 particle");
  if (!(x_.cols() >= 1 && x_.cols() <= kMaxDim))
    detail::require(false, "ParticleBelief", fmt::format("dimension must be in [1, {}], got {}", kMaxDim, x_.cols()));
  detail::require(all_finite(x_.data(), x_.size(), false), "ParticleBelief",
                  "particles must be finite");
  detail::require(w_.size() == x_.rows(), "ParticleBelief", "one weight per particle");
}

Vector ParticleBelief::mean() const { return (x_.transpose() * w_); }

Matrix ParticleBelief::covariance() const {
  const Vector m = mean();
  const Eigen::MatrixXd c = x_.rowwise() - m.transpose();
  return c.transpose() * w_.asDiagonal() * c;
}

}  // namespace ploss
