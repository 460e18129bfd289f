// PFT-DPW (search/pft.hpp): `bounds` gives the same action and the same visit counts as `full`
// on 20 seeds of three worlds (scenario 1's beacon world with the local and the subset bounds,
// the light-dark world with the local bounds, the toy world with the entropy reward and the
// subset bounds); the same bits on 1 and 2 threads; simplified on all C particles is full;
// progressive widening keeps k N^alpha children; bad parameters are refused naming their key.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <string>
#include <utility>

#include "ploss/config/scenarios.hpp"
#include "ploss/core/error.hpp"
#include "ploss/rng/stream.hpp"
#include "ploss/search/pft.hpp"
#include "support/decision_fixtures.hpp"

namespace {
using namespace ploss;
using test::v2;

Vector v1(double x) {
  Vector a(1);
  a << x;
  return a;
}

ParticleBelief root_of(const Problem& problem, int n, std::uint64_t seed) {
  rng::Stream s(seed, rng::Purpose::kPrior);
  return ParticleBelief::sample(problem.prior, n, s);
}

// Scenario 1's beacon world, its four unit moves.
PftParams beacon_params(PftRewardMode mode, std::uint64_t seed) {
  PftParams p;
  p.reward_mode = mode;
  p.seed = seed;
  p.iterations = 60;
  p.depth = 3;
  p.particles = 64;
  p.subset = 8;
  p.k_action = 4;
  p.k_observation = 2;
  p.alpha_observation = 0.3;
  p.exploration = 2.0;
  p.actions = {v2(1, 0), v2(0, 1), v2(-1, 0), v2(0, -1)};
  return p;
}

// The toy world with rho = -H (Laplace motion: the generic kernel path), three dives.
Problem toy_entropy() {
  Problem p = toy_scenario().problem;
  p.reward = RewardSpec::entropy();
  return p;
}
PftParams toy_params(PftRewardMode mode, std::uint64_t seed) {
  PftParams p = beacon_params(mode, seed);
  p.bounds = PftBounds::kSubset;  // Laplace motion: the local bounds need an isotropic Gaussian
  p.particles = 40;
  p.subset = 5;
  p.actions = {v1(-1.0), v1(-0.5), v1(0.0)};
  p.exploration = 1.0;
  return p;
}

void expect_same_tree(const PftResult& full, const PftResult& bounds) {
  EXPECT_EQ(full.chosen, bounds.chosen);
  ASSERT_EQ(full.children.size(), bounds.children.size());
  for (std::size_t k = 0; k < full.children.size(); ++k) {
    EXPECT_EQ(full.children[k].visits, bounds.children[k].visits) << "child " << k;
    EXPECT_EQ(full.children[k].observations, bounds.children[k].observations) << "child " << k;
    EXPECT_EQ(full.children[k].action, bounds.children[k].action) << "child " << k;
    // The exact value lies in the interval (it is the formula on rewards inside theirs).
    EXPECT_LE(bounds.children[k].lower, full.children[k].value);
    EXPECT_GE(bounds.children[k].upper, full.children[k].value);
  }
  EXPECT_EQ(full.stats.visits_per_depth, bounds.stats.visits_per_depth);
  EXPECT_EQ(full.stats.beliefs_per_depth, bounds.stats.beliefs_per_depth);
}

TEST(Pft, BoundsGiveTheFullTreeOnTwentyBeaconSeeds) {
  const Problem problem = beacon_scenario1().problem;
  long long refined = 0, subset = 0, exact_full = 0, exact_bounds = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const ParticleBelief root = root_of(problem, 64, seed);
    PftParams bp = beacon_params(PftRewardMode::kBounds, seed);
    bp.bounds = PftBounds::kSubset;
    const PftResult f = pft_search(problem, root, beacon_params(PftRewardMode::kFull, seed));
    const PftResult b = pft_search(problem, root, bp);
    SCOPED_TRACE(seed);
    expect_same_tree(f, b);
    refined += b.stats.refinements;
    subset += b.stats.subset_rewards;
    exact_full += f.stats.exact_rewards;
    exact_bounds += b.stats.exact_rewards;
  }
  // The comparison exercised the refinement (else it would test nothing) and the intervals
  // stood in for some exact rewards.
  EXPECT_GT(refined, 0);
  EXPECT_GT(subset, 0);
  EXPECT_LE(exact_bounds, exact_full);
}

