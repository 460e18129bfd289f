// Decisions among K candidates with a chosen guarantee: the union-bound rule on hand-made
// samples, CVaR against a direct computation, acceptance at the first level that meets the
// risk, the fall-back to N, and the guarantee checked offline.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ploss/core/error.hpp"
#include "ploss/experiment/decision.hpp"
#include "support/decision_fixtures.hpp"
#include "ploss/config/scenarios.hpp"
#include "ploss/loss/loss.hpp"

namespace {
using namespace ploss;

// toy(), dives(), params_of(): the tests below are of the paper's rule (params_of's default).
using namespace ploss::test;
}  // namespace

// Three candidates, two histories, hand-made simplified returns and bounds. Candidate 1 has the
// best mean (objective). Lbar against 0: history 0: gs_1 > gs_0 so max(u_0 - l_1, 0) = 0.5;
// history 1: max(5 - 6, 0) = 0. Against 2: history 0: max(3.5 - 4, 0) = 0; history 1:
// max(7 - 6, 0) = 1. With Delta = 0.25: P(Lbar > Delta) = 0.5 for both alternatives.
TEST(DecisionRule, UnionBoundOnHandMadeSamples) {
  LevelSamples s = hand_made_samples();
  const double alpha = 0.01, delta = 0.25;
  const auto d = decide_level(s, Projection::kExpectation, 0.1, delta, 0.5, alpha);
  EXPECT_EQ(d.chosen, 1);
  EXPECT_DOUBLE_EQ(d.objective[1], 6.0);
  EXPECT_DOUBLE_EQ(d.pbloss_tdf[0], 0.5);
  EXPECT_DOUBLE_EQ(d.pbloss_tdf[2], 0.5);
  EXPECT_DOUBLE_EQ(d.beta[1], 0.0);
  const double b = beta_bound(0.5, alpha);  // 0.5 / 0.99^2 + 2 alpha - alpha^2 = 0.5301...
  EXPECT_DOUBLE_EQ(d.beta[0], b);
  EXPECT_DOUBLE_EQ(d.beta_union, 2 * b);
  EXPECT_FALSE(d.accepted);  // 1.06 > 0.5
  const auto loose = decide_level(s, Projection::kExpectation, 0.1, 1.0, 0.5, alpha);  // Delta = 1: no Lbar > 1
  EXPECT_DOUBLE_EQ(loose.beta_union, 2 * beta_bound(0.0, alpha));
  EXPECT_TRUE(loose.accepted);
  // A tie in the objectives goes to the lowest index.
  LevelSamples tie = s;
  tie.g_simpl[0] = tie.g_simpl[1];
  EXPECT_EQ(decide_level(tie, Projection::kExpectation, 0.1, delta, 0.5, alpha).chosen, 0);
}

TEST(DecisionRule, CvarAgainstADirectComputation) {
  rng::Stream s(3, rng::Purpose::kTest);
  std::vector<double> v(1000);
  for (auto& x : v) x = s.normal() * 2 + 1;
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  for (double q : {0.05, 0.1, 0.333, 1.0}) {
    const auto k = static_cast<std::size_t>(std::ceil(q * 1000 - 1e-9));
    double direct = 0;
    for (std::size_t i = 0; i < k; ++i) direct += sorted[i];
    direct /= static_cast<double>(k);
    EXPECT_NEAR(project(v, Projection::kCvar, q), direct, 1e-12) << "q " << q;
  }
  double mean = 0;
  for (double x : v) mean += x / 1000;
  EXPECT_NEAR(project(v, Projection::kExpectation, 0.1), mean, 1e-12);
  EXPECT_NEAR(project(v, Projection::kCvar, 1.0), mean, 1e-12);  // CVaR_1 is the mean
  EXPECT_LT(project(v, Projection::kCvar, 0.1), mean);            // the worst tail is below it
  EXPECT_THROW(project(v, Projection::kCvar, 0.0), Error);
}

