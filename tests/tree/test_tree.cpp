// Coupled extended belief trees: the shape follows the dwindle rule, depth-1 draws are shared by
// both trees, histories are paired, n_b > 1 gives distinct posteriors, closed-loop policies see
// the node's belief.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "ploss/core/error.hpp"
#include "ploss/models/linear_gaussian_motion.hpp"
#include "ploss/models/linear_gaussian_observation.hpp"
#include "ploss/models/priors.hpp"
#include "ploss/tree/belief_tree.hpp"

namespace {
using namespace ploss;

Vector v2(double a, double b) {
  Vector v(2);
  v << a, b;
  return v;
}

// Linear-Gaussian world: with the identity sensor, shared noise makes z - a identical across trees.
Problem lg_problem() {
  return Problem{LinearGaussianMotion(2, 0.1), LinearGaussianObservation::identity(2, 0.2),
                 UniformBoxPrior(v2(0, 0), v2(1, 1)), RewardSpec::entropy(), ParticleFilterParams{}, "lg"};
}

ParticleBelief root_belief(int n) {
  rng::Stream s(5, rng::Purpose::kPrior);
  return ParticleBelief::sample(UniformBoxPrior(v2(0, 0), v2(1, 1)), n, s);
}

Policy constant(const Vector& a, int L) { return Policy::open_loop(std::vector<Vector>(static_cast<std::size_t>(L), a)); }
}  // namespace

TEST(Tree, DwindleRule) {
  TreeParams p;
  p.root_observations = 6;
  p.dwindle = 2.0;
  p.horizon = 4;
  // n_z(2) = floor(6 / (1 * 2)) = 3, n_z(3) = floor(6 / 4) = 1, n_z(4) = max(1, floor(6 / 6)) = 1.
  EXPECT_EQ(observations_at_depth(p, 1), 6);
  EXPECT_EQ(observations_at_depth(p, 2), 3);
  EXPECT_EQ(observations_at_depth(p, 3), 1);
  EXPECT_EQ(observations_at_depth(p, 4), 1);
  p.root_observations = 500;
  p.dwindle = 1e9;  // the default: one observation per belief below depth 1
  EXPECT_EQ(observations_at_depth(p, 2), 1);
  p.root_observations = 10;
  p.dwindle = 0.5;  // n_z(3) = floor(10 / (2 * 0.5)) = 10
  EXPECT_EQ(observations_at_depth(p, 3), 10);
  p.dwindle = 0;
  EXPECT_THROW(p.validate(), Error);
}

TEST(Tree, ShapeAndPairedHistories) {
  TreeParams p;
  p.horizon = 3;
  p.root_observations = 4;
  p.dwindle = 2.0;                 // n_z = 4, 2, 1
  p.beliefs_per_observation = 2;   // n_b
  const auto trees = build_coupled_trees(lg_problem(), constant(v2(1, 0), 3), constant(v2(0, 1), 3), root_belief(100), p, 1);
  for (const auto& t : trees) {
    EXPECT_EQ(t.level_offset[1] - t.level_offset[0], 1);
    EXPECT_EQ(t.level_offset[2] - t.level_offset[1], 4 * 2);
    EXPECT_EQ(t.level_offset[3] - t.level_offset[2], 4 * 2 * 2 * 2);
    EXPECT_EQ(t.leaf_count(), 4 * 2 * 2 * 2 * 1 * 2);
    for (int i = 0; i < t.leaf_count(); ++i) {
      const auto path = t.path(i);
      ASSERT_EQ(path.size(), 3u);
      for (int l = 0; l < 3; ++l) EXPECT_EQ(t.nodes[static_cast<std::size_t>(path[static_cast<std::size_t>(l)])].depth, l + 1);
      for (int l = 1; l < 3; ++l)
        EXPECT_EQ(t.nodes[static_cast<std::size_t>(path[static_cast<std::size_t>(l)])].parent, path[static_cast<std::size_t>(l - 1)]);
    }
  }
  EXPECT_EQ(trees[0].leaf_count(), trees[1].leaf_count());
}

