#include "ploss/loss/loss.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "ploss/core/error.hpp"

namespace ploss {

namespace {

// Throws unless x is a number; `where` is the function, `name` the argument.
void require_not_nan(double x, const char* where, const char* name) {
  detail::require(!std::isnan(x), where, fmt::format("{} is NaN", name));
}

// Throws on the first NaN of `xs`, naming the argument and the index.
void require_no_nan(std::span<const double> xs, const char* where, const char* name) {
  for (std::size_t i = 0; i < xs.size(); ++i)
    detail::require(!std::isnan(xs[i]), where, fmt::format("{}[{}] is NaN", name, i));
}

// Throws on the first entry of `xs` that is not finite, naming the argument and the index.
void require_finite(std::span<const double> xs, const char* where, const char* name) {
  for (std::size_t i = 0; i < xs.size(); ++i)
    detail::require(std::isfinite(xs[i]), where, fmt::format("{}[{}] = {} is not finite", name, i, xs[i]));
}

// Throws unless `xs` is non-empty.
void require_non_empty(std::span<const double> xs, const char* where, const char* name) {
  detail::require(!xs.empty(), where, fmt::format("{} is empty", name));
}

// Throws unless `a` and `b` have the same size.
void require_same_size(std::span<const double> a, std::span<const double> b, const char* where, const char* name_a,
                       const char* name_b) {
  detail::require(a.size() == b.size(), where,
                  fmt::format("{} has {} entries but {} has {}", name_a, a.size(), name_b, b.size()));
}

// max(d, 0): the clipping of eq:plossExpr and eq:pblossExpr. d = inf - inf (NaN) is refused.
double positive_part(double d, const char* where) {
  detail::require(!std::isnan(d), where, "undefined difference (inf - inf) of the returns or bounds");
  return d > 0.0 ? d : 0.0;
}

// count / total as a fraction.
double fraction(std::size_t count, std::size_t total) {
  return static_cast<double>(count) / static_cast<double>(total);
}

// #{x_i > delta} for sorted xs: the suffix after upper_bound(delta).
std::size_t count_greater_sorted(const std::vector<double>& sorted, double delta) {
  return static_cast<std::size_t>(sorted.end() - std::upper_bound(sorted.begin(), sorted.end(), delta));
}

// Throws unless every entry of a loss vector is finite and >= 0 (losses are clipped at 0).
void require_loss_values(std::span<const double> xs, const char* where, const char* name) {
  for (std::size_t i = 0; i < xs.size(); ++i)
    detail::require(std::isfinite(xs[i]) && xs[i] >= 0.0, where,
                    fmt::format("{}[{}] = {} is not a finite value >= 0", name, i, xs[i]));
}

// Arithmetic mean sum_i x_i / n.
double mean(std::span<const double> xs) {
  double s = 0.0;
  for (const double x : xs) s += x;
  return s / static_cast<double>(xs.size());
}

}  // namespace

// L = max(g' - g, 0) if gs > gs', max(g - g', 0) if gs < gs', else 0 (eq:plossExpr).
double ploss_value(double g, double g_prime, double g_simpl, double g_simpl_prime) {
  constexpr const char* where = "ploss_value";
  require_not_nan(g, where, "g");
  require_not_nan(g_prime, where, "g_prime");
  require_not_nan(g_simpl, where, "g_simpl");
  require_not_nan(g_simpl_prime, where, "g_simpl_prime");
  if (g_simpl > g_simpl_prime) return positive_part(g_prime - g, where);
  if (g_simpl < g_simpl_prime) return positive_part(g - g_prime, where);
  return 0.0;
}

// Lbar = max(u' - l, 0) if gs > gs', max(u - l', 0) if gs < gs', else 0 (eq:pblossExpr).
double pbloss_value(double g_simpl, double l, double u, double g_simpl_prime, double l_prime, double u_prime) {
  constexpr const char* where = "pbloss_value";
  require_not_nan(g_simpl, where, "g_simpl");
  require_not_nan(l, where, "l");
  require_not_nan(u, where, "u");
  require_not_nan(g_simpl_prime, where, "g_simpl_prime");
  require_not_nan(l_prime, where, "l_prime");
  require_not_nan(u_prime, where, "u_prime");
  if (g_simpl > g_simpl_prime) return positive_part(u_prime - l, where);
  if (g_simpl < g_simpl_prime) return positive_part(u - l_prime, where);
  return 0.0;
}

// P(X > delta) = #{x_i > delta} / size (the empirical TDF).
double tail_fraction(std::span<const double> samples, double delta) {
  constexpr const char* where = "tail_fraction";
  require_non_empty(samples, where, "samples");
  require_not_nan(delta, where, "delta");
  require_no_nan(samples, where, "samples");
  const auto count = static_cast<std::size_t>(
      std::count_if(samples.begin(), samples.end(), [delta](double x) { return x > delta; }));
  return fraction(count, samples.size());
}

// beta = min(1, P(Lbar > Delta) / (1 - alpha)^2 + 2 alpha - alpha^2) (theorem "Upper and Lower bounds").
double beta_bound(double pbloss_tdf, double alpha) {
  constexpr const char* where = "beta_bound";
  detail::require(pbloss_tdf >= 0.0 && pbloss_tdf <= 1.0, where,
                  fmt::format("pbloss_tdf must be a probability in [0, 1], got {}", pbloss_tdf));
  detail::require(alpha >= 0.0 && alpha < 1.0, where, fmt::format("alpha must be in [0, 1), got {}", alpha));
  const double keep = (1.0 - alpha) * (1.0 - alpha);  // (1 - alpha)^2: both bounds hold
  return std::min(1.0, pbloss_tdf / keep + 2.0 * alpha - alpha * alpha);
}

// Delta_k = k * step for k = 0..K, K = min{k : k * step >= max_value}.
std::vector<double> delta_grid(double max_value, double step) {
  constexpr const char* where = "delta_grid";
  detail::require(std::isfinite(step) && step > 0.0, where, fmt::format("step must be finite and > 0, got {}", step));
  detail::require(std::isfinite(max_value) && max_value >= 0.0, where,
                  fmt::format("max_value must be finite and >= 0, got {}", max_value));
  const double q = max_value / step;  // may be inf when step is tiny
  const auto too_many = [&] {
    return fmt::format("max_value {} / step {} needs more than {} grid points", max_value, step,
                       kMaxDeltaGridPoints);
  };
  detail::require(q < static_cast<double>(kMaxDeltaGridPoints), where, too_many());
  auto last = static_cast<std::size_t>(std::ceil(q));
  // The rounding of q and of k * step can disagree by one: settle K on the products themselves.
  while (static_cast<double>(last) * step < max_value) ++last;
  while (last > 0 && static_cast<double>(last - 1) * step >= max_value) --last;
  detail::require(last + 1 <= kMaxDeltaGridPoints, where, too_many());
  std::vector<double> grid(last + 1);
  for (std::size_t k = 0; k <= last; ++k) grid[k] = static_cast<double>(k) * step;
  return grid;
}

// P(L > Delta), P(Lbar > Delta) and beta(Delta) on the grid (Alg. alg: the_alg, last steps).
TdfCurve tdf_curve(std::span<const double> loss, std::span<const double> loss_bound, double alpha, double step) {
  constexpr const char* where = "tdf_curve";
  require_non_empty(loss, where, "loss");
  require_same_size(loss, loss_bound, where, "loss", "loss_bound");
  require_loss_values(loss, where, "loss");
  require_loss_values(loss_bound, where, "loss_bound");
  detail::require(alpha >= 0.0 && alpha < 1.0, where, fmt::format("alpha must be in [0, 1), got {}", alpha));

  std::vector<double> l_sorted(loss.begin(), loss.end());
  std::vector<double> lbar_sorted(loss_bound.begin(), loss_bound.end());
  std::sort(l_sorted.begin(), l_sorted.end());
  std::sort(lbar_sorted.begin(), lbar_sorted.end());
  const std::size_t n = l_sorted.size();

  TdfCurve c;
  c.delta = delta_grid(std::max(l_sorted.back(), lbar_sorted.back()), step);
  const std::size_t g = c.delta.size();
  c.ploss_tdf.resize(g);
  c.pbloss_tdf.resize(g);
  c.beta.resize(g);
  for (std::size_t k = 0; k < g; ++k) {
    c.ploss_tdf[k] = fraction(count_greater_sorted(l_sorted, c.delta[k]), n);
    c.pbloss_tdf[k] = fraction(count_greater_sorted(lbar_sorted, c.delta[k]), n);
    c.beta[k] = beta_bound(c.pbloss_tdf[k], alpha);
  }
  return c;
}

// Delta* = |sum_i gs_i / n - sum_i gs'_i / n|.
double delta_star(std::span<const double> g_simpl, std::span<const double> g_simpl_prime) {
  constexpr const char* where = "delta_star";
  require_non_empty(g_simpl, where, "g_simpl");
  require_same_size(g_simpl, g_simpl_prime, where, "g_simpl", "g_simpl_prime");
  require_finite(g_simpl, where, "g_simpl");
  require_finite(g_simpl_prime, where, "g_simpl_prime");
  return std::abs(mean(g_simpl) - mean(g_simpl_prime));
}

// #{i : l_i <= g_i <= u_i} / n.
double coverage(std::span<const double> g, std::span<const double> l, std::span<const double> u) {
  constexpr const char* where = "coverage";
  require_non_empty(g, where, "g");
  require_same_size(g, l, where, "g", "l");
  require_same_size(g, u, where, "g", "u");
  require_no_nan(g, where, "g");
  require_no_nan(l, where, "l");
  require_no_nan(u, where, "u");
  std::size_t count = 0;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (l[i] <= g[i] && g[i] <= u[i]) ++count;
  return fraction(count, g.size());
}

// #{i : Lbar_i >= L_i} / n (Theorem 1's event).
double fraction_bound_dominates(std::span<const double> loss, std::span<const double> loss_bound) {
  constexpr const char* where = "fraction_bound_dominates";
  require_non_empty(loss, where, "loss");
  require_same_size(loss, loss_bound, where, "loss", "loss_bound");
  require_no_nan(loss, where, "loss");
  require_no_nan(loss_bound, where, "loss_bound");
  std::size_t count = 0;
  for (std::size_t i = 0; i < loss.size(); ++i)
    if (loss_bound[i] >= loss[i]) ++count;
  return fraction(count, loss.size());
}

}  // namespace ploss
