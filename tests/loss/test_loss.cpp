// PLoss / PbLoss values, the empirical TDFs, beta and the summary statistics (docs/METHOD.md):
// hand-made tables, Theorem 1's pointwise core as a property test, and a brute-force check of
// the sorted / binary-search TDF curve.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/loss/loss.hpp"
#include "ploss/rng/stream.hpp"

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Runs f, expects ploss::Error, and returns its message.
template <class F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const ploss::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected ploss::Error";
  return {};
}

}  // namespace

TEST(PLossValue, HandTable) {
  struct Case {
    double g, gp, gs, gsp, expected;
    const char* why;
  };
  const Case cases[] = {
      {1.0, 3.0, 5.0, 4.0, 2.0, "simplified prefers pi, originals prefer pi': g' - g"},
      {3.0, 1.0, 5.0, 4.0, 0.0, "simplified and originals both prefer pi: consistent"},
      {5.0, 2.0, 1.0, 4.0, 3.0, "simplified prefers pi', originals prefer pi: g - g'"},
      {2.0, 5.0, 1.0, 4.0, 0.0, "simplified and originals both prefer pi': consistent"},
      {1.0, 9.0, 2.0, 2.0, 0.0, "tie of the simplified returns: 0"},
      {9.0, 1.0, -3.0, -3.0, 0.0, "tie of the simplified returns, other order: 0"},
      {4.0, 4.0, 5.0, 1.0, 0.0, "tie of the originals: clipped difference is 0"},
      {-7.5, -2.5, 0.1, 0.0, 5.0, "negative returns: g' - g"},
      {-kInf, 0.0, 1.0, 0.0, kInf, "infinite original gap is kept"},
  };
  for (const Case& c : cases)
    EXPECT_EQ(ploss::ploss_value(c.g, c.gp, c.gs, c.gsp), c.expected) << c.why;
}

TEST(PbLossValue, HandTable) {
  struct Case {
    double gs, l, u, gsp, lp, up, expected;
    const char* why;
  };
  const Case cases[] = {
      {5.0, 1.0, 2.0, 4.0, 3.0, 4.0, 3.0, "gs > gs': u' - l"},
      {5.0, 5.0, 6.0, 4.0, 1.0, 2.0, 0.0, "gs > gs', u' < l: clipped to 0 (certainly consistent)"},
      {5.0, 2.0, 3.0, 4.0, 1.0, 2.0, 0.0, "gs > gs', u' == l: 0"},
      {1.0, 2.0, 4.0, 3.0, 1.0, 8.0, 3.0, "gs < gs': u - l'"},
      {1.0, 0.0, 1.0, 3.0, 2.0, 8.0, 0.0, "gs < gs', u < l': clipped to 0"},
      {2.0, 0.0, 9.0, 2.0, -9.0, 9.0, 0.0, "tie of the simplified returns: 0"},
      {5.0, -kInf, 0.0, 4.0, 0.0, 1.0, kInf, "trivial lower bound: infinite bound on the loss"},
  };
  for (const Case& c : cases)
    EXPECT_EQ(ploss::pbloss_value(c.gs, c.l, c.u, c.gsp, c.lp, c.up), c.expected) << c.why;
}

// Theorem 1's pointwise core: whenever l <= g <= u and l' <= g' <= u', f_Lbar >= f_L; with
// degenerate bounds l = u = g, l' = u' = g' the two coincide.
TEST(PbLossValue, DominatesPLossWheneverBoundsHold) {
  ploss::rng::Stream s(1, ploss::rng::Purpose::kTest);
  int strictly_positive_losses = 0;
  for (int i = 0; i < 20000; ++i) {
    const double g = s.normal();
    const double gp = s.normal();
    // Simplified returns near the originals, sometimes tied, so every branch is exercised.
    const double gs = (i % 10 == 0) ? 0.5 : g + 0.7 * s.normal();
    const double gsp = (i % 10 == 0) ? 0.5 : gp + 0.7 * s.normal();
    // Bounds around the originals; every 7th case touches the original exactly.
    const double l = (i % 7 == 0) ? g : g - s.uniform(0.0, 2.0);
    const double u = (i % 7 == 1) ? g : g + s.uniform(0.0, 2.0);
    const double lp = (i % 7 == 2) ? gp : gp - s.uniform(0.0, 2.0);
    const double up = (i % 7 == 3) ? gp : gp + s.uniform(0.0, 2.0);
    const double loss = ploss::ploss_value(g, gp, gs, gsp);
    ASSERT_GE(loss, 0.0);
    if (loss > 0.0) ++strictly_positive_losses;
    ASSERT_GE(ploss::pbloss_value(gs, l, u, gsp, lp, up), loss) << "case " << i;
    ASSERT_EQ(ploss::pbloss_value(gs, g, g, gsp, gp, gp), loss) << "case " << i;
  }
  EXPECT_GT(strictly_positive_losses, 1000);  // the property was tested where it has content
}