// eq: observations_creation: the depth-1 generating states are the same draws from b_k for both
// trees (same index, same noise), propagated with each tree's own action; below depth 1 the
// trees draw independently.
TEST(Tree, DepthOneDrawsAreShared) {
  TreeParams p;
  p.horizon = 2;
  p.root_observations = 30;
  const Vector a0 = v2(1, 0), a1 = v2(0, 1);
  const auto trees = build_coupled_trees(lg_problem(), constant(a0, 2), constant(a1, 2), root_belief(200), p, 3);
  int differ_below = 0;
  for (int k = 0; k < 30; ++k) {
    const auto& n0 = trees[0].nodes[static_cast<std::size_t>(trees[0].level_offset[1] + k)];
    const auto& n1 = trees[1].nodes[static_cast<std::size_t>(trees[1].level_offset[1] + k)];
    EXPECT_EQ(n0.generating_index, n1.generating_index);
    EXPECT_TRUE((n0.generating_state - a0).isApprox(n1.generating_state - a1, 1e-12));
    EXPECT_TRUE((n0.observation - a0).isApprox(n1.observation - a1, 1e-12));  // identity sensor, shared noise
    const auto& m0 = trees[0].nodes[static_cast<std::size_t>(trees[0].level_offset[2] + k)];
    const auto& m1 = trees[1].nodes[static_cast<std::size_t>(trees[1].level_offset[2] + k)];
    differ_below += !(m0.generating_state - a0).isApprox(m1.generating_state - a1, 1e-6);
  }
  EXPECT_EQ(differ_below, 30);
  // The depth-1 draws are without replacement.
  std::set<int> idx;
  for (int k = 0; k < 30; ++k) idx.insert(trees[0].nodes[static_cast<std::size_t>(trees[0].level_offset[1] + k)].generating_index);
  EXPECT_EQ(idx.size(), 30u);
}

TEST(Tree, ExtendedPosteriorsAreDistinct) {
  TreeParams p;
  p.horizon = 1;
  p.root_observations = 5;
  p.beliefs_per_observation = 3;
  int checked = 0;
  auto visit = [&](const TreeLevel& level) {
    for (int pol = 0; pol < 2; ++pol) {
      const auto& steps = *level.steps[static_cast<std::size_t>(pol)];
      for (int o = 0; o < 5; ++o) {
        const auto& a = steps[static_cast<std::size_t>(o * 3)];
        const auto& b = steps[static_cast<std::size_t>(o * 3 + 1)];
        EXPECT_EQ(a.observation, b.observation);  // same observation ...
        EXPECT_NE(a.posterior.particles(), b.posterior.particles());  // ... independent psi_st runs
        ++checked;
      }
    }
  };
  build_coupled_trees(lg_problem(), constant(v2(1, 0), 1), constant(v2(0, 1), 1), root_belief(100), p, 4, visit);
  EXPECT_EQ(checked, 10);
}

// A closed-loop policy is asked with the belief of the node that acts.
TEST(Tree, ClosedLoopPolicySeesTheNodeBelief) {
  TreeParams p;
  p.horizon = 3;
  p.root_observations = 4;
  const Policy toward_origin = Policy::closed_loop([](const ParticleBelief& b, int) -> Vector { return -0.5 * b.mean(); }, 2,
                                                   "toward-origin");
  std::map<int, Vector> posterior_mean;  // node -> mean of its posterior (policy 0)
  auto visit = [&](const TreeLevel& level) {
    const auto& steps = *level.steps[0];
    for (std::size_t k = 0; k < steps.size(); ++k) posterior_mean[level.offset[0] + static_cast<int>(k)] = steps[k].posterior.mean();
  };
  const auto root = root_belief(150);
  const auto trees = build_coupled_trees(lg_problem(), toward_origin, constant(v2(1, 0), 3), root, p, 6, visit);
  for (const auto& node : trees[0].nodes) {
    if (node.depth == 0) continue;
    const Vector expect = node.depth == 1 ? Vector(-0.5 * root.mean()) : Vector(-0.5 * posterior_mean.at(node.parent));
    EXPECT_TRUE(node.action.isApprox(expect, 1e-14));
  }
}

