// Simplification operators: (b)'s subsampled step, (a)'s shared root, return bounds helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <bit>
#include <cstdint>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "ploss/bounds/return_bounds.hpp"
#include "ploss/core/error.hpp"
#include "ploss/models/beacon_observation.hpp"
#include "ploss/models/linear_gaussian_motion.hpp"
#include "ploss/models/priors.hpp"
#include "ploss/policy/policy.hpp"
#include "ploss/reward/particle_entropy.hpp"
#include "ploss/reward/state_rewards.hpp"
#include "ploss/simplify/simplification.hpp"
#include "ploss/tree/belief_tree.hpp"

namespace {
using namespace ploss;

Vector v2(double a, double b) {
  Vector v(2);
  v << a, b;
  return v;
}

FilterStep beacon_step(int n, std::uint64_t seed) {
  BeaconObservationParams p;
  p.beacons = {v2(2, 0.5), v2(4.5, 0.5)};
  const LinearGaussianMotion motion(2, 0.1);
  rng::Stream s(seed, rng::Purpose::kPrior);
  ParticleFilterParams fp;
  fp.resampling = ParticleFilterParams::Resampling::kWhenEssBelow;  // keep unequal prior weights
  fp.ess_fraction = 1e-9;
  auto b = ParticleBelief::sample(UniformBoxPrior(v2(0, 0), v2(1, 1)), n, s);
  auto st = particle_filter_step(b, v2(1, 0), v2(1.6, 0.4), motion, BeaconObservation(p), s, fp);
  return particle_filter_step(st.posterior, v2(1, 0), v2(2.5, 0.5), motion, BeaconObservation(p), s, fp);
}
}  // namespace

TEST(Subsample, AllIndicesReproduceTheStep) {
  const auto st = beacon_step(200, 1);
  ASSERT_LT(st.prior.weights().minCoeff(), st.prior.weights().maxCoeff());  // unequal prior weights
  std::vector<int> all(200);
  for (int i = 0; i < 200; ++i) all[static_cast<std::size_t>(i)] = 199 - i;  // order must not matter
  std::vector<int> ordered(200);
  for (int i = 0; i < 200; ++i) ordered[static_cast<std::size_t>(i)] = i;
  const auto sub = subsample_step(st, ordered);
  EXPECT_TRUE(sub.posterior.weights().isApprox(st.posterior.weights(), 1e-13));
  EXPECT_NEAR(sub.log_evidence, st.log_evidence, 1e-12);
  const LinearGaussianMotion motion(2, 0.1);
  const double H = particle_entropy(st, motion);
  EXPECT_NEAR(particle_entropy(sub, motion), H, 1e-10 * std::fabs(H));
  EXPECT_NEAR(particle_entropy(subsample_step(st, all), motion), H, 1e-10 * std::fabs(H));
}

// The subset's posterior weights are the tree's posterior weights renormalised over A, and the
// prior weights likewise; each kept posterior particle keeps the particle it was propagated from.
TEST(Subsample, RenormalisesOverTheSubset) {
  const auto st = beacon_step(300, 2);
  const auto idx = subsample_indices(300, 40, 9, 0, 17, 3);
  ASSERT_EQ(std::set<int>(idx.begin(), idx.end()).size(), 40u);
  const auto sub = subsample_step(st, idx);
  double wp = 0, w = 0;
  for (int i : idx) {
    wp += st.posterior.weight(i);
    w += st.prior.weight(i);
  }
  for (int k = 0; k < 40; ++k) {
    const int i = idx[static_cast<std::size_t>(k)];
    EXPECT_NEAR(sub.posterior.weight(k), st.posterior.weight(i) / wp, 1e-13);
    EXPECT_NEAR(sub.prior.weight(k), st.prior.weight(i) / w, 1e-13);
    EXPECT_EQ(sub.posterior.particle(k), st.posterior.particle(i));
    EXPECT_EQ(sub.prior.particle(k), st.prior.particle(i));
  }
  EXPECT_EQ(subsample_indices(300, 40, 9, 0, 17, 3), idx);   // keyed: reproducible
  EXPECT_NE(subsample_indices(300, 40, 9, 0, 17, 4), idx);   // a new replicate, a new subset
  EXPECT_THROW(subsample_step(st, std::vector<int>{0, 300}), Error);
}

