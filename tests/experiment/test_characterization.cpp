// Algorithm 1 end to end on the toy and beacon scenarios: the paper's guarantees hold
// empirically (coverage, Theorem 1, Theorem 3), probability-one bounds contain every return,
// and the samples do not depend on the thread count.
#include <gtest/gtest.h>

#include <cmath>

#include "ploss/bounds/entropy_analytic.hpp"
#include "ploss/core/error.hpp"
#include "ploss/experiment/characterization.hpp"
#include "ploss/config/scenarios.hpp"
#include "ploss/reward/particle_entropy.hpp"

namespace {
using namespace ploss;

Scenario toy(SimplificationOperator op, BoundKind kind) {
  Scenario s = toy_scenario();  // N = 500, 500 pairs, L = 3
  s.params.simplification.op = op;
  s.params.simplification.n = {250, 100};  // "large n"
  s.params.simplification.repetitions = 30;
  s.params.bounds.kind = kind;
  s.params.seed = 11;
  return s;
}

// 3 binomial standard deviations of an empirical fraction of P pairs around p.
double binomial_tol(double p, int pairs) { return 3.0 * std::sqrt(p * (1 - p) / pairs); }

void check_theorems(const Characterization& c) {
  const double a = c.alpha;
  for (const auto& lv : c.levels) {
    // Coverage P(l <= g <= u) >= 1 - alpha (asymptotically): within a binomial tolerance.
    EXPECT_GE(lv.coverage, 1 - a - binomial_tol(a, c.pairs)) << "n " << lv.n;
    EXPECT_GE(lv.coverage_prime, 1 - a - binomial_tol(a, c.pairs)) << "n " << lv.n;
    // Theorem 1: P(Lbar >= L) >= (1 - alpha)^2.
    const double t1 = (1 - a) * (1 - a);
    EXPECT_GE(lv.bound_dominates, t1 - binomial_tol(1 - t1, c.pairs)) << "n " << lv.n;
    // Theorem 3: P(L > Delta) <= beta(Delta) on the whole grid (tolerance: 3 binomial sd of the
    // estimated TDF, at least one pair's worth).
    for (std::size_t k = 0; k < lv.tdf.delta.size(); ++k) {
      const double p = lv.tdf.ploss_tdf[k];
      EXPECT_LE(p, lv.tdf.beta[k] + std::max(binomial_tol(p, c.pairs), 1.0 / c.pairs)) << "n " << lv.n << " delta " << lv.tdf.delta[k];
    }
    EXPECT_GT(lv.ploss_tdf_zero, 0.0) << "the test needs action inconsistencies to be meaningful";
  }
}
}  // namespace

TEST(Characterization, ToySimplificationATheoremsHold) {
  const auto s = toy(SimplificationOperator::kA, BoundKind::kClt);
  const auto c = characterize(s.problem, s.pi, s.pi_prime, s.params);
  EXPECT_EQ(c.pairs, 500);
  EXPECT_NEAR(c.z, 2.5758293035489004, 1e-12);
  check_theorems(c);
}

TEST(Characterization, ToySimplificationBTheoremsHold) {
  const auto s = toy(SimplificationOperator::kB, BoundKind::kClt);
  const auto c = characterize(s.problem, s.pi, s.pi_prime, s.params);
  EXPECT_DOUBLE_EQ(c.kappa, 2.0);
  check_theorems(c);
}

// Probability-one bounds (eq: toy_stochbounds_with_prob1): l <= g <= u on every history, alpha = 0.
TEST(Characterization, MinMaxBoundsContainEveryToyReturn) {
  for (auto op : {SimplificationOperator::kA, SimplificationOperator::kB}) {
    const auto s = toy(op, BoundKind::kMinMax);
    const auto c = characterize(s.problem, s.pi, s.pi_prime, s.params);
    EXPECT_EQ(c.alpha, 0.0);
    for (const auto& lv : c.levels) {
      for (const auto& p : lv.pairs) {
        EXPECT_LE(p.l, p.g);
        EXPECT_GE(p.u, p.g);
        EXPECT_LE(p.l_prime, p.g_prime);
        EXPECT_GE(p.u_prime, p.g_prime);
        EXPECT_GE(p.loss_bound, p.loss);  // Theorem 1 pointwise when the bounds hold
      }
      EXPECT_EQ(lv.coverage, 1.0);
    }
  }
}

