// decision.guarantee = "objective" (two-level Monte Carlo over the particle count): the estimate
// with every history at N is the N evaluation itself; the statement holds over seeds on a small
// beacon world; the rule skips the base level where it cannot pay (a cheap reward); the rule is
// refused with a CVaR projection.
#include <gtest/gtest.h>

#include <cmath>

#include "ploss/config/config.hpp"
#include "ploss/config/scenarios.hpp"
#include "ploss/core/error.hpp"
#include "ploss/experiment/decision.hpp"

namespace {
using namespace ploss;

// configs/beacons_decide.toml, small: N = 150, 60 histories, levels 10 and 25.
RunConfig small_beacons(std::vector<std::string> more = {}) {
  std::vector<std::string> set = {"belief.particles=150", "tree.root_observations=60", "decision.levels=[10, 25]", "simplification.n=[25]",
                                  "simplification.repetitions=8"};
  set.insert(set.end(), more.begin(), more.end());
  return load_config(std::string(PLOSS_SOURCE_DIR) + "/configs/beacons_decide.toml", set);
}

Decision run(const RunConfig& c, std::uint64_t seed, double delta, int histories = 0) {
  DecisionParams p = c.decision;
  p.guarantee = DecisionGuarantee::kObjective;
  p.seed = seed;
  p.delta = delta;
  p.risk = 0.1;
  p.validate = true;
  p.objective_histories = histories;
  p.threads = 2;
  return decide(c.problem, c.candidates, p);
}
}  // namespace

// With every history evaluated with N particles there is nothing left to estimate: the objectives
// are the N evaluation's, bit for bit, and so is the choice.
TEST(DecisionObjective, EveryHistoryAtNIsTheNEvaluation) {
  const RunConfig c = small_beacons();
  const Decision d = run(c, 3, 0.0, 60);
  ASSERT_TRUE(d.validated);
  EXPECT_EQ(d.objectives, d.original_objectives);
  EXPECT_EQ(d.chosen, d.original_best);
  EXPECT_DOUBLE_EQ(d.realized_loss, 0.0);
  EXPECT_EQ(d.n, 150);
}

// Over 12 seeds at Delta = 0.5, risk = 0.1: the realized loss exceeds Delta at most as often as
// risk allows. With 12 independent runs the count of failures is Binomial(12, <= 0.1): P(>= 4) <=
// 0.026, so more than 3 failures would reject the rule at the 3 % level. Some decision must be
// certified below N, else the check is empty.
TEST(DecisionObjective, TheStatementHoldsOverSeeds) {
  const RunConfig c = small_beacons();
  int failures = 0, certified = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const Decision d = run(c, seed, 0.5);
    ASSERT_TRUE(d.validated);
    failures += d.realized_loss > 0.5;
    certified += d.guaranteed;
    EXPECT_EQ(d.guarantee_held, !d.guaranteed || d.realized_loss <= 0.5);
    // Every stage that ran records its time; the N stages their intervals.
    for (const auto& l : d.levels)
      if (!l.skipped && !l.lower.empty()) {
        ASSERT_EQ(l.lower.size(), c.candidates.size());
        for (std::size_t k = 0; k < l.lower.size(); ++k) EXPECT_LE(l.lower[k], l.upper[k]);
      }
  }
  EXPECT_LE(failures, 3);
  EXPECT_GT(certified, 0) << "no decision was certified below N: the check above is empty";
}

// The toy's mean_state reward costs O(N): the base level with m n-particle filters costs more than
// the N rewards it would save, so the rule says so and decides with N (the choice is N's).
TEST(DecisionObjective, SkipsTheBaseLevelWhereItCannotPay) {
  const RunConfig c = load_config(std::string(PLOSS_SOURCE_DIR) + "/configs/toy_decide.toml",
                                  {"tree.root_observations=100", "belief.particles=300"});
  const Decision d = run(c, 1, 0.1);
  ASSERT_FALSE(d.levels.empty());
  EXPECT_TRUE(d.levels.front().skipped);
  EXPECT_GT(d.levels.front().predicted_time_s, 0.0);
  EXPECT_FALSE(d.guaranteed);
  EXPECT_EQ(d.chosen, d.original_best);
}

// A CVaR is not a mean: the multilevel telescoping sum does not carry over, so the rule refuses it
// with the key and the allowed values.
TEST(DecisionObjective, RefusesACvarProjection) {
  EXPECT_THROW(small_beacons({"decision.projection=\"cvar\""}), Error);
  try {
    small_beacons({"decision.projection=\"cvar\""});
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("decision.guarantee"), std::string::npos) << what;
    EXPECT_NE(what.find("paper, elimination, objective, exact"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(small_beacons({"decision.projection=\"cvar\"", "decision.guarantee=\"paper\""}));
}