TEST(SimplifiedRoot, SharedSubsampleOfTheRoot) {
  rng::Stream s(1, rng::Purpose::kPrior);
  const auto root = ParticleBelief::sample(UniformBoxPrior(v2(0, 0), v2(1, 1)), 500, s);
  const auto a = simplified_root(root, 60, 7), b = simplified_root(root, 60, 7), c = simplified_root(root, 60, 8);
  EXPECT_EQ(a.size(), 60);
  EXPECT_EQ(a.particles(), b.particles());  // fixed seed: the same breve-b_k every time
  EXPECT_NE(a.particles(), c.particles());
  EXPECT_NEAR(a.weights().sum(), 1.0, 1e-12);
  for (int k = 0; k < 60; ++k) {  // every particle is one of the root's
    bool found = false;
    for (int i = 0; i < 500 && !found; ++i) found = a.particle(k) == root.particle(i);
    EXPECT_TRUE(found);
  }
  SimplificationParams p;
  p.n = {1};
  EXPECT_THROW(p.validate(500), Error);
  p.n = {501};
  EXPECT_THROW(p.validate(500), Error);
  p.n = {100};
  p.repetitions = 1;
  EXPECT_THROW(p.validate(500), Error);
}

TEST(ReturnBounds, QuantileKappaAndClt) {
  EXPECT_NEAR(normal_quantile(0.995), 2.5758293035489004, 1e-13);
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-13);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normal_quantile(1e-10), -6.361340902404056, 1e-12);
  EXPECT_NEAR(normal_upper_quantile(0.005), 2.5758293035489004, 1e-13);
  EXPECT_DOUBLE_EQ(clt_kappa(SimplificationOperator::kA), std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(clt_kappa(SimplificationOperator::kB), 2.0);
  const auto b = clt_bounds(10.0, 0.5, std::sqrt(2.0), 2.56);
  EXPECT_DOUBLE_EQ(b.lower, 10.0 - std::sqrt(2.0) * 2.56 * 0.5);
  EXPECT_DOUBLE_EQ(b.upper, 10.0 + std::sqrt(2.0) * 2.56 * 0.5);
  BoundParams p;
  EXPECT_NEAR(p.z_value(), 2.5758293035489004, 1e-13);  // alpha = 0.01
  p.z = 2.56;
  EXPECT_DOUBLE_EQ(p.z_value(), 2.56);  // the paper's rounded value
  p.alpha = 1.0;
  EXPECT_THROW(p.validate(), Error);
  p.alpha = std::nan("");
  EXPECT_THROW(p.validate(), Error);
  p.kind = BoundKind::kMinMax;
  EXPECT_EQ(p.effective_alpha(), 0.0);
}

TEST(ReturnBounds, MinMaxContainsTheWeightedMean) {
  const auto st = beacon_step(100, 3);
  for (const Vector& c : {v2(1, 0), v2(0, 1), v2(0.3, -2)}) {
    const auto b = mean_state_minmax(st, c);
    const double mean = c.dot(st.posterior.mean());
    EXPECT_LE(b.lower, mean);
    EXPECT_GE(b.upper, mean);
  }
}

namespace {
Problem beacon_problem(ParticleFilterParams::Resampling resampling, KernelPrecision precision, RewardSpec reward) {
  BeaconObservationParams p;
  p.beacons = {v2(2, 0.5), v2(4.5, 0.5), v2(3, 2)};
  Problem pr{LinearGaussianMotion(2, 0.1), BeaconObservation(p), UniformBoxPrior(v2(0, 0), v2(1, 1)), reward, {},
             "test"};
  pr.reward.precision = precision;
  pr.filter.resampling = resampling;
  pr.filter.ess_fraction = 0.5;
  return pr;
}
}  // namespace