TEST(Tree, RejectsBadInput) {
  TreeParams p;
  p.horizon = 3;
  p.root_observations = 4;
  const auto root = root_belief(50);
  EXPECT_THROW(build_coupled_trees(lg_problem(), constant(v2(1, 0), 2), constant(v2(0, 1), 3), root, p, 1), Error);  // too short
  p.root_observations = 51;  // more than N drawn without replacement
  EXPECT_THROW(build_coupled_trees(lg_problem(), constant(v2(1, 0), 3), constant(v2(0, 1), 3), root, p, 1), Error);
  p.root_observations = 4;
  Vector a3 = Vector::Zero(3);
  EXPECT_THROW(build_coupled_trees(lg_problem(), constant(a3, 3), constant(v2(0, 1), 3), root, p, 1), Error);
}

TEST(Tree, DrawWithoutReplacement) {
  rng::Stream s(1, rng::Purpose::kTreeDraw);
  const auto all = draw_without_replacement(20, 20, s);
  EXPECT_EQ(std::set<int>(all.begin(), all.end()).size(), 20u);  // a permutation
  const auto some = draw_without_replacement(1000, 10, s);
  EXPECT_EQ(std::set<int>(some.begin(), some.end()).size(), 10u);
  for (int v : some) EXPECT_TRUE(v >= 0 && v < 1000);
  EXPECT_THROW(draw_without_replacement(3, 4, s), Error);
  // The first draw is uniform: each of 5 values within 5 binomial sd over 20000 streams.
  std::vector<int> count(5, 0);
  for (std::uint64_t k = 0; k < 20000; ++k) {
    rng::Stream t(k, rng::Purpose::kTreeDraw);
    ++count[static_cast<std::size_t>(draw_without_replacement(5, 2, t)[0])];
  }
  for (int c : count) EXPECT_NEAR(c, 4000, 5 * std::sqrt(20000 * 0.2 * 0.8));
}

// A build restricted to some histories (`only`) gives their beliefs the same bits as the full
// build, and builds nothing else; the marked set of nodes_on_histories is exactly the union of
// those histories' paths and the root (branching tree: n_z = 4, 2, 1 and n_b = 2).
TEST(Tree, RestrictedBuildHasTheSameBitsOnItsHistories) {
  TreeParams p;
  p.horizon = 3;
  p.root_observations = 4;
  p.dwindle = 2.0;
  p.beliefs_per_observation = 2;
  const std::vector<Policy> pols{constant(v2(1, 0), 3), constant(v2(0, 1), 3)};
  std::vector<std::vector<double>> full_z, part_z;
  std::map<int, double> full_reward;
  auto remember = [](std::vector<std::vector<double>>& out) {
    return [&out](const TreeLevel& level) {
      for (const auto* steps : level.steps)
        for (const auto& st : *steps) out.push_back(std::vector<double>(st.posterior.particles().data(),
                                                                        st.posterior.particles().data() +
                                                                            st.posterior.particles().size()));
    };
  };
  const auto full = build_coupled_forest(lg_problem(), pols, root_belief(100), p, 1, remember(full_z));
  const std::vector<int> leaves{3, 17, 30};
  const auto mask = nodes_on_histories(p, leaves);
  std::vector<char> expect(full[0].nodes.size(), 0);
  expect[0] = 1;
  for (int i : leaves)
    for (int node : full[0].path(i)) expect[static_cast<std::size_t>(node)] = 1;
  EXPECT_EQ(mask, expect);
  const auto part = build_coupled_forest(lg_problem(), pols, root_belief(100), p, 1, remember(part_z), 0, &mask);
  ASSERT_EQ(part_z.size(), full_z.size());
  int built = 0;
  for (std::size_t t = 0; t < full.size(); ++t)
    for (std::size_t node = 1; node < full[t].nodes.size(); ++node) {
      if (!mask[node]) {
        EXPECT_EQ(part[t].nodes[node].observation.size(), 0) << "node " << node << " was built";
        continue;
      }
      ++built;
      EXPECT_EQ(part[t].nodes[node].observation, full[t].nodes[node].observation) << "node " << node;
      EXPECT_EQ(part[t].nodes[node].generating_index, full[t].nodes[node].generating_index);
    }
  EXPECT_EQ(built, 2 * 3 * 3);  // two trees, three histories of depth 3, no shared node below the root
  // The posteriors themselves, in the visitor's order (levels, then trees, then positions).
  for (std::size_t k = 0; k < full_z.size(); ++k)
    if (!part_z[k].empty()) {
      EXPECT_EQ(part_z[k], full_z[k]) << "step " << k;
    }
}