// entropy_analytic: H_low <= H <= H_up on every belief of a beacon tree, for several n, and
// equal to H at n = N; so the return bounds contain every original return.
TEST(Characterization, AnalyticEntropyBoundsOnEveryBeaconBelief) {
  Scenario s = beacon_scenario1();
  s.params.particles = 120;
  s.params.tree.root_observations = 6;
  s.params.tree.horizon = 12;
  const int N = s.params.particles;
  rng::Stream ps(s.params.seed, rng::Purpose::kPrior);
  const auto root = ParticleBelief::sample(s.problem.prior, N, ps);
  const EntropyBoundParams ebp{*s.problem.transition.max_log_pdf(), *s.problem.observation.max_log_pdf()};
  int checked = 0;
  auto visit = [&](const TreeLevel& level) {
    for (int p = 0; p < 2; ++p) {
      const auto& steps = *level.steps[static_cast<std::size_t>(p)];
      for (std::size_t k = 0; k < steps.size(); ++k) {
        const double H = particle_entropy(steps[k], s.problem.transition);
        for (int n : {5, 30, 119, N}) {
          const auto idx = subsample_indices(N, n, 3, p, static_cast<int>(k), 0);
          const auto b = entropy_bounds(steps[k], idx, s.problem.transition, ebp);
          EXPECT_LE(b.lower, H + 1e-9 * std::fabs(H));
          EXPECT_GE(b.upper, H - 1e-9 * std::fabs(H));
          if (n == N) {
            EXPECT_NEAR(b.lower, H, 1e-9 * (1 + std::fabs(H)));
            EXPECT_NEAR(b.upper, H, 1e-9 * (1 + std::fabs(H)));
          }
          ++checked;
        }
      }
    }
  };
  build_coupled_trees(s.problem, s.pi, s.pi_prime, root, s.params.tree, s.params.seed, visit);
  EXPECT_EQ(checked, 2 * 12 * 6 * 4);

  s.params.simplification.n = {30, 60};
  s.params.simplification.repetitions = 4;
  s.params.bounds.kind = BoundKind::kEntropyAnalytic;
  const auto c = characterize(s.problem, s.pi, s.pi_prime, s.params);
  for (const auto& lv : c.levels) {
    for (const auto& p : lv.pairs) {
      EXPECT_LE(p.l, p.g);
      EXPECT_GE(p.u, p.g);
      EXPECT_LE(p.l_prime, p.g_prime);
      EXPECT_GE(p.u_prime, p.g_prime);
    }
  }
}

TEST(Characterization, SameSamplesForOneAndTwoThreads) {
  for (auto op : {SimplificationOperator::kA, SimplificationOperator::kB}) {
    Scenario s = beacon_scenario1();
    s.params.particles = 150;
    s.params.tree.root_observations = 12;
    s.params.simplification.op = op;
    s.params.simplification.n = {40, 20};
    s.params.simplification.repetitions = 4;
    s.params.threads = 1;
    const auto c1 = characterize(s.problem, s.pi, s.pi_prime, s.params);
    s.params.threads = 2;
    const auto c2 = characterize(s.problem, s.pi, s.pi_prime, s.params);
    ASSERT_EQ(c1.levels.size(), c2.levels.size());
    for (std::size_t k = 0; k < c1.levels.size(); ++k) {
      for (std::size_t i = 0; i < c1.levels[k].pairs.size(); ++i) {
        const auto& a = c1.levels[k].pairs[i];
        const auto& b = c2.levels[k].pairs[i];
        EXPECT_EQ(a.g, b.g);
        EXPECT_EQ(a.g_simpl_prime, b.g_simpl_prime);
        EXPECT_EQ(a.se, b.se);
        EXPECT_EQ(a.u_prime, b.u_prime);
        EXPECT_EQ(a.loss, b.loss);
        EXPECT_EQ(a.loss_bound, b.loss_bound);
        // The original returns are computed once: the same at every n.
        EXPECT_EQ(a.g, c1.levels[0].pairs[i].g);
      }
      EXPECT_EQ(c1.levels[k].tdf.beta, c2.levels[k].tdf.beta);
    }
  }
}

TEST(Characterization, RejectsBadParametersAndMismatchedBounds) {
  Scenario s = toy_scenario();
  s.params.simplification.n = {600};  // > N
  EXPECT_THROW(characterize(s.problem, s.pi, s.pi_prime, s.params), Error);
  s = toy_scenario();
  s.params.bounds.kind = BoundKind::kEntropyAnalytic;  // the toy's reward is the mean
  EXPECT_THROW(characterize(s.problem, s.pi, s.pi_prime, s.params), Error);
  s = beacon_scenario1();
  s.params.bounds.kind = BoundKind::kMinMax;  // minmax bounds the mean reward only
  EXPECT_THROW(characterize(s.problem, s.pi, s.pi_prime, s.params), Error);
  s = toy_scenario();
  s.params.delta_step = 0;
  EXPECT_THROW(characterize(s.problem, s.pi, s.pi_prime, s.params), Error);
}