TEST(Pft, LocalBoundsGiveTheFullTreeOnTwentyBeaconSeeds) {
  // Beliefs about as wide as the motion noise: most windows would hold over half the C^2 terms,
  // and those rewards are exact at once (local_exact); the rest are intervals.
  const Problem problem = beacon_scenario1().problem;
  long long intervals = 0, at_once = 0, beliefs = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const ParticleBelief root = root_of(problem, 64, seed);
    const PftResult f = pft_search(problem, root, beacon_params(PftRewardMode::kFull, seed));
    const PftResult b = pft_search(problem, root, beacon_params(PftRewardMode::kBounds, seed));
    SCOPED_TRACE(seed);
    expect_same_tree(f, b);
    intervals += b.stats.subset_rewards;
    at_once += b.stats.local_exact;
    beliefs += b.stats.beliefs;
  }
  EXPECT_EQ(intervals + at_once, beliefs);  // every belief's reward is one or the other
  EXPECT_GT(at_once, 0);
}

// The light-dark world (beliefs about 7 motion standard deviations wide), its four unit moves;
// C = 800: below a few hundred particles the windows' bookkeeping would not pay, and every reward
// would be exact at once.
PftParams light_dark_params(PftRewardMode mode, std::uint64_t seed, double cutoff) {
  PftParams p = beacon_params(mode, seed);
  p.particles = 800;
  p.iterations = 40;
  p.bounds_cutoff = cutoff;
  return p;
}

TEST(Pft, LocalBoundsGiveTheFullTreeOnTwentyLightDarkSeeds) {
  const Problem problem = light_dark_scenario().problem;
  for (double cutoff : {3.0, 5.0}) {  // 3: intervals UCB often refines; 5: rarely
    long long refined = 0, intervals = 0, exact_full = 0, exact_bounds = 0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      const ParticleBelief root = root_of(problem, 800, seed);
      const PftResult f = pft_search(problem, root, light_dark_params(PftRewardMode::kFull, seed, cutoff));
      const PftResult b = pft_search(problem, root, light_dark_params(PftRewardMode::kBounds, seed, cutoff));
      SCOPED_TRACE(testing::Message() << "seed " << seed << " cutoff " << cutoff);
      expect_same_tree(f, b);
      refined += b.stats.refinements;
      intervals += b.stats.subset_rewards;
      exact_full += f.stats.exact_rewards;
      exact_bounds += b.stats.exact_rewards;
    }
    EXPECT_TRUE(cutoff != 3.0 || refined > 0);  // at 3 the refinement was exercised
    EXPECT_GT(intervals, 0) << cutoff;
    EXPECT_LT(exact_bounds, exact_full) << cutoff;  // and intervals stood in for exact rewards
  }
}

TEST(Pft, BoundsGiveTheFullTreeOnTwentyToySeeds) {
  const Problem problem = toy_entropy();
  long long refined = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const ParticleBelief root = root_of(problem, 40, seed);
    const PftResult f = pft_search(problem, root, toy_params(PftRewardMode::kFull, seed));
    const PftResult b = pft_search(problem, root, toy_params(PftRewardMode::kBounds, seed));
    SCOPED_TRACE(seed);
    expect_same_tree(f, b);
    refined += b.stats.refinements;
  }
  EXPECT_GT(refined, 0);
}

TEST(Pft, BoundsGiveTheFullTreeWithRolloutsAndADiscount) {
  // Rollout leaves (exact rewards in both modes), a discount, a box of continuous actions.
  const Problem problem = beacon_scenario1().problem;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const auto params = [seed](PftRewardMode mode) {
      PftParams p = beacon_params(mode, seed);
      p.iterations = 30;
      p.particles = 48;
      p.leaf = PftLeaf::kRollout;
      p.discount = 0.9;
      p.actions.clear();
      p.action_low = v2(-1, -1);
      p.action_high = v2(1, 1);
      p.k_action = 2;
      p.alpha_action = 0.5;
      return p;
    };
    const ParticleBelief root = root_of(problem, 48, seed);
    SCOPED_TRACE(seed);
    expect_same_tree(pft_search(problem, root, params(PftRewardMode::kFull)),
                     pft_search(problem, root, params(PftRewardMode::kBounds)));
  }
}

