// Planner (experiment/planner.hpp): the same plan for the same key on 1 and 2 threads; distinct
// keys give distinct decision seeds and decisions; a plan from the prior's belief is decide()
// with the derived seed; shift and restart read the right open-loop actions; a belief of the
// wrong size or dimension, and a closed-loop candidate shorter than the horizon, are refused.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "ploss/config/scenarios.hpp"
#include "ploss/core/error.hpp"
#include "ploss/experiment/planner.hpp"
#include "ploss/rng/stream.hpp"
#include "support/decision_fixtures.hpp"

namespace {
using namespace ploss;

using test::v2;

// A small beacon world: N = 100, 40 histories, horizon 3, the objective rule on levels 10 and 25.
struct World {
  Scenario s = beacon_scenario1();
  DecisionParams params = test::small_beacon_decision(s, 11, 100, 40, 3, {10, 25}, 4, 10);
  ParticleBelief belief(std::uint64_t seed) const {
    rng::Stream st(seed, rng::Purpose::kPrior);
    return ParticleBelief::sample(s.problem.prior, params.particles, st);
  }
};

// Two open-loop candidates whose actions differ per step (the x step grows by 0.1 each step)
// and a closed-loop one that heads for (6.5, 6.5).
std::vector<Policy> candidates() {
  std::vector<Vector> right, up;
  for (int l = 0; l < 5; ++l) {
    right.push_back(v2(1.0 + 0.1 * l, 0.0));
    up.push_back(v2(0.1 * l, 1.0));
  }
  auto goal = [](const ParticleBelief& b, int) {
    const Vector d = v2(6.5, 6.5) - b.mean();
    return d.norm() > 1.0 ? Vector(d / d.norm()) : d;
  };
  return {Policy::open_loop(right, "right"), Policy::open_loop(up, "up"), Policy::closed_loop(goal, 2, "goal")};
}

void expect_same_plan(const Plan& a, const Plan& b) {
  EXPECT_EQ(a.chosen, b.chosen);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.statement, b.statement);
  EXPECT_EQ(a.certified, b.certified);
  EXPECT_EQ(a.objectives, b.objectives);  // bit for bit
  EXPECT_EQ(a.lower, b.lower);
  EXPECT_EQ(a.upper, b.upper);
  ASSERT_EQ(a.action.size(), b.action.size());
  for (Eigen::Index i = 0; i < a.action.size(); ++i) EXPECT_EQ(a.action[i], b.action[i]);
  EXPECT_EQ(a.decision_seed, b.decision_seed);
}

TEST(Planner, SamePlanForTheSameKeyOnOneAndTwoThreads) {
  const World w;
  const Planner planner(w.s.problem, candidates(), w.params);
  const ParticleBelief b = w.belief(3);
  ExecutionContext one, two;
  one.threads = 1;
  two.threads = 2;
  const Plan p1 = planner.plan(b, 7, 1, one);
  const Plan p2 = planner.plan(b, 7, 1, two);
  expect_same_plan(p1, p2);
  ASSERT_GE(p1.chosen, 0);
  EXPECT_EQ(p1.objectives.size(), 3u);
  EXPECT_EQ(p1.lower.size(), 3u);  // the objective rule has intervals
  EXPECT_FALSE(p1.statement.empty());
  EXPECT_GT(p1.time_s, 0.0);
  EXPECT_GT(p1.work.items, 0);
  EXPECT_EQ(p1.step_key, 7u);
  EXPECT_EQ(p1.step, 1);
}

TEST(Planner, DistinctKeysGiveDistinctDecisionStreams) {
  std::set<std::uint64_t> seeds;
  for (std::uint64_t k = 0; k < 10000; ++k) seeds.insert(plan_seed(11, k));
  EXPECT_EQ(seeds.size(), 10000u);
  EXPECT_NE(plan_seed(11, 0), 11u);
  EXPECT_NE(plan_seed(11, 0), plan_seed(12, 0));

  const World w;
  const Planner planner(w.s.problem, candidates(), w.params);
  const ParticleBelief b = w.belief(3);
  const Plan a = planner.plan(b, 1), c = planner.plan(b, 2), again = planner.plan(b, 1);
  expect_same_plan(a, again);
  EXPECT_NE(a.decision_seed, c.decision_seed);
  EXPECT_NE(a.objectives, c.objectives);  // other tree observations, other estimates
}