// (a) with the m replicates stepping together (simplified_returns_a) gives, replicate by
// replicate, the bits of the replicate run alone (simplified_rewards_along with its stream,
// summed in depth order), and the same filter counters: for the replicate-lane kernel (m = 50 at
// small n) and one kernel call per replicate (m = 3), both resampling rules, both precisions, and
// a reward other than the entropy.
TEST(SimplifiedReturnsA, ReplicatesTogetherSameBitsAsOneAtATime) {
  using R = ParticleFilterParams::Resampling;
  std::vector<Vector> actions, observations;
  for (int l = 0; l < 6; ++l) {
    actions.push_back(v2(0.5, l % 2 == 0 ? 0.1 : -0.1));
    observations.push_back(v2(0.5 + 0.5 * (l + 1), 0.5));
  }
  rng::Stream ps(8, rng::Purpose::kPrior);
  const auto root = ParticleBelief::sample(UniformBoxPrior(v2(0, 0), v2(1, 1)), 400, ps);
  for (auto resampling : {R::kAlways, R::kWhenEssBelow}) {
    for (auto precision : {KernelPrecision::kDouble, KernelPrecision::kFloat}) {
      for (const RewardSpec& reward : {RewardSpec::entropy(), RewardSpec::goal_distance(v2(3, 1))}) {
        const Problem pr = beacon_problem(resampling, precision, reward);
        for (auto [n, m] : {std::pair{10, 50}, std::pair{25, 50}, std::pair{30, 3}, std::pair{7, 13}}) {
          const ParticleBelief root_n = simplified_root(root, n, 5);
          std::vector<double> got(static_cast<std::size_t>(m));
          FilterCounters c_got, c_want;
          simplified_returns_a(pr, root_n, actions, observations, 5, 1, 17, m, got.data(), &c_got);
          for (int r = 0; r < m; ++r) {
            rng::Stream s(5, rng::Purpose::kReplicate,
                          {1, 17, static_cast<std::uint64_t>(n), static_cast<std::uint64_t>(r)});
            double want = 0;
            for (double rho : simplified_rewards_along(pr, root_n, actions, observations, s, &c_want)) want += rho;
            ASSERT_EQ(std::bit_cast<std::uint64_t>(got[static_cast<std::size_t>(r)]), std::bit_cast<std::uint64_t>(want))
                << "n " << n << " m " << m << " r " << r << ": " << got[static_cast<std::size_t>(r)] << " vs " << want;
          }
          for (const auto& f : kFilterCounterFields) EXPECT_EQ(c_got.*f.member, c_want.*f.member) << f.name;
          EXPECT_EQ(c_got.updates, static_cast<long long>(m) * 6);
        }
      }
    }
  }
}

namespace {
// Bit-for-bit equality of two arrays of doubles (NaN-safe, -0 != +0).
template <class A, class B>
void expect_same_bits(const A& got, const B& want, const char* what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(got.size()); ++i)
    ASSERT_EQ(std::bit_cast<std::uint64_t>(got.data()[i]), std::bit_cast<std::uint64_t>(want.data()[i]))
        << what << " [" << i << "]: " << got.data()[i] << " vs " << want.data()[i];
}