// Every step the visitor sees is psi_st of its parent's posterior with the node's streams, bit for
// bit, where a belief's step is computed in place over its parent's (one child), where parents
// have several children, and both in one tree; two threads. Children per belief at depths 1..4:
// 3, 1, 1, 1 (the paper's shape); 3, 2, 1, 1 (n_z = floor(3 / (1.5 (l - 1)))); 6, 4, 2, 2 (n_b = 2).
TEST(Tree, StepsInPlaceAreTheFilterStepsOfTheirParents) {
  for (const auto& [dwindle, nb] : std::vector<std::pair<double, int>>{{1e9, 1}, {1.5, 1}, {1.5, 2}}) {
    TreeParams p;
    p.horizon = 4;
    p.root_observations = 3;
    p.dwindle = dwindle;
    p.beliefs_per_observation = nb;
    const std::vector<Policy> pols{constant(v2(1, 0), 4), constant(v2(0, 1), 4)};
    const auto root = root_belief(120);
    const Problem problem = lg_problem();
    std::vector<std::map<int, FilterStep>> seen(2);  // copies: the build reuses the steps' storage
    auto visit = [&](const TreeLevel& level) {
      for (std::size_t t = 0; t < 2; ++t)
        for (std::size_t k = 0; k < level.steps[t]->size(); ++k)
          seen[t][level.offset[t] + static_cast<int>(k)] = (*level.steps[t])[k];
    };
    const auto trees = build_coupled_forest(problem, pols, root, p, 9, visit, 2);
    int checked = 0;
    for (std::size_t t = 0; t < 2; ++t)
      for (std::size_t node = 1; node < trees[t].nodes.size(); ++node) {
        const TreeNode& tn = trees[t].nodes[node];
        const ParticleBelief& parent = tn.parent == 0 ? root : seen[t].at(tn.parent).posterior;
        rng::Stream fs(9, rng::Purpose::kTransition,
                       {t, static_cast<std::uint64_t>(tn.depth), static_cast<std::uint64_t>(node)});
        const FilterStep ref =
            particle_filter_step(parent, tn.action, tn.observation, problem.transition, problem.observation, fs);
        const FilterStep& got = seen[t].at(static_cast<int>(node));
        EXPECT_EQ(got.prior.particles(), ref.prior.particles());
        EXPECT_EQ(got.prior.weights(), ref.prior.weights());
        EXPECT_EQ(got.posterior.particles(), ref.posterior.particles());
        EXPECT_EQ(got.posterior.weights(), ref.posterior.weights());
        EXPECT_EQ(got.log_likelihood, ref.log_likelihood);
        EXPECT_EQ(got.log_evidence, ref.log_evidence);
        EXPECT_EQ(got.action, tn.action);
        EXPECT_EQ(got.observation, tn.observation);
        ++checked;
      }
    EXPECT_EQ(checked, 2 * (static_cast<int>(trees[0].nodes.size()) - 1));
  }
}
