// decision.guarantee = "exact": the objective intervals hold with probability one (so they are
// asserted, not tested statistically), the certified choice is the N-particle decision, and the
// refinement stops as soon as the intervals separate.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "ploss/config/scenarios.hpp"
#include "ploss/core/error.hpp"
#include "ploss/experiment/decision.hpp"

namespace {
using namespace ploss;

// A small beacon world: two beacons near the start, so that staying, heading away and a diagonal
// see different observation noise (and so different entropies).
Problem small_world() {
  BeaconScenarioParams b;
  b.beacons.clear();
  for (double c : {0.5, 1.0}) b.beacons.push_back(Vector::Constant(2, c));
  return beacon_problem(b, "small beacons");
}

std::vector<Policy> plans() {
  std::vector<Policy> out;
  for (const auto& [dx, name] : std::vector<std::pair<double, std::string>>{{0.0, "stay"}, {-1.0, "away"}, {0.5, "diag"}}) {
    Vector a(2);
    a << dx, dx;
    out.push_back(Policy::open_loop(std::vector<Vector>(3, a), name));
  }
  return out;
}

DecisionParams exact_params(std::uint64_t seed, double delta) {
  DecisionParams p;
  p.seed = seed;
  p.particles = 160;
  p.tree.horizon = 3;
  p.tree.root_observations = 8;
  p.levels = {20};
  p.repetitions = 2;
  p.guarantee = DecisionGuarantee::kExact;
  p.delta = delta;
  p.validate = true;
  p.threads = 2;
  return p;
}
}  // namespace

// Every round's interval on every candidate's objective contains its N-particle objective J^N
// (the subset bounds hold with probability one, and exact rewards are points), and with
// Delta = 0 the choice is the N decision (same objective: the same choice up to ties).
TEST(DecisionExact, IntervalsContainTheNObjectiveAndTheChoiceIsTheNChoice) {
  const Problem problem = small_world();
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto d = decide(problem, plans(), exact_params(seed, 0.0));
    ASSERT_TRUE(d.validated);
    ASSERT_TRUE(d.guaranteed) << "exact always certifies (at worst with N on every belief in play)";
    int rounds = 0;
    for (const auto& l : d.levels) {
      if (l.skipped) continue;
      ++rounds;
      ASSERT_EQ(l.lower.size(), 3u);
      for (std::size_t k = 0; k < 3; ++k) {
        // The intervals are sums of per-belief bounds; J^N is the same sum of the same rewards
        // taken in another order: allow its rounding.
        const double tol = 1e-9 * (1 + std::fabs(d.original_objectives[k]));
        EXPECT_LE(l.lower[k], d.original_objectives[k] + tol) << "seed " << seed << ", " << l.stage;
        EXPECT_GE(l.upper[k], d.original_objectives[k] - tol) << "seed " << seed << ", " << l.stage;
      }
    }
    EXPECT_GE(rounds, 1);
    EXPECT_NEAR(d.original_objectives[static_cast<std::size_t>(d.chosen)],
                d.original_objectives[static_cast<std::size_t>(d.original_best)], 1e-9)
        << "seed " << seed;
    EXPECT_TRUE(d.guarantee_held);
    EXPECT_EQ(d.realized_loss, 0.0);
    EXPECT_NE(d.statement.find("with probability one"), std::string::npos);
  }
}

// When round 0's intervals already separate within Delta, nothing is refined: one round, at n_0.
TEST(DecisionExact, StopsAtRoundZeroWhenTheBoundsSeparate) {
  DecisionParams p = exact_params(1, 1e6);
  p.validate = false;
  const auto d = decide(small_world(), plans(), p);
  ASSERT_TRUE(d.guaranteed);
  ASSERT_EQ(d.levels.size(), 1u);
  EXPECT_EQ(d.n, 20);
  EXPECT_TRUE(d.levels[0].accepted);
  EXPECT_FALSE(d.time_full_measured) << "no N-particle reward was needed";
}

// A Delta between the two: round 0 does not certify, and the refinement stops before every
// belief of the candidates in play has N particles (some in-play interval is still wide), yet the
// choice is within Delta of the best J^N.
TEST(DecisionExact, StopsBeforeRefiningEveryBelief) {
  // Round 0's objective intervals are ~15 nats wide (n = 20 of 160 over 3 steps): Delta = 8
  // needs about half of the beliefs refined.
  const auto d = decide(small_world(), plans(), exact_params(1, 8.0));
  ASSERT_TRUE(d.guaranteed);
  ASSERT_GE(d.levels.size(), 2u);
  EXPECT_FALSE(d.levels.front().accepted);
  const auto& last = d.levels.back();
  EXPECT_TRUE(last.accepted);
  bool some_wide = false;
  for (int k : last.in_play) some_wide = some_wide || last.upper[static_cast<std::size_t>(k)] > last.lower[static_cast<std::size_t>(k)] + 1e-6;
  EXPECT_TRUE(some_wide) << "every in-play belief was refined to N: the refinement did not stop early";
  EXPECT_LE(d.realized_loss, 8.0);
}

// exact needs the entropy reward: another reward is refused with the key and the allowed values.
TEST(DecisionExact, RefusesANonEntropyReward) {
  Problem problem = small_world();
  problem.reward = RewardSpec::mean_state(Vector::Ones(2));
  try {
    (void)decide(problem, plans(), exact_params(1, 0.0));
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("decision.guarantee"), std::string::npos) << what;
    EXPECT_NE(what.find("objective"), std::string::npos) << what;
  }
}

// The plan of each round is chosen from the bounds and a cost model, not from measured seconds:
// the same rounds, intervals and choice on one and two threads.
TEST(DecisionExact, SameRoundsOnOneAndTwoThreads) {
  DecisionParams p1 = exact_params(2, 8.0), p2 = p1;
  p1.threads = 1;
  p1.validate = p2.validate = false;
  const auto a = decide(small_world(), plans(), p1);
  const auto b = decide(small_world(), plans(), p2);
  EXPECT_EQ(a.chosen, b.chosen);
  ASSERT_EQ(a.levels.size(), b.levels.size());
  for (std::size_t l = 0; l < a.levels.size(); ++l) {
    EXPECT_EQ(a.levels[l].stage, b.levels[l].stage);
    EXPECT_EQ(a.levels[l].lower, b.levels[l].lower);
    EXPECT_EQ(a.levels[l].upper, b.levels[l].upper);
    EXPECT_EQ(a.levels[l].in_play, b.levels[l].in_play);
  }
}