void expect_same_step(const FilterStep& got, const FilterStep& want) {
  ASSERT_EQ(got.prior.particles().rows(), want.prior.particles().rows());
  ASSERT_EQ(got.prior.particles().cols(), want.prior.particles().cols());
  ASSERT_EQ(got.posterior.particles().cols(), want.posterior.particles().cols());
  expect_same_bits(got.prior.particles().reshaped(), want.prior.particles().reshaped(), "prior particles");
  expect_same_bits(got.prior.weights(), want.prior.weights(), "prior weights");
  expect_same_bits(got.posterior.particles().reshaped(), want.posterior.particles().reshaped(), "posterior particles");
  expect_same_bits(got.posterior.weights(), want.posterior.weights(), "posterior weights");
  expect_same_bits(got.log_likelihood, want.log_likelihood, "log_likelihood");
  expect_same_bits(got.action, want.action, "action");
  expect_same_bits(got.observation, want.observation, "observation");
  EXPECT_EQ(std::bit_cast<std::uint64_t>(got.log_evidence), std::bit_cast<std::uint64_t>(want.log_evidence));
  EXPECT_EQ(got.report.resampled, want.report.resampled);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(got.report.posterior_ess), std::bit_cast<std::uint64_t>(want.report.posterior_ess));
  EXPECT_EQ(got.report.max_log_likelihood, want.report.max_log_likelihood);
  EXPECT_EQ(got.report.likelihood_underflow, want.report.likelihood_underflow);
  EXPECT_EQ(got.report.no_support, want.report.no_support);
  EXPECT_EQ(got.report.ess_collapse, want.report.ess_collapse);
  EXPECT_EQ(got.report.variance_floor_hits, want.report.variance_floor_hits);
}
}  // namespace

// The reusing variants give what the allocating ones give: the same indices (for growing and
// shrinking populations, k = 0 and k = n, the per-thread permutation restored between calls)
// and, field by field, the same bits of the subsampled step, into one FilterStep reused across
// subset sizes, with unequal and with equal prior weights, and on the no-support branch.
TEST(Subsample, IntoVariantsEqualTheAllocatingOnes) {
  std::vector<int> got;
  for (auto [n, k] : {std::pair{300, 40}, std::pair{1500, 25}, std::pair{50, 50}, std::pair{7, 0}, std::pair{300, 40},
                      std::pair{1, 1}, std::pair{1500, 175}}) {
    for (std::uint64_t key = 0; key < 3; ++key) {
      rng::Stream s1(4, rng::Purpose::kSubsample, {key, static_cast<std::uint64_t>(n)}), s2 = s1;
      draw_without_replacement_into(n, k, s1, got);
      EXPECT_EQ(got, draw_without_replacement(n, k, s2)) << n << " " << k;
      EXPECT_EQ(s1.below(1u << 30), s2.below(1u << 30));  // the same draws consumed
    }
  }
  rng::Stream bad(1, rng::Purpose::kSubsample);
  EXPECT_THROW(draw_without_replacement_into(5, 6, bad, got), Error);
  for (int r = 0; r < 5; ++r) {
    subsample_indices_into(300, 40, 9, 0, 17, r, got);
    EXPECT_EQ(got, subsample_indices(300, 40, 9, 0, 17, r));
    subsample_indices_into(1500, 25, 9, 1, 3, r, got);
    EXPECT_EQ(got, subsample_indices(1500, 25, 9, 1, 3, r));
  }

  FilterStep st = beacon_step(300, 2);  // unequal prior weights
  ASSERT_LT(st.prior.weights().minCoeff(), st.prior.weights().maxCoeff());
  FilterStep out;
  for (int n : {40, 10, 40, 300, 2, 60}) {
    for (int r = 0; r < 3; ++r) {
      const auto idx = subsample_indices(300, n, 9, 0, 17, r);
      subsample_step_into(out, st, idx);
      expect_same_step(out, subsample_step(st, idx));
    }
  }
  // Equal prior weights, as after resampling (the tree's steps).
  FilterStep eq = st;
  eq.prior.set_weights(Eigen::VectorXd::Ones(300));
  for (int n : {25, 175}) {
    const auto idx = subsample_indices(300, n, 9, 1, 4, 0);
    subsample_step_into(out, eq, idx);
    expect_same_step(out, subsample_step(eq, idx));
  }
  // No support on the subset: every kept log-likelihood is -inf.
  FilterStep ns = st;
  for (int i = 0; i < 150; ++i) ns.log_likelihood[i] = -std::numeric_limits<double>::infinity();
  std::vector<int> low(30);
  for (int k = 0; k < 30; ++k) low[static_cast<std::size_t>(k)] = 149 - 5 * k;
  subsample_step_into(out, ns, low);
  const FilterStep want = subsample_step(ns, low);
  ASSERT_TRUE(want.report.no_support);
  expect_same_step(out, want);
  EXPECT_THROW(subsample_step_into(out, st, std::vector<int>{0, 300}), Error);
  EXPECT_THROW(subsample_step_into(out, st, std::vector<int>{}), Error);
}