TEST(Planner, FromThePriorsBeliefIsDecideWithTheDerivedSeed) {
  const World w;
  const std::uint64_t key = 5;
  std::vector<Policy> cands = candidates();
  cands.pop_back();  // open-loop only: at step 0 decide() reads their first L actions as the planner does
  const Planner planner(w.s.problem, cands, w.params);
  DecisionParams dp = w.params;
  dp.seed = plan_seed(w.params.seed, key);
  const Plan p = planner.plan(w.belief(dp.seed), key);
  const Decision d = decide(w.s.problem, cands, dp);
  EXPECT_EQ(p.chosen, d.chosen);
  EXPECT_EQ(p.statement, d.statement);
  EXPECT_EQ(p.objectives, d.objectives);
  EXPECT_EQ(p.certified, d.guaranteed);
}

TEST(Planner, ShiftAndRestartReadTheRightActions) {
  const std::vector<Policy> c = candidates();
  const auto& right = c[0].actions();
  // shift at step 2, L = 3: actions 2, 3, 4; at step 4: 4, 4, 4 (the last one repeated).
  auto at = candidates_at_step(c, 2, 3, OpenLoopMode::kShift);
  ASSERT_EQ(at[0].actions().size(), 3u);
  EXPECT_EQ(at[0].actions()[0], right[2]);
  EXPECT_EQ(at[0].actions()[1], right[3]);
  EXPECT_EQ(at[0].actions()[2], right[4]);
  at = candidates_at_step(c, 4, 3, OpenLoopMode::kShift);
  for (const auto& a : at[0].actions()) EXPECT_EQ(a, right[4]);
  // restart: 0, 1, 2 whatever the step; a horizon past the sequence repeats the last action.
  at = candidates_at_step(c, 9, 3, OpenLoopMode::kRestart);
  EXPECT_EQ(at[1].actions()[0], c[1].actions()[0]);
  EXPECT_EQ(at[1].actions()[2], c[1].actions()[2]);
  at = candidates_at_step(c, 0, 7, OpenLoopMode::kRestart);
  ASSERT_EQ(at[0].actions().size(), 7u);
  EXPECT_EQ(at[0].actions()[6], right[4]);
  // The closed-loop candidate is as it was.
  EXPECT_FALSE(at[2].is_open_loop());
  EXPECT_EQ(at[2].name(), "goal");

  // The plan's action: the chosen candidate's at the step (shift) or its first (restart).
  const World w;
  const ParticleBelief b = w.belief(3);
  std::vector<Policy> open = {c[0], c[1]};
  const Plan shifted = Planner(w.s.problem, open, w.params).plan(b, 1, 2);
  EXPECT_EQ(shifted.action, open[static_cast<std::size_t>(shifted.chosen)].actions()[2]);
  PlannerParams restart;
  restart.open_loop = OpenLoopMode::kRestart;
  const Plan restarted = Planner(w.s.problem, open, w.params, restart).plan(b, 1, 2);
  EXPECT_EQ(restarted.action, open[static_cast<std::size_t>(restarted.chosen)].actions()[0]);
  // Restart at step 2 reads what shift reads at step 0.
  expect_same_plan(restarted, Planner(w.s.problem, open, w.params).plan(b, 1, 0));
  // A closed-loop choice acts from the belief.
  const Plan closed = Planner(w.s.problem, {c[2], c[2]}, w.params).plan(b, 1, 3);
  const Vector expect = c[2].action(b, 0);
  EXPECT_EQ(closed.action, expect);
}

TEST(Planner, RefusesWhatItCannotPlanWith) {
  const World w;
  const Planner planner(w.s.problem, candidates(), w.params);
  rng::Stream st(1, rng::Purpose::kPrior);
  const ParticleBelief fewer = ParticleBelief::sample(w.s.problem.prior, w.params.particles - 1, st);
  try {
    (void)planner.plan(fewer, 0);
    FAIL() << "a belief of N - 1 particles was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("belief.particles"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("99"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)planner.plan(ParticleBelief(w.params.particles, 3), 0), Error);  // wrong dimension
  EXPECT_THROW((void)planner.plan(w.belief(1), 0, -1), Error);                        // a negative step
  // A closed-loop candidate defined for 2 depths cannot fill a horizon of 3.
  auto short_goal = Policy::closed_loop([](const ParticleBelief&, int) { return v2(1, 0); }, 2, "short", 2);
  try {
    [[maybe_unused]] const Planner refused(w.s.problem, {candidates()[0], short_goal}, w.params);
    FAIL() << "a closed-loop candidate shorter than the horizon was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("tree.horizon", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("short"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)Planner(w.s.problem, {candidates()[0]}, w.params), Error);  // one candidate
}

}  // namespace