TEST(Pft, SameBitsOnOneAndTwoThreads) {
  // C = 300: 9e4 kernel terms per reward, above the kernel's threshold for running in parallel.
  const Problem problem = beacon_scenario1().problem;
  for (const auto& [mode, bounds] : {std::pair{PftRewardMode::kFull, PftBounds::kLocal},
                                     std::pair{PftRewardMode::kBounds, PftBounds::kSubset},
                                     std::pair{PftRewardMode::kBounds, PftBounds::kLocal}}) {
    PftParams p = beacon_params(mode, 3);
    p.bounds = bounds;
    p.particles = 300;
    p.subset = 30;
    p.iterations = 12;
    const ParticleBelief root = root_of(problem, 200, 3);  // resampled to C by the search
    const PftResult one = pft_search(problem, root, p, 1);
    const PftResult two = pft_search(problem, root, p, 2);
    ASSERT_EQ(one.children.size(), two.children.size());
    EXPECT_EQ(one.chosen, two.chosen);
    for (std::size_t k = 0; k < one.children.size(); ++k) {
      EXPECT_EQ(one.children[k].visits, two.children[k].visits);
      EXPECT_EQ(one.children[k].lower, two.children[k].lower);  // bit for bit
      EXPECT_EQ(one.children[k].upper, two.children[k].upper);
    }
    EXPECT_EQ(one.stats.kernel_terms, two.stats.kernel_terms);
  }
}

TEST(Pft, SimplifiedOnAllParticlesIsFull) {
  const Problem problem = beacon_scenario1().problem;
  const ParticleBelief root = root_of(problem, 64, 4);
  PftParams s = beacon_params(PftRewardMode::kSimplified, 4);
  s.subset = s.particles;
  const PftResult f = pft_search(problem, root, beacon_params(PftRewardMode::kFull, 4));
  const PftResult r = pft_search(problem, root, s);
  ASSERT_EQ(f.children.size(), r.children.size());
  for (std::size_t k = 0; k < f.children.size(); ++k) {
    EXPECT_EQ(f.children[k].visits, r.children[k].visits);
    EXPECT_EQ(f.children[k].value, r.children[k].value);
  }
}

TEST(Pft, ChosenIsTheBestValueAndFullIntervalsArePoints) {
  const Problem problem = beacon_scenario1().problem;
  const PftResult f = pft_search(problem, root_of(problem, 64, 5), beacon_params(PftRewardMode::kFull, 5));
  ASSERT_FALSE(f.children.empty());
  for (const auto& c : f.children) {
    EXPECT_EQ(c.lower, c.upper);
    EXPECT_LE(c.value, f.children[static_cast<std::size_t>(f.chosen)].value);
  }
  int visits = 0;
  for (const auto& c : f.children) visits += c.visits;
  EXPECT_EQ(visits, f.stats.iterations);  // every simulation passes one root action
  EXPECT_EQ(f.stats.visits_per_depth[0], f.stats.iterations);
}

// Widening: a new child while count <= k N^alpha (N the visits before), so after N visits
// k (N - 1)^alpha - 1 < count <= k (N - 1)^alpha + 1.
void expect_widened(int count, int visits, double k, double alpha) {
  const double target = k * std::pow(visits - 1.0, alpha);
  EXPECT_GT(count, target - 1) << visits << " visits";
  EXPECT_LE(count, target + 1) << visits << " visits";
}

