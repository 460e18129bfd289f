#pragma once
// The extended belief tree (appendix app:TreesCompl; docs/METHOD.md) and the two coupled trees of the
// candidate policies pi and pi'.
//
// Shape: the root (depth 0) is b_k. A belief at depth l generates n_z(l + 1) observations, each
// from a state drawn without replacement (Fisher-Yates, early termination) from the resampled
// belief, propagated through T with the policy's action, and observed through O; each
// observation gets n_b posterior beliefs, independent runs of psi_st ("extended": B is not a
// Dirac delta). n_z(1) is given and n_z(l) = max(1, floor(n_z(1) / ((l - 1) c))) for l >= 2.
// Every belief of depth l has the same number of children, so node indices are fixed by the
// shape: nodes of depth l occupy [level_offset[l], level_offset[l + 1]) in breadth-first order,
// children of a parent in (observation, posterior) order. Leaves are the histories; leaf i of
// pi's tree is paired with leaf i of pi''s.
//
// Coupling (eq: observations_creation): the states that generate the depth-1 observations, and
// their propagation and observation noise, come from one stream shared by both trees, so the two
// trees see the same draws from b_k (propagated with their own actions). Below depth 1 the trees
// use independent streams.
//
// Streams: observation generation at a parent uses (seed, kTreeDraw, {tree, depth, parent}),
// tree = 2 (shared) at the root and the policy index (0 for pi, 1 for pi') below; the posterior
// of a node uses (seed, kTransition, {policy, depth, node}). Results do not depend on threads.
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/problem/problem.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/policy/policy.hpp"

namespace ploss {

struct TreeParams {
  int horizon = 12;                  // L >= 1
  int root_observations = 500;       // n_z(1) >= 1
  double dwindle = 1e9;              // c > 0; the default makes n_z(l) = 1 for l >= 2 (the paper's runs)
  int beliefs_per_observation = 1;   // n_b >= 1
  void validate() const;             // throws Error naming the bad field
};

// n_z(l) for l >= 1 (the dwindle rule).
int observations_at_depth(const TreeParams& p, int l);
// Number of beliefs at depth l: prod_{k=1..l} n_z(k) n_b (1 at depth 0).
long long beliefs_at_depth(const TreeParams& p, int l);

struct TreeNode {
  int parent = -1;             // node index of the parent in the same tree (-1 for the root)
  int depth = 0;
  int observation_index = 0;   // which of the parent's observations
  int posterior_index = 0;     // which of that observation's n_b posteriors
  Vector action;               // the parent's action that led here (empty at the root)
  Vector observation;          // z (empty at the root)
  Vector generating_state;     // the propagated state x' that produced z
  int generating_index = -1;   // index of the drawn state in the parent's resampled set
  double reward = 0.0;         // rho of this belief with N particles (filled by the caller)
  double state_reward = 0.0;   // RewardSpec::state_part of this belief with N particles (0 unless
                               // the reward splits): what a simplified belief keeps exact
  UpdateReport report;         // of the psi_st run that made this belief
};

struct BeliefTree {
  std::vector<TreeNode> nodes;
  std::vector<int> level_offset;  // size horizon + 2
  int depth() const { return static_cast<int>(level_offset.size()) - 2; }
  int leaf_count() const { return level_offset.back() - level_offset[level_offset.size() - 2]; }
  // The node index of leaf i (history i).
  int leaf(int i) const { return level_offset[level_offset.size() - 2] + i; }
  // Node indices of history i, depth 1..L.
  std::vector<int> path(int leaf_index) const;
  // g = sum_l rho_l along history i (gamma = 1).
  double original_return(int leaf_index) const;
};

// What the per-level callback sees: the filter steps that made the new beliefs of depth `depth`
// in every tree (index p = the policy's), in node order (node index = offset[p] + position). The
// trees are mutable so that the caller can store rewards in TreeNode::reward.
struct TreeLevel {
  int depth = 0;
  std::vector<const std::vector<FilterStep>*> steps;
  std::vector<int> offset;
  std::vector<BeliefTree*> trees;
};
using TreeLevelVisitor = std::function<void(const TreeLevel&)>;

// Builds the coupled trees of pi (index 0) and pi' (index 1) from the root belief, level by
// level, calling `visit` once per depth 1..L while that level's filter steps are alive (the next
// level overwrites them: memory is one level's steps, not the whole tree; a belief with one child has
// its step computed in place over its parent's). threads <= 0: OpenMP's default.
// Throws Error on bad parameters, a policy too short for the horizon, or n_z > N.
std::array<BeliefTree, 2> build_coupled_trees(const Problem& problem, const Policy& pi, const Policy& pi_prime,
                                              const ParticleBelief& root, const TreeParams& params,
                                              std::uint64_t seed, const TreeLevelVisitor& visit = {},
                                              int threads = 0);

// The same for K >= 1 candidate policies: K coupled trees, all sharing the root's draws (the
// streams of tree p below the root carry p). build_coupled_trees is this with K = 2.
// Which beliefs lie on the histories `leaves` of a tree of shape `params`: mask[node] (the root
// included). Node indices are fixed by the shape, so this needs no tree.
std::vector<char> nodes_on_histories(const TreeParams& params, const std::vector<int>& leaves);

// only (optional, one entry per node index, the same for every tree): build only the beliefs
// marked (a marked node's parent must be marked); the others stay default-constructed, and their
// FilterSteps in the visitor's TreeLevel are empty. Every stream is keyed by its node, so a marked
// belief has the same bits as in the full build, at a share of its cost.
std::vector<BeliefTree> build_coupled_forest(const Problem& problem, const std::vector<Policy>& policies,
                                             const ParticleBelief& root, const TreeParams& params, std::uint64_t seed,
                                             const TreeLevelVisitor& visit = {}, int threads = 0,
                                             const std::vector<char>* only = nullptr);

// Throws Error (naming `what`) unless `tree` has the shape build_coupled_forest gives for
// `params`: the level offsets, every node's depth, parent, observation and posterior index, and
// vectors of the given dimensions (empty at the root). Values (rewards, reports) are not checked.
// For trees that come from outside the process, e.g. a checkpoint.
void check_tree_shape(const BeliefTree& tree, const TreeParams& params, int action_dim, int obs_dim, int state_dim,
                      int particles, const std::string& what);

// Draws k distinct indices of [0, n) by a Fisher-Yates shuffle stopped after k swaps, in draw
// order. Consumes k values of s.below. Throws Error if k > n or k < 0.
std::vector<int> draw_without_replacement(int n, int k, rng::Stream& s);
// The same indices into `out` (resized to k), without allocating once out has the capacity: the
// shuffle runs on a per-thread identity permutation of [0, n) whose k swaps are undone after the
// draw, so a call costs O(k), not O(n). For (b)'s m subsets per belief (simplified_rewards_b).
void draw_without_replacement_into(int n, int k, rng::Stream& s, std::vector<int>& out);

}  // namespace ploss
