#include "ploss/bounds/return_bounds.hpp"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "ploss/core/error.hpp"

namespace ploss {

void BoundParams::validate() const {
  if (kind == BoundKind::kClt) {
    detail::require(std::isfinite(alpha) && alpha > 0 && alpha < 1, "bounds.alpha",
                    fmt::format("must be in (0, 1), got {}", alpha));
  }
  if (z) detail::require(std::isfinite(*z) && *z > 0, "bounds.z", fmt::format("must be finite and > 0, got {}", *z));
}

double BoundParams::z_value() const { return z ? *z : normal_upper_quantile(alpha / 2.0); }

double normal_upper_quantile(double q) {
  detail::require(q > 0 && q < 1, "normal_upper_quantile", fmt::format("q must be in (0, 1), got {}", q));
  if (q > 0.5) return -normal_upper_quantile(1.0 - q);
  // The tail Q(x) = erfc(x / sqrt 2) / 2 is convex and decreasing on [0, inf): Newton from x = 0
  // stays below the root and increases to it. Working on the tail keeps q = 1e-10 accurate.
  double x = 0.0;
  for (int it = 0; it < 200; ++it) {
    const double tail = 0.5 * std::erfc(x / std::sqrt(2.0));
    const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * 3.14159265358979323846);
    const double step = (tail - q) / pdf;
    x += step;
    if (std::fabs(step) < 1e-15 * (1.0 + std::fabs(x))) break;
  }
  return x;
}

double normal_quantile(double p) {
  detail::require(p > 0 && p < 1, "normal_quantile", fmt::format("p must be in (0, 1), got {}", p));
  return p < 0.5 ? -normal_upper_quantile(p) : normal_upper_quantile(1.0 - p);
}

double student_t_upper_quantile(double q, double nu) {
  detail::require(q > 0 && q < 1, "student_t_upper_quantile", fmt::format("q must be in (0, 1), got {}", q));
  detail::require(nu > 0 && std::isfinite(nu), "student_t_upper_quantile",
                  fmt::format("nu must be finite and > 0, got {}", nu));
  // In double throughout (no promotion to long double, whose width differs between platforms),
  // so that a decision's intervals are the same bits everywhere.
  using Policy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;
  const boost::math::students_t_distribution<double, Policy> t(nu);
  return boost::math::quantile(boost::math::complement(t, q));
}

double clt_kappa(SimplificationOperator op) { return op == SimplificationOperator::kA ? std::sqrt(2.0) : 2.0; }

ReturnBounds clt_bounds(double g_simpl, double se, double kappa, double z) {
  return {g_simpl - kappa * z * se, g_simpl + kappa * z * se};
}

ReturnBounds mean_state_minmax(const FilterStep& step, const Vector& c) {
  const ParticleBelief& b = step.posterior;
  detail::require(c.size() == b.dim(), "mean_state_minmax", "direction dimension differs from the state's");
  ReturnBounds r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (int j = 0; j < b.size(); ++j) {
    if (b.weight(j) <= 0) continue;
    const double v = c.dot(b.particle(j));
    r.lower = std::min(r.lower, v);
    r.upper = std::max(r.upper, v);
  }
  return r;
}

}  // namespace ploss