// (b) with the m subsets of one belief evaluated together (simplified_rewards_b) gives, subset by
// subset, the bits of one subsample_step + reward each: the replicate-lane kernel (small n, groups
// of two lane blocks, m not a multiple of the group), one kernel call per subset (large n, m = 2,
// 3), both precisions, equal (resampled) and unequal prior weights, and rewards other than the
// entropy (the one-at-a-time fallback).
TEST(SimplifiedRewardsB, SubsetsTogetherSameBitsAsOneAtATime) {
  using R = ParticleFilterParams::Resampling;
  const int N = 400;
  for (auto resampling : {R::kAlways, R::kWhenEssBelow}) {
    for (auto precision : {KernelPrecision::kDouble, KernelPrecision::kFloat}) {
      const int lanes2 = 2 * detail::replicate_kernel_lanes(precision);
      for (const RewardSpec& reward :
           {RewardSpec::entropy(), RewardSpec::goal_distance(v2(3, 1)),
            RewardSpec::custom_reward([](const FilterStep& s) { return s.posterior.mean()[0] - s.log_evidence; })}) {
        Problem pr = beacon_problem(resampling, precision, reward);
        pr.filter.ess_fraction = 1e-9;  // kWhenEssBelow keeps the unequal weights of the first step
        rng::Stream s(11, rng::Purpose::kPrior);
        auto b = ParticleBelief::sample(pr.prior, N, s);
        const auto st0 = particle_filter_step(b, v2(1, 0), v2(1.6, 0.4), pr.transition, pr.observation, s, pr.filter);
        const auto st = particle_filter_step(st0.posterior, v2(1, 0.1), v2(2.5, 0.5), pr.transition, pr.observation, s,
                                             pr.filter);
        if (resampling == R::kWhenEssBelow) {
          ASSERT_LT(st.prior.weights().minCoeff(), st.prior.weights().maxCoeff());
        }
        int batched = 0;
        for (auto [n, m] : {std::pair{10, 50}, std::pair{25, 50}, std::pair{7, 13}, std::pair{25, 17},
                            std::pair{4, lanes2 + 1}, std::pair{30, 3}, std::pair{175, 50}, std::pair{60, 2},
                            std::pair{N, 2}}) {
          batched += reward.kind == RewardSpec::Kind::kEntropy &&
                     detail::replicate_lanes_pay(std::min(lanes2, m), n, n, precision);
          std::vector<double> got(static_cast<std::size_t>(m));
          simplified_rewards_b(pr, st, n, 5, 1, 23, m, got.data());
          for (int r = 0; r < m; ++r) {
            const double want = pr.reward(subsample_step(st, subsample_indices(N, n, 5, 1, 23, r)), pr.transition);
            ASSERT_EQ(std::bit_cast<std::uint64_t>(got[static_cast<std::size_t>(r)]), std::bit_cast<std::uint64_t>(want))
                << "n " << n << " m " << m << " r " << r << ": " << got[static_cast<std::size_t>(r)] << " vs " << want;
          }
        }
        // The batched path is exercised wherever the CPU's lanes make it pay (4 or more lanes).
        if (reward.kind == RewardSpec::Kind::kEntropy && lanes2 >= 8) {
          EXPECT_GE(batched, 4);
        }
      }
    }
  }
}

