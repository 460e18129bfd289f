#pragma once
// PLoss, PbLoss and their online characterization (docs/METHOD.md).
//
// The loss L = f_L(g, g', gs, gs') (eq:plossExpr) is what a simplification costs on one sampled
// realization: the gap between the original returns when the simplified returns rank the two
// policies the other way round, and 0 when the ranking is preserved (action consistency). It
// needs the original returns, so it is for offline validation only. Its online stand-in
// Lbar = f_Lbar(gs, l, u, gs', l', u') (eq:pblossExpr) replaces the original returns by bounds
// l <= g <= u, l' <= g' <= u', so that Lbar >= L wherever the bounds hold (Theorem 1).
//
// The characterization works on the empirical tail distribution functions P(L > Delta) and
// P(Lbar > Delta) over a grid of Delta, and turns the latter into beta(Delta), an upper bound on
// the PLoss TDF that holds when each bound holds with probability at least 1 - alpha (theorem
// "Upper and Lower bounds"). Everything here is a plain function of sample vectors: no state,
// no randomness, same bits for the same inputs.
//
// Misuse (mismatched or empty inputs, NaN samples, out-of-range alpha or step) throws
// ploss::Error naming the function, the argument and, for samples, the index. A NaN is refused
// wherever it would otherwise fall silently out of a comparison and skew a fraction.
#include <cstddef>
#include <span>
#include <vector>

namespace ploss {

// f_L (eq:plossExpr): max(g' - g, 0) if gs > gs'; max(g - g', 0) if gs < gs'; 0 on a tie.
// Throws on a NaN argument or on an undefined difference (inf - inf).
double ploss_value(double g, double g_prime, double g_simpl, double g_simpl_prime);

// f_Lbar (eq:pblossExpr): max(u' - l, 0) if gs > gs'; max(u - l', 0) if gs < gs'; 0 on a tie.
// Throws on a NaN argument or on an undefined difference (inf - inf).
double pbloss_value(double g_simpl, double l, double u, double g_simpl_prime, double l_prime, double u_prime);

// Empirical tail distribution function P(X > delta) = #{x_i > delta} / size (strict: samples
// equal to delta are not counted). Non-empty samples, no NaN, delta not NaN.
double tail_fraction(std::span<const double> samples, double delta);

// beta(Delta) = min(1, P(Lbar > Delta) / (1 - alpha)^2 + 2 alpha - alpha^2) (theorem "Upper and
// Lower bounds"). pbloss_tdf in [0, 1]; alpha in [0, 1) (alpha = 0: bounds that hold with
// probability one, and then beta = the PbLoss TDF).
double beta_bound(double pbloss_tdf, double alpha);

// Largest number of points delta_grid will produce.
inline constexpr std::size_t kMaxDeltaGridPoints = 10'000'000;

// The Delta grid 0, step, 2 step, ..., up to the first point >= max_value (at least {0}).
// step > 0 and finite; max_value >= 0 and finite. Points are k * step, computed by
// multiplication so that rounding does not accumulate along the grid. Throws if the grid would
// have more than kMaxDeltaGridPoints points.
std::vector<double> delta_grid(double max_value, double step);

struct TdfCurve {
  std::vector<double> delta;       // grid points
  std::vector<double> ploss_tdf;   // P(L > delta)
  std::vector<double> pbloss_tdf;  // P(Lbar > delta)
  std::vector<double> beta;        // beta(delta)
};

// TDFs of L and Lbar and beta on delta_grid(max(max L, max Lbar), step). `loss` (L) and
// `loss_bound` (Lbar) have the same size >= 1 and hold finite values >= 0 (losses are clipped
// at 0 by construction). Sorts a copy of each once and counts by binary search per grid point:
// O((P + G) log P) for P pairs and G grid points. Both TDFs are 0 at the last grid point.
TdfCurve tdf_curve(std::span<const double> loss, std::span<const double> loss_bound, double alpha, double step);

// Delta* = |mean(gs) - mean(gs')| over the pairs (the paper's breve Delta^*): the typical gap
// between the simplified returns, a natural scale at which to read the TDFs.
double delta_star(std::span<const double> g_simpl, std::span<const double> g_simpl_prime);

// Coverage: fraction of i with l_i <= g_i <= u_i (should be >= 1 - alpha: docs/METHOD.md, "What must hold").
double coverage(std::span<const double> g, std::span<const double> l, std::span<const double> u);

// Fraction of pairs with Lbar_i >= L_i (Theorem 1: P(Lbar >= L) >= (1 - alpha)^2).
double fraction_bound_dominates(std::span<const double> loss, std::span<const double> loss_bound);

}  // namespace ploss
