#pragma once
// Bounds on the return (eq:ActualBoundsa; docs/METHOD.md), one contract, several kinds:
//   clt              l, u = g_simpl -/+ kappa z se_m, kappa = sqrt(2) for (a), 2 for (b),
//                    z = Phi^-1(1 - alpha / 2) or an explicit override (the paper's 2.56);
//   minmax           min_j c.x'_j <= c.sum_j w'_j x'_j <= max_j c.x'_j per belief
//                    (eq: toy_stochbounds_with_prob1): probability one, alpha = 0;
//   entropy_analytic -H_up <= rho <= -H_low per belief from a subset of n particles
//                    (bounds/entropy_analytic.hpp): probability one, alpha = 0.
// The probability-one kinds bound the return by the sum of their per-step bounds.
#include <optional>
#include <string>

#include "ploss/core/names.hpp"
#include "ploss/core/simplification_operator.hpp"
#include "ploss/filter/particle_filter.hpp"

namespace ploss {

enum class BoundKind { kClt, kMinMax, kEntropyAnalytic };

// bounds.kind's names.
inline constexpr NameTable<BoundKind, 3> kBoundKindNames{
    {{BoundKind::kClt, "clt"}, {BoundKind::kMinMax, "minmax"}, {BoundKind::kEntropyAnalytic, "entropy_analytic"}}};

struct BoundParams {
  BoundKind kind = BoundKind::kClt;
  double alpha = 0.01;          // bounds.alpha in (0, 1) for clt
  std::optional<double> z;      // bounds.z: overrides Phi^-1(1 - alpha / 2) when set (> 0)
  void validate() const;        // throws Error naming bounds.alpha / bounds.z
  // z_{alpha/2} used by clt.
  double z_value() const;
  // The alpha that enters beta(Delta): alpha for clt, 0 for the probability-one kinds.
  double effective_alpha() const { return kind == BoundKind::kClt ? alpha : 0.0; }
};

struct ReturnBounds {
  double lower = 0.0;
  double upper = 0.0;
};

// x with P(X > x) = q for X ~ N(0, 1), q in (0, 1): Newton's method on erfc(x / sqrt 2) / 2,
// accurate to ~1e-15 relative also far in the tail. z_{alpha/2} = normal_upper_quantile(alpha / 2).
double normal_upper_quantile(double q);
// Phi^-1(p) for p in (0, 1).
double normal_quantile(double p);
// t with P(T > t) = q for T ~ Student's t with nu > 0 degrees of freedom, q in (0, 1): the exact
// quantile (Boost.Math's inversion of the regularized incomplete beta), so t_{q, nu} >= z_q for q < 1/2.
double student_t_upper_quantile(double q, double nu);
// kappa of eq:ActualBoundsa: sqrt(2) for (a), 2 for (b).
double clt_kappa(SimplificationOperator op);
// g_simpl -/+ kappa z se.
ReturnBounds clt_bounds(double g_simpl, double se, double kappa, double z);
// Per-step min/max of c.x'_j over the posterior particles with w'_j > 0.
ReturnBounds mean_state_minmax(const FilterStep& step, const Vector& c);
// "clt", "minmax", "entropy_analytic".
inline std::string to_string(BoundKind k) { return std::string(name_of(kBoundKindNames, k)); }

}  // namespace ploss