// A reward that splits, rho = -E|x - g| - lambda H: the simplification keeps the state term exact.
// (b): each subset's reward is the N-particle step's state term plus the entropy term on the
// subset, and its spread over the subsets is the entropy term's alone. (a): each replicate's
// return is the sum of the tree nodes' N-particle state terms plus the return of the entropy term
// alone on the n-particle filter, summed depth by depth. And the split adds up: rho(b) =
// state_part(b) + simplified_part()(b) within rounding.
TEST(SimplifiedRewards, AWeightedRewardKeepsItsStateTermExact) {
  using K = RewardSpec::Kind;
  const Vector goal = v2(3, 1);
  const RewardSpec weighted = RewardSpec::weighted({{K::kGoalDistance, 1.0}, {K::kEntropy, 0.5}}, goal);
  ASSERT_TRUE(weighted.splits());
  EXPECT_FALSE(RewardSpec::entropy().splits());
  EXPECT_FALSE(RewardSpec::weighted({{K::kGoalDistance, 1.0}, {K::kEntropy, 0.0}}, goal).splits());
  const Problem pr = beacon_problem(ParticleFilterParams::Resampling::kAlways, KernelPrecision::kDouble, weighted);
  const int N = 400;
  rng::Stream s(11, rng::Purpose::kPrior);
  auto b = ParticleBelief::sample(pr.prior, N, s);
  const auto st = particle_filter_step(b, v2(1, 0), v2(1.6, 0.4), pr.transition, pr.observation, s, pr.filter);
  const double state = pr.reward.state_part(st, pr.transition);
  EXPECT_EQ(state, GoalDistanceReward(goal)(st));  // weight 1: the term itself
  EXPECT_NEAR(pr.reward(st, pr.transition), state + pr.reward.simplified_part()(st, pr.transition), 1e-12);
  const RewardSpec entropy_part = pr.reward.simplified_part();
  for (auto [n, m] : {std::pair{10, 50}, std::pair{25, 17}, std::pair{60, 2}}) {
    std::vector<double> got(static_cast<std::size_t>(m));
    simplified_rewards_b(pr, st, n, 5, 1, 23, m, got.data());
    for (int r = 0; r < m; ++r) {
      const double want = state + entropy_part(subsample_step(st, subsample_indices(N, n, 5, 1, 23, r)), pr.transition);
      EXPECT_DOUBLE_EQ(got[static_cast<std::size_t>(r)], want) << "n " << n << " r " << r;
    }
  }
  // (a) along a tree's history.
  TreeParams tp;
  tp.horizon = 3;
  tp.root_observations = 4;
  const Policy pol = Policy::open_loop({v2(1, 0), v2(1, 0), v2(0.5, 0.5)}, "right");
  const auto forest = build_coupled_forest(pr, {pol}, b, tp, 9);
  Problem entropy_only = pr;
  entropy_only.reward = entropy_part;
  const ParticleBelief root_n = simplified_root(b, 25, 5);
  for (int i = 0; i < forest[0].leaf_count(); ++i) {
    const auto path = forest[0].path(i);
    double exact_state = 0;
    for (int node : path) {
      const TreeNode& nd = forest[0].nodes[static_cast<std::size_t>(node)];
      EXPECT_NE(nd.state_reward, 0.0);  // filled by the build: -E|x - g| < 0 on a spread belief
      exact_state += nd.state_reward;
    }
    std::vector<double> got(6), ent(6);
    simplified_returns_a(pr, root_n, forest[0], path, 5, 0, i, 6, got.data());
    simplified_returns_a(entropy_only, root_n, forest[0], path, 5, 0, i, 6, ent.data());
    for (int r = 0; r < 6; ++r) EXPECT_NEAR(got[static_cast<std::size_t>(r)], exact_state + ent[static_cast<std::size_t>(r)], 1e-9);
  }
}
