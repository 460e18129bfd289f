// decision.guarantee = "elimination" (racing) and the cost-aware ladder of "paper": the pure rules
// on hand-made samples (certified margins, one level of the race, the exact last stage, the
// narrowed bounds), then the modes end to end on the toy scenario with the guarantee checked
// offline over several seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ploss/config/scenarios.hpp"
#include "ploss/experiment/decision.hpp"
#include "ploss/experiment/elimination.hpp"
#include "support/decision_fixtures.hpp"
#include "ploss/loss/loss.hpp"

namespace {
using namespace ploss;

using namespace ploss::test;  // toy(), dives(), params_of()
}  // namespace

// Dbar = {0, 0.5, 1, 2} (four histories), alpha = 0: beta = P(Dbar > delta). Share 0.25 allows
// one history above delta: the smallest such delta is the second largest sample, 1. Share 0 needs
// delta = 2 (the largest); a share below 2 alpha - alpha^2 can never be met.
TEST(EliminationRule, CertifiedMarginIsTheSmallestDeltaThatMeetsTheShare) {
  const std::vector<double> dbar = {0.0, 2.0, 0.5, 1.0};
  EXPECT_DOUBLE_EQ(certified_margin(dbar, 0.25, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(certified_margin(dbar, 0.5, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(certified_margin(dbar, 0.0, 0.0), 2.0);
  EXPECT_DOUBLE_EQ(certified_margin(dbar, 1.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(certified_margin(dbar, 0.01, 0.01), -1.0);  // 2 alpha - alpha^2 = 0.0199 > 0.01
  // With alpha: beta = tdf / (1 - alpha)^2 + 2 alpha - alpha^2; share 0.3 allows tdf <= 0.27...: one history.
  const double d = certified_margin(dbar, 0.3, 0.01);
  EXPECT_DOUBLE_EQ(d, 1.0);
  EXPECT_LE(beta_bound(tail_fraction(dbar, d), 0.01), 0.3);
}

// Three candidates, two histories. Candidate 1 is best (mean 6). Against 0: Dbar = (u_0 - l_1)+ =
// (4.5 - 4, 5 - 6)+ = {0.5, 0}; against 2: (3.5 - 4, 7 - 6)+ = {0, 1}. With budget 0.75 and
// alpha = 0: 0 has P(Dbar_10 > 0.75) = 0 and is dropped whatever the share; 2 has P = 0.5, dropped
// with share 0.5, kept with share 0.25.
TEST(EliminationRule, OneLevelDropsWhatIsCertifiedAndCarriesTheMargins) {
  LevelSamples s = hand_made_samples();
  const std::vector<int> all = {0, 1, 2};
  const auto e = eliminate_level(s, all, {0, 0, 0}, 0.75, 0.25, 0.0, Projection::kExpectation, 0.1);
  EXPECT_EQ(e.level.chosen, 1);
  EXPECT_EQ(e.eliminated, std::vector<int>({0}));
  EXPECT_EQ(e.level.in_play, std::vector<int>({1, 2}));
  EXPECT_DOUBLE_EQ(e.margin[0], 0.75);
  EXPECT_DOUBLE_EQ(e.acc[1], 0.75);  // the chain 0 -> 1 has spent 0.75 of Delta
  EXPECT_DOUBLE_EQ(e.level.pbloss_tdf[2], 0.5);
  EXPECT_DOUBLE_EQ(e.level.beta_union, 0.0);
  EXPECT_FALSE(e.level.accepted);
  const auto wide = eliminate_level(s, all, {0, 0, 0}, 0.75, 0.5, 0.0, Projection::kExpectation, 0.1);
  EXPECT_EQ(wide.eliminated, std::vector<int>({0, 2}));
  EXPECT_DOUBLE_EQ(wide.level.beta_union, 0.5);
  EXPECT_TRUE(wide.level.accepted);
  // A candidate whose chains already spent more than the budget cannot be dropped.
  const auto spent = eliminate_level(s, all, {0.8, 0, 0}, 0.75, 0.25, 0.0, Projection::kExpectation, 0.1);
  EXPECT_TRUE(spent.eliminated.empty());
  // Out of play: not read (2's rows may be anything), the race is among {0, 1}.
  LevelSamples part = s;
  part.g_simpl[2] = part.lower[2] = part.upper[2] = {1e9, 1e9};
  const auto two = eliminate_level(part, {0, 1}, {0, 0, 0}, 0.75, 0.25, 0.0, Projection::kExpectation, 0.1);
  EXPECT_EQ(two.level.chosen, 1);
  EXPECT_EQ(two.level.in_play, std::vector<int>({1}));
  EXPECT_TRUE(two.level.accepted);
}

// The exact last stage: S = {0, 2}, returns of 0 = {1, 3, 2}, of 2 = {2, 1, 1} (means 2 and 4/3):
// c = 0; 2 beats 0 by 1 on history 0. Delta = 1.5, acc[2] = 0: no history above 1.5; acc[2] = 1:
// history 0 above 0.5.
TEST(EliminationRule, FinalUnionIsExactOnTheContested) {
  const std::vector<std::vector<double>> g = {{1, 3, 2}, {}, {2, 1, 1}};
  int c = -1;
  EXPECT_DOUBLE_EQ(final_union(g, {0, 2}, {0, 0, 0}, 1.5, Projection::kExpectation, 0.1, &c), 0.0);
  EXPECT_EQ(c, 0);
  EXPECT_DOUBLE_EQ(final_union(g, {0, 2}, {0, 0, 1.0}, 1.5, Projection::kExpectation, 0.1, &c), 1.0 / 3);
  EXPECT_DOUBLE_EQ(final_union(g, {2}, {0, 0, 0}, 1.5, Projection::kExpectation, 0.1, &c), 0.0);
  EXPECT_EQ(c, 2);
}

// paper's prediction of a higher level: the half-widths shrink as 1 / sqrt(factor) around the
// sample, the samples stay.
TEST(PaperRule, NarrowedBoundsShrinkAsTheSquareRoot) {
  LevelSamples s;
  s.g_simpl = {{1.0}, {2.0}};
  s.lower = {{0.0}, {1.5}};
  s.upper = {{3.0}, {2.5}};
  const auto n = narrowed(s, 4.0);
  EXPECT_DOUBLE_EQ(n.g_simpl[0][0], 1.0);
  EXPECT_DOUBLE_EQ(n.lower[0][0], 0.5);
  EXPECT_DOUBLE_EQ(n.upper[0][0], 2.0);
  EXPECT_DOUBLE_EQ(n.lower[1][0], 1.75);
  EXPECT_DOUBLE_EQ(n.upper[1][0], 2.25);
}

// paper: when (K - 1)(2 alpha - alpha^2) > risk no level can be accepted: every level is skipped
// (not computed) and the decision goes straight to N, saying why.
TEST(PaperRule, SkipsEveryLevelWhenTheUnionsFloorExceedsTheRisk) {
  const Scenario s = toy();
  DecisionParams p = params_of(s, DecisionGuarantee::kPaper);
  p.levels = {25, 50};
  p.risk = 0.05;  // 3 x 0.0199 = 0.0597 > 0.05
  const auto d = decide(s.problem, dives({-1.0, -0.9, -0.7, -0.5}), p);
  EXPECT_FALSE(d.guaranteed);
  ASSERT_EQ(d.levels.size(), 3u);
  EXPECT_TRUE(d.levels[0].skipped);
  EXPECT_TRUE(d.levels[1].skipped);
  EXPECT_DOUBLE_EQ(d.levels[0].time_s, 0.0);
  EXPECT_NE(d.statement.find("2 alpha - alpha^2"), std::string::npos) << d.statement;
  EXPECT_EQ(d.chosen, 0);
}

// paper: every level that runs has a predicted cost, and the prediction is of the right order
// (within a factor 20 of the measured time: the unit costs are learnt in this run).
TEST(PaperRule, PredictsEachLevelsCost) {
  const Scenario s = toy();
  DecisionParams p = params_of(s, DecisionGuarantee::kPaper);
  p.levels = {10, 25, 100, 200};
  p.delta = 0.6;
  p.risk = 0.5;
  const auto d = decide(s.problem, dives({-1.0, -0.9}), p);
  int ran = 0;
  for (const auto& l : d.levels) {
    if (l.skipped || l.n == p.particles) continue;
    ++ran;
    EXPECT_GT(l.predicted_time_s, 0.0) << l.stage;
    if (l.time_s > 0.02) {  // below that the clock's noise dominates
      EXPECT_LT(l.predicted_time_s, 20 * l.time_s) << l.stage;
      EXPECT_GT(l.predicted_time_s, l.time_s / 20) << l.stage;
    }
  }
  EXPECT_GT(ran, 0);
}

// elimination on the toy: four dives (deeper is better, reward = depth). Over five seeds and two
// Delta, whenever the decision claims the guarantee, the realized frequency of histories on which
// the chosen plan's N-particle return is below some alternative's by more than Delta is at most
// risk + 3 binomial standard deviations over the P = 400 histories (sqrt(risk (1 - risk) / P)).
// The candidates still in play only shrink, and the choice is that of N particles.
TEST(Elimination, GuaranteeHoldsInValidationOverSeeds) {
  const Scenario s = toy();
  int claimed = 0, same = 0, runs = 0;
  for (std::uint64_t seed : {1, 2, 3, 4, 5})
    for (double delta : {0.4, 1.0}) {
      DecisionParams p = params_of(s, DecisionGuarantee::kElimination);
      p.seed = seed;
      p.levels = {25, 100, 200};
      p.delta = delta;
      p.risk = 0.3;
      p.validate = true;
      const auto d = decide(s.problem, dives({-1.0, -0.9, -0.7, -0.5}), p);
      ASSERT_TRUE(d.validated);
      ++runs;
      same += d.chosen == d.original_best;
      std::size_t before = 4;
      for (const auto& l : d.levels) {
        if (l.skipped) continue;
        EXPECT_LE(l.in_play.size(), before) << l.stage;
        before = l.in_play.size();
      }
      if (d.guaranteed) {
        ++claimed;
        const double P = s.params.tree.root_observations;
        EXPECT_LE(d.actual_loss_tdf_union, p.risk + 3 * std::sqrt(p.risk * (1 - p.risk) / P))
            << "seed " << seed << " delta " << delta << ": " << d.statement;
        EXPECT_TRUE(d.guarantee_held) << d.statement;
        EXPECT_LE(d.beta_union, p.risk);
      }
    }
  EXPECT_GT(claimed, 0) << "no decision claimed the guarantee: the check above never ran";
  EXPECT_GE(same, runs - 1) << "the race should choose what N particles choose";
}

// elimination's levels after the first evaluate only the candidates still in play: a candidate
// dropped early has no objective at later levels, and the last stage (N) is on the contested ones.
TEST(Elimination, LaterLevelsEvaluateOnlyTheContested) {
  const Scenario s = toy();
  DecisionParams p = params_of(s, DecisionGuarantee::kElimination);
  p.levels = {25, 100, 200};
  p.delta = 1.0;
  p.risk = 0.3;
  const auto d = decide(s.problem, dives({-1.0, -0.9, -0.7, -0.2}), p);
  ASSERT_FALSE(d.levels.empty());
  const auto& first = d.levels.front();
  ASSERT_FALSE(first.skipped);
  EXPECT_LT(first.in_play.size(), 4u) << "the shallow dive -0.2 should be dropped at once: " << first.stage;
  for (std::size_t j = 1; j < d.levels.size(); ++j) {
    const auto& l = d.levels[j];
    if (l.skipped) continue;
    const auto& before = d.levels[j - 1].in_play;
    for (int k = 0; k < 4; ++k) {
      if (std::find(before.begin(), before.end(), k) != before.end()) continue;
      EXPECT_EQ(l.objective[static_cast<std::size_t>(k)], 0.0) << "candidate " << k << " at " << l.stage;
    }
  }
}

// Cost-aware (the default): no level after the first runs when it was predicted to cost more
// than the whole N evaluation (each skipped level says why), on the toy whose N evaluation is
// cheap; the decision is still made (by a level, or by N).
TEST(PaperRule, CostAwareSkipsLevelsDearerThanN) {
  const Scenario s = toy();
  DecisionParams p = params_of(s, DecisionGuarantee::kPaper);
  p.cost_aware = true;
  p.levels = {10, 25, 100, 200};
  p.delta = 0.6;
  p.risk = 0.5;
  p.validate = true;
  const auto d = decide(s.problem, dives({-1.0, -0.9}), p);
  ASSERT_FALSE(d.levels.empty());
  EXPECT_FALSE(d.levels.front().skipped);
  for (std::size_t j = 1; j < d.levels.size(); ++j) {
    const auto& l = d.levels[j];
    if (l.skipped) {
      EXPECT_NE(l.stage.find("skipped"), std::string::npos);
      EXPECT_DOUBLE_EQ(l.time_s, 0.0);
    } else if (l.n < p.particles) {
      EXPECT_LE(l.predicted_time_s, d.time_full_estimate_s) << l.stage;
    }
  }
  EXPECT_EQ(d.chosen, d.original_best);
}