TEST(TailFraction, StrictAndCounted) {
  const std::vector<double> x = {0.0, 1.0, 1.0, 2.0, 3.0};
  EXPECT_EQ(ploss::tail_fraction(x, -1.0), 1.0);
  EXPECT_EQ(ploss::tail_fraction(x, 0.0), 0.8);  // the 0 at delta is not counted
  EXPECT_EQ(ploss::tail_fraction(x, 1.0), 0.4);  // both ties at delta are not counted
  EXPECT_EQ(ploss::tail_fraction(x, 1.5), 0.4);
  EXPECT_EQ(ploss::tail_fraction(x, 3.0), 0.0);
  EXPECT_EQ(ploss::tail_fraction(x, kInf), 0.0);
  EXPECT_EQ(ploss::tail_fraction(std::vector<double>{kInf}, 1e308), 1.0);
}

TEST(BetaBound, FormulaClippingAndAlphaZero) {
  // alpha = 0.5: (1 - alpha)^2 = 0.25 and 2 alpha - alpha^2 = 0.75.
  EXPECT_DOUBLE_EQ(ploss::beta_bound(0.05, 0.5), 0.05 / 0.25 + 0.75);  // 0.95
  EXPECT_EQ(ploss::beta_bound(0.1, 0.5), 1.0);                          // 1.15 clipped to 1
  // alpha = 0.1: 0.81 and 0.19.
  EXPECT_NEAR(ploss::beta_bound(0.081, 0.1), 0.29, 1e-15);
  // alpha = 0.01 (the paper's value) at a TDF of 0.1.
  EXPECT_NEAR(ploss::beta_bound(0.1, 0.01), 0.1 / 0.9801 + 0.0199, 1e-15);
  // A zero PbLoss TDF still leaves the probability that a bound fails: 1 - (1 - alpha)^2.
  EXPECT_NEAR(ploss::beta_bound(0.0, 0.01), 0.0199, 1e-15);
  EXPECT_EQ(ploss::beta_bound(1.0, 0.01), 1.0);
  // alpha = 0: bounds hold surely and beta is the PbLoss TDF itself.
  for (const double t : {0.0, 0.125, 0.3, 0.999, 1.0}) EXPECT_EQ(ploss::beta_bound(t, 0.0), t);
  // beta is non-decreasing in the TDF and in alpha.
  EXPECT_LE(ploss::beta_bound(0.2, 0.01), ploss::beta_bound(0.3, 0.01));
  EXPECT_LE(ploss::beta_bound(0.2, 0.01), ploss::beta_bound(0.2, 0.05));
}