// The ladder stops at the first level whose union bound meets the risk: the levels before it
// fail, none after it is tried. Toy dives of 1.0 and 0.9 m per step (Delta* ~ 0.6): beta(0.6)
// falls with n, so small levels fail and a larger one meets risk 0.5.
TEST(Decision, AcceptsAtTheFirstLevelThatMeetsTheRisk) {
  const Scenario s = toy();
  DecisionParams p = params_of(s);
  p.levels = {10, 25, 100, 200};
  p.delta = 0.6;
  p.risk = 0.5;
  const auto d = decide(s.problem, dives({-1.0, -0.9}), p);
  ASSERT_TRUE(d.guaranteed);
  ASSERT_FALSE(d.levels.empty());
  for (std::size_t k = 0; k + 1 < d.levels.size(); ++k) EXPECT_GT(d.levels[k].beta_union, p.risk);
  EXPECT_LE(d.levels.back().beta_union, p.risk);
  EXPECT_EQ(d.n, d.levels.back().n);
  EXPECT_EQ(d.chosen, 0);  // diving faster is better (reward = depth)
  EXPECT_GT(d.levels.size(), 1u) << "the test wants a ladder that is climbed";
  EXPECT_LT(d.levels.size(), 4u);
}

// No level meets an impossible risk: the decision falls back to all N particles and says so.
TEST(Decision, FallsBackToAllParticles) {
  const Scenario s = toy();
  DecisionParams p = params_of(s);
  p.levels = {25, 50};
  p.delta = 0.0;
  p.risk = 0.01;  // below 2 alpha - alpha^2: no beta can meet it
  const auto d = decide(s.problem, dives({-1.0, -0.9, -0.5}), p);
  EXPECT_FALSE(d.guaranteed);
  EXPECT_EQ(d.n, s.params.particles);
  ASSERT_EQ(d.levels.size(), 3u);  // the two levels, then the fall-back's stage
  EXPECT_EQ(d.levels.back().n, s.params.particles);
  EXPECT_EQ(d.chosen, 0);  // decided on the original returns
  EXPECT_TRUE(d.time_full_measured);
}

// --validate: whenever the decision claims the guarantee, the actual probability of losing more
// than Delta against some alternative (offline, with the original returns) is at most risk,
// within 3 binomial standard deviations over the pairs.
TEST(Decision, GuaranteeHoldsInValidation) {
  const Scenario s = toy();
  int claimed = 0;
  for (double delta : {0.3, 0.6, 1.0}) {
    DecisionParams p = params_of(s);
    p.levels = {25, 100, 200};
    p.delta = delta;
    p.risk = 0.5;
    p.validate = true;
    p.projection = Projection::kCvar;
    p.cvar_level = 0.5;
    const auto d = decide(s.problem, dives({-1.0, -0.9, -0.7, -0.5}), p);
    ASSERT_TRUE(d.validated);
    EXPECT_EQ(d.original_objectives.size(), 4u);
    if (d.guaranteed) {
      ++claimed;
      const double pairs = s.params.tree.root_observations;
      EXPECT_LE(d.actual_loss_tdf_union, p.risk + 3 * std::sqrt(p.risk * (1 - p.risk) / pairs)) << "delta " << delta;
    }
    EXPECT_GT(d.time_full_estimate_s, 0.0);
  }
  EXPECT_GT(claimed, 0) << "no decision claimed the guarantee: the check above never ran";
}

TEST(Decision, RejectsBadParameters) {
  const Scenario s = toy();
  DecisionParams p = params_of(s);
  p.levels = {50, 25};  // not increasing
  EXPECT_THROW(decide(s.problem, dives({-1.0, -0.9}), p), Error);
  p.levels = {25};
  p.risk = 1.0;
  EXPECT_THROW(decide(s.problem, dives({-1.0, -0.9}), p), Error);
  p.risk = 0.1;
  EXPECT_THROW(decide(s.problem, dives({-1.0}), p), Error);  // one candidate
  p.delta = -1;
  EXPECT_THROW(decide(s.problem, dives({-1.0, -0.9}), p), Error);
}