TEST(Pft, ProgressiveWideningKeepsKTimesNToTheAlphaChildren) {
  Problem problem = beacon_scenario1().problem;
  problem.reward = RewardSpec::goal_distance(v2(6.5, 6.5));  // cheap: the test counts children
  PftParams p;
  p.iterations = 400;
  p.depth = 2;
  p.particles = 20;
  p.subset = 5;
  p.k_action = 2;
  p.alpha_action = 0.5;
  p.k_observation = 1.5;
  p.alpha_observation = 0.4;
  p.action_low = v2(-1, -1);
  p.action_high = v2(1, 1);
  const PftResult r = pft_search(problem, root_of(problem, 20, 6), p);
  expect_widened(static_cast<int>(r.children.size()), p.iterations, p.k_action, p.alpha_action);
  int checked = 0;
  for (const auto& c : r.children) {
    for (Eigen::Index i = 0; i < 2; ++i) {
      EXPECT_GE(c.action[i], -1.0);
      EXPECT_LE(c.action[i], 1.0);
    }
    if (c.visits < 5) continue;
    expect_widened(c.observations, c.visits, p.k_observation, p.alpha_observation);
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

TEST(Pft, TimeLimitStopsTheSearch) {
  const Problem problem = beacon_scenario1().problem;
  PftParams p = beacon_params(PftRewardMode::kFull, 7);
  p.iterations = 0;
  p.time_limit_s = 0.05;
  const PftResult r = pft_search(problem, root_of(problem, 64, 7), p);
  EXPECT_TRUE(r.stats.time_limited);
  EXPECT_GE(r.stats.iterations, 1);
}

void expect_refused(const Problem& problem, const PftParams& p, const std::string& key) {
  try {
    (void)pft_search(problem, root_of(problem, 20, 1), p);
    ADD_FAILURE() << "accepted; expected an error naming " << key;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST(Pft, BadParametersAreRefusedNamingTheKey) {
  const Problem problem = beacon_scenario1().problem;
  const auto with = [](auto edit) {
    PftParams p = beacon_params(PftRewardMode::kFull, 1);
    p.particles = 20;
    p.subset = 5;
    edit(p);
    return p;
  };
  expect_refused(problem, with([](PftParams& p) { p.iterations = -1; }), "planner.iterations");
  expect_refused(problem, with([](PftParams& p) { p.iterations = 0; }), "planner.iterations");
  expect_refused(problem, with([](PftParams& p) { p.time_limit_s = -1; }), "planner.time_limit_s");
  expect_refused(problem, with([](PftParams& p) { p.k_action = 0; }), "planner.k_action");
  expect_refused(problem, with([](PftParams& p) { p.alpha_action = 1.0; }), "planner.alpha_action");
  expect_refused(problem, with([](PftParams& p) { p.k_observation = -2; }), "planner.k_observation");
  expect_refused(problem, with([](PftParams& p) { p.alpha_observation = -0.1; }), "planner.alpha_observation");
  expect_refused(problem, with([](PftParams& p) { p.depth = 0; }), "planner.depth");
  expect_refused(problem, with([](PftParams& p) { p.subset = 21; }), "planner.subset");
  expect_refused(problem, with([](PftParams& p) { p.actions = {v1(1.0)}; }), "planner.actions");
  expect_refused(problem, with([](PftParams& p) { p.actions.clear(); }), "planner.actions");
  expect_refused(problem, with([](PftParams& p) {
                   p.actions.clear();
                   p.action_low = v2(1, 1);
                   p.action_high = v2(0, 2);
                 }),
                 "planner.action_high");
  Problem mean = problem;
  mean.reward = RewardSpec::mean_state(v2(1, 1));
  expect_refused(mean, with([](PftParams& p) { p.reward_mode = PftRewardMode::kBounds; }), "planner.reward_mode");
  expect_refused(problem, with([](PftParams& p) { p.bounds_cutoff = 0; }), "planner.bounds_cutoff");
  expect_refused(problem, with([](PftParams& p) { p.bounds_cutoff = 101; }), "planner.bounds_cutoff");
  expect_refused(toy_entropy(), with([](PftParams& p) {
                   p.reward_mode = PftRewardMode::kBounds;
                   p.actions = {v1(-1.0)};
                 }),
                 "planner.bounds");
}

}  // namespace