TEST(DeltaGrid, EndpointsAndMultiplication) {
  EXPECT_EQ(ploss::delta_grid(1.0, 0.25), (std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(ploss::delta_grid(0.9, 0.25), (std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(ploss::delta_grid(0.0, 0.1), (std::vector<double>{0.0}));
  EXPECT_EQ(ploss::delta_grid(1e-300, 0.1), (std::vector<double>{0.0, 0.1}));
  // Cases where max_value / step rounds the other way from k * step: the grid must still end at
  // the first point >= max_value. 0.9000000000000001 / 0.1 == 9 but 9 * 0.1 == 0.9 < it;
  // 0.30000000000000004 / 0.1 > 3 but 3 * 0.1 == 0.30000000000000004.
  for (const auto& [max_value, step] : {std::pair{0.9000000000000001, 0.1}, std::pair{0.30000000000000004, 0.1},
                                        std::pair{1.0, 0.001}, std::pair{4.2, 0.001}, std::pair{17.0, 0.003}}) {
    const std::vector<double> grid = ploss::delta_grid(max_value, step);
    ASSERT_GE(grid.size(), 2u);
    EXPECT_GE(grid.back(), max_value) << max_value << " / " << step;
    EXPECT_LT(grid[grid.size() - 2], max_value) << max_value << " / " << step;
    for (std::size_t k = 0; k < grid.size(); ++k)
      ASSERT_EQ(grid[k], static_cast<double>(k) * step) << "k = " << k << ", step " << step;
  }
  EXPECT_EQ(ploss::delta_grid(0.9000000000000001, 0.1).size(), 11u);
  EXPECT_EQ(ploss::delta_grid(0.30000000000000004, 0.1).size(), 4u);
  EXPECT_EQ(ploss::delta_grid(1.0, 0.001).size(), 1001u);
}

// Brute-force reference: TDFs by a linear count at each grid point.
TEST(TdfCurve, MatchesBruteForceAndIsMonotone) {
  ploss::rng::Stream s(7, ploss::rng::Purpose::kTest, {3});
  for (const std::size_t n : {1u, 2u, 17u, 500u}) {
    std::vector<double> loss(n), bound(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double z = s.normal();
      loss[i] = z > 0.5 ? z : 0.0;                                     // many exact zeros
      bound[i] = (i % 5 == 0) ? loss[i] : loss[i] + s.uniform(0.0, 1.5);  // Lbar >= L, some equal
    }
    if (n >= 17) bound[3] = 0.25;  // a value that lands exactly on a grid point of step 0.05
    for (const double alpha : {0.0, 0.01, 0.2}) {
      const double step = 0.05;
      const ploss::TdfCurve c = ploss::tdf_curve(loss, bound, alpha, step);
      double max_all = 0.0;
      for (std::size_t i = 0; i < n; ++i) max_all = std::max({max_all, loss[i], bound[i]});
      ASSERT_EQ(c.delta, ploss::delta_grid(max_all, step));
      ASSERT_EQ(c.ploss_tdf.size(), c.delta.size());
      ASSERT_EQ(c.pbloss_tdf.size(), c.delta.size());
      ASSERT_EQ(c.beta.size(), c.delta.size());
      for (std::size_t k = 0; k < c.delta.size(); ++k) {
        EXPECT_EQ(c.ploss_tdf[k], ploss::tail_fraction(loss, c.delta[k])) << "n " << n << " k " << k;
        EXPECT_EQ(c.pbloss_tdf[k], ploss::tail_fraction(bound, c.delta[k])) << "n " << n << " k " << k;
        EXPECT_EQ(c.beta[k], ploss::beta_bound(c.pbloss_tdf[k], alpha));
        // Theorem 3 on data whose bounds hold surely: P(L > Delta) <= P(Lbar > Delta) <= beta.
        EXPECT_LE(c.ploss_tdf[k], c.pbloss_tdf[k]);
        EXPECT_LE(c.pbloss_tdf[k], c.beta[k]);
        if (k > 0) {
          EXPECT_LE(c.ploss_tdf[k], c.ploss_tdf[k - 1]);
          EXPECT_LE(c.pbloss_tdf[k], c.pbloss_tdf[k - 1]);
          EXPECT_LE(c.beta[k], c.beta[k - 1]);
        }
      }
      EXPECT_EQ(c.delta.front(), 0.0);
      EXPECT_EQ(c.ploss_tdf.back(), 0.0);
      EXPECT_EQ(c.pbloss_tdf.back(), 0.0);
    }
  }
}

TEST(TdfCurve, AllZeroLossesGiveSinglePoint) {
  const std::vector<double> zeros(10, 0.0);
  const ploss::TdfCurve c = ploss::tdf_curve(zeros, zeros, 0.01, 0.001);
  EXPECT_EQ(c.delta, (std::vector<double>{0.0}));
  EXPECT_EQ(c.ploss_tdf, (std::vector<double>{0.0}));
  EXPECT_EQ(c.pbloss_tdf, (std::vector<double>{0.0}));
  ASSERT_EQ(c.beta.size(), 1u);
  EXPECT_NEAR(c.beta[0], 0.0199, 1e-15);  // absolute action consistency, up to the bounds' failures
}

TEST(Summaries, HandData) {
  // Delta* = |mean(gs) - mean(gs')| = |2 - 4|.
  EXPECT_DOUBLE_EQ(ploss::delta_star(std::vector<double>{1, 2, 3}, std::vector<double>{4, 4, 4}), 2.0);
  EXPECT_DOUBLE_EQ(ploss::delta_star(std::vector<double>{4, 4, 4}, std::vector<double>{1, 2, 3}), 2.0);
  EXPECT_EQ(ploss::delta_star(std::vector<double>{-1.5}, std::vector<double>{-1.5}), 0.0);
  // Coverage is inclusive at both ends: i0 inside, i1 at l == g == u, i2 below l, i3 below l.
  const std::vector<double> g = {1, 2, 3, 4}, l = {0, 2, 3.5, 5}, u = {2, 2, 4, 6};
  EXPECT_EQ(ploss::coverage(g, l, u), 0.5);
  EXPECT_EQ(ploss::coverage(std::vector<double>{7}, std::vector<double>{-kInf}, std::vector<double>{kInf}), 1.0);
  EXPECT_EQ(ploss::coverage(std::vector<double>{7}, std::vector<double>{0}, std::vector<double>{6.5}), 0.0);
  // Lbar >= L: ties count (0 >= 0, 3 >= 3), 1 >= 2 does not.
  EXPECT_EQ(ploss::fraction_bound_dominates(std::vector<double>{0, 1, 2, 3}, std::vector<double>{0, 2, 1, 3}), 0.75);
}

// Theorem 1 end to end: with bounds that each fail with probability alpha, independently,
// the measured fraction of Lbar >= L stays above (1 - alpha)^2 and the coverage near 1 - alpha.
TEST(Summaries, TheoremOneOnSimulatedBounds) {
  ploss::rng::Stream s(11, ploss::rng::Purpose::kTest);
  const double alpha = 0.1;
  const std::size_t n = 20000;
  std::vector<double> g(n), gp(n), l(n), u(n), lp(n), up(n), loss(n), bound(n);
  for (std::size_t i = 0; i < n; ++i) {
    g[i] = s.normal();
    gp[i] = s.normal();
    const double gs = g[i] + 0.5 * s.normal();
    const double gsp = gp[i] + 0.5 * s.normal();
    // Each bound interval misses its return with probability alpha (shifted wholly above it).
    const double w = s.uniform(0.1, 1.0), wp = s.uniform(0.1, 1.0);
    const double c = s.uniform() < alpha ? g[i] + 2.0 * w : g[i];
    const double cp = s.uniform() < alpha ? gp[i] + 2.0 * wp : gp[i];
    l[i] = c - w;
    u[i] = c + w;
    lp[i] = cp - wp;
    up[i] = cp + wp;
    loss[i] = ploss::ploss_value(g[i], gp[i], gs, gsp);
    bound[i] = ploss::pbloss_value(gs, l[i], u[i], gsp, lp[i], up[i]);
  }
  EXPECT_NEAR(ploss::coverage(g, l, u), 1.0 - alpha, 0.01);
  EXPECT_NEAR(ploss::coverage(gp, lp, up), 1.0 - alpha, 0.01);
  EXPECT_GE(ploss::fraction_bound_dominates(loss, bound), (1.0 - alpha) * (1.0 - alpha));
  // Theorem 3 at every grid point (a sample of 20000: allow its sampling error).
  const ploss::TdfCurve c = ploss::tdf_curve(loss, bound, alpha, 0.01);
  for (std::size_t k = 0; k < c.delta.size(); ++k) EXPECT_LE(c.ploss_tdf[k], c.beta[k] + 0.01) << c.delta[k];
}

TEST(LossErrors, BadInputThrows) {
  using ploss::Error;
  const std::vector<double> two = {1.0, 2.0}, three = {1.0, 2.0, 3.0}, empty;
  const std::vector<double> with_nan = {0.0, kNaN, 1.0};

  EXPECT_THROW(ploss::ploss_value(kNaN, 0, 1, 0), Error);
  EXPECT_THROW(ploss::ploss_value(0, 0, 1, kNaN), Error);  // a NaN would otherwise read as a tie
  EXPECT_THROW(ploss::ploss_value(kInf, kInf, 0, 1), Error);  // inf - inf
  EXPECT_THROW(ploss::pbloss_value(1, 0, 1, 0, kNaN, 1), Error);
  EXPECT_THROW(ploss::pbloss_value(1, kInf, 1, 0, 0, kInf), Error);  // u' - l = inf - inf

  EXPECT_THROW(ploss::tail_fraction(empty, 0.0), Error);
  EXPECT_THROW(ploss::tail_fraction(two, kNaN), Error);
  EXPECT_NE(error_message([&] { ploss::tail_fraction(with_nan, 0.0); }).find("samples[1]"), std::string::npos);

  EXPECT_THROW(ploss::beta_bound(0.5, 1.0), Error);
  EXPECT_THROW(ploss::beta_bound(0.5, -0.01), Error);
  EXPECT_THROW(ploss::beta_bound(0.5, kNaN), Error);
  EXPECT_THROW(ploss::beta_bound(1.5, 0.01), Error);
  EXPECT_THROW(ploss::beta_bound(-0.1, 0.01), Error);
  EXPECT_THROW(ploss::beta_bound(kNaN, 0.01), Error);

  EXPECT_THROW(ploss::delta_grid(1.0, 0.0), Error);
  EXPECT_THROW(ploss::delta_grid(1.0, -0.1), Error);
  EXPECT_THROW(ploss::delta_grid(1.0, kInf), Error);
  EXPECT_THROW(ploss::delta_grid(1.0, kNaN), Error);
  EXPECT_THROW(ploss::delta_grid(-1.0, 0.1), Error);
  EXPECT_THROW(ploss::delta_grid(kInf, 0.1), Error);
  EXPECT_THROW(ploss::delta_grid(kNaN, 0.1), Error);
  EXPECT_THROW(ploss::delta_grid(1.0, 1e-8), Error);      // 1e8 + 1 points
  EXPECT_THROW(ploss::delta_grid(1e300, 1e-300), Error);  // quotient overflows
  EXPECT_NO_THROW(ploss::delta_grid(9999999.0, 1.0));     // exactly 10,000,000 points
  EXPECT_THROW(ploss::delta_grid(10000000.0, 1.0), Error);

  EXPECT_THROW(ploss::tdf_curve(empty, empty, 0.01, 0.1), Error);
  EXPECT_THROW(ploss::tdf_curve(two, three, 0.01, 0.1), Error);
  EXPECT_THROW(ploss::tdf_curve(two, two, 1.0, 0.1), Error);
  EXPECT_THROW(ploss::tdf_curve(two, two, 0.01, 0.0), Error);
  EXPECT_THROW(ploss::tdf_curve(std::vector<double>{-1.0, 0.0}, two, 0.01, 0.1), Error);
  EXPECT_THROW(ploss::tdf_curve(two, std::vector<double>{0.0, kInf}, 0.01, 0.1), Error);
  EXPECT_NE(error_message([&] { ploss::tdf_curve(three, with_nan, 0.01, 0.1); }).find("loss_bound[1]"),
            std::string::npos);

  EXPECT_THROW(ploss::delta_star(empty, empty), Error);
  EXPECT_THROW(ploss::delta_star(two, three), Error);
  EXPECT_THROW(ploss::delta_star(three, with_nan), Error);

  EXPECT_THROW(ploss::coverage(empty, empty, empty), Error);
  EXPECT_THROW(ploss::coverage(two, two, three), Error);
  EXPECT_THROW(ploss::coverage(three, two, three), Error);
  const std::string m = error_message([&] { ploss::coverage(with_nan, three, three); });
  EXPECT_NE(m.find("coverage"), std::string::npos);
  EXPECT_NE(m.find("g[1]"), std::string::npos);

  EXPECT_THROW(ploss::fraction_bound_dominates(empty, empty), Error);
  EXPECT_THROW(ploss::fraction_bound_dominates(three, two), Error);
  EXPECT_NE(error_message([&] { ploss::fraction_bound_dominates(with_nan, three); }).find("loss[1]"),
            std::string::npos);
}
