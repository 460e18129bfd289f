#pragma once
// PFT-DPW: online tree search over particle beliefs (Sunberg & Kochenderfer 2018, the
// "particle filter tree" with double progressive widening; ParticleFilterTrees.jl), with the
// belief-dependent reward computed in one of three ways (PftRewardMode):
//   full        rho = -H on all C particles of each belief (O(C^2) per belief);
//   bounds      SITH-PFT (Sztyglic, Zhitnikov & Indelman): each belief holds an interval
//               [lo, hi] of its reward, refined to the exact reward only where a UCB decision
//               cannot tell its best child from the intervals. The interval (PftBounds): the
//               local bounds (each particle's kernel sum over the means within r motion standard
//               deviations, the rest bounded by the density at r: bounds/entropy_local.hpp) or
//               the subset bounds from n of the C particles (bounds/entropy_analytic.hpp). The
//               same tree (every visit count) and the same action as `full` with the same seed,
//               with probability one (docs/DECISIONS.md, "planner.kind = pft");
//   simplified  the reward on a subset of n particles (no guarantee).
//
// One iteration (a simulation) from the root: at a belief node b of depth d < depth, action
// progressive widening (a new action when |A(b)| <= k_a N(b)^alpha_a), UCB1 over b's actions
// (an action never tried first; else argmax Q + c sqrt(ln N(b) / N(b, a))), then observation
// progressive widening at (b, a) (a new belief when |children| <= k_o N(b, a)^alpha_o: the
// particle filter's step from b with an observation drawn through one propagated particle; else
// one of the existing children uniformly); a new belief ends the simulation with its leaf value
// (zero, or a rollout with uniformly drawn actions to the depth limit). The returns are
// undiscounted unless `discount` < 1.
//
// Values: the sum of the returns of the simulations through (b, a) is S(b, a) = sum over its
// children u of T(u), T(u) = N(u) r(u) + discount (L(u) + sum_a' S(u, a')), L(u) u's leaf value:
// the same numbers a running mean accumulates, but a fixed function of the tree's rewards,
// recomputed along the path after each simulation. With non-negative coefficients and IEEE
// rounding monotone, the formula evaluated on the intervals' ends brackets the formula's bits on
// the exact rewards; that is what lets `bounds` reproduce `full` bit for bit (docs/DECISIONS.md).
//
// Randomness: keyed streams only, (seed, Purpose::kPlanner, {what, iteration, depth}), so the
// search is a function of (problem, root belief, params, seed): the same tree and bytes for any
// thread count. The search runs on the calling thread; the entropy kernels use `threads`
// (their sums run in index order: no thread count changes a bit). A time limit makes the number
// of iterations, and so the result, depend on the machine's speed; iteration-count runs do not.
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/core/names.hpp"
#include "ploss/core/types.hpp"
#include "ploss/problem/problem.hpp"

namespace ploss {

enum class PftRewardMode { kFull, kBounds, kSimplified };
// planner.reward_mode's names.
inline constexpr NameTable<PftRewardMode, 3> kPftRewardModeNames{{{PftRewardMode::kFull, "full"},
                                                                  {PftRewardMode::kBounds, "bounds"},
                                                                  {PftRewardMode::kSimplified, "simplified"}}};
inline std::string to_string(PftRewardMode m) { return std::string(name_of(kPftRewardModeNames, m)); }

// bounds' first interval on a reward.
enum class PftBounds {
  kLocal,   // the cutoff windows (bounds/entropy_local.hpp): needs an isotropic Gaussian transition
  kSubset,  // a uniform subset of n = planner.subset particles (entropy_kernel_bounds)
};
// planner.bounds' names.
inline constexpr NameTable<PftBounds, 2> kPftBoundsNames{{{PftBounds::kLocal, "local"}, {PftBounds::kSubset, "subset"}}};
inline std::string to_string(PftBounds b) { return std::string(name_of(kPftBoundsNames, b)); }

// A new belief's leaf value estimate.
enum class PftLeaf {
  kZero,     // 0
  kRollout,  // the rewards of a rollout with uniformly drawn actions down to the depth limit
};
// planner.leaf's names.
inline constexpr NameTable<PftLeaf, 2> kPftLeafNames{{{PftLeaf::kZero, "zero"}, {PftLeaf::kRollout, "rollout"}}};
inline std::string to_string(PftLeaf l) { return std::string(name_of(kPftLeafNames, l)); }

// The search's parameters ([planner] keys; ParticleFilterTrees.jl's names and defaults where
// they mean the same: tree_queries, max_time, max_depth, c, k_a, alpha_a, k_o, alpha_o,
// n_particles).
struct PftParams {
  PftRewardMode reward_mode = PftRewardMode::kFull;  // planner.reward_mode
  int iterations = 1000;            // planner.iterations (tree_queries); 0: the time limit alone
  double time_limit_s = 0.0;        // planner.time_limit_s (max_time); 0: none
  int depth = 20;                   // planner.depth (max_depth), >= 1
  double discount = 1.0;            // planner.discount, in (0, 1]
  double exploration = 1.0;         // planner.exploration (c), >= 0
  double k_action = 5.0;            // planner.k_action (k_a), > 0
  double alpha_action = 0.0;        // planner.alpha_action (alpha_a), in [0, 1)
  double k_observation = 10.0;      // planner.k_observation (k_o), > 0
  double alpha_observation = 0.0;   // planner.alpha_observation (alpha_o), in [0, 1)
  int particles = 100;              // planner.particles (C, n_particles), >= 2
  int subset = 25;                  // planner.subset: n of bounds' subset interval and of simplified, in [1, C]
  PftBounds bounds = PftBounds::kLocal;  // planner.bounds: bounds' first interval
  double bounds_cutoff = 5.0;       // planner.bounds_cutoff: r of the local bounds, in motion std devs, in (0, 100]
  PftLeaf leaf = PftLeaf::kZero;    // planner.leaf
  std::vector<Vector> actions;      // planner.actions: a discrete set, or
  Vector action_low, action_high;   // planner.action_low / action_high: a box of continuous actions
  std::uint64_t seed = 1;           // the streams' seed

  // Throws Error naming the key (planner.<key>), its value and what is allowed; action_dim is the
  // transition's action dimension (the state's).
  void validate(int action_dim) const;
  bool continuous() const { return actions.empty(); }
};

// Throws Error naming planner.reward_mode (planner.bounds) unless the problem allows p.reward_mode
// (p.bounds): bounds needs the entropy reward in double precision and, for the local bounds, an
// isotropic Gaussian transition, for the subset bounds a transition with max_log_pdf().
void check_pft_fits(const Problem& problem, const PftParams& p);

// One of the root's actions after the search.
struct PftChild {
  Vector action;
  int visits = 0;
  int observations = 0;  // its belief children (observation widening)
  double value = 0;  // Q = S / N: bounds' midpoint of [lower, upper] while they differ
  double lower = 0, upper = 0;  // the interval on Q (full and simplified: lower = upper = value)
};

struct PftStats {
  int iterations = 0;                 // simulations run
  bool time_limited = false;          // the time limit stopped the search
  long long beliefs = 0;              // belief nodes made (the root excluded)
  long long exact_rewards = 0;        // rewards computed on all C particles (rollouts included)
  long long subset_rewards = 0;       // intervals (bounds) or simplified rewards on fewer particles
  long long refinements = 0;          // bounds: intervals a UCB choice made exact
  long long local_exact = 0;          // bounds = local: rewards computed exactly at once (windows too wide to pay)
  long long kernel_terms = 0;         // transition-density evaluations of the rewards (a cost model)
  std::vector<long long> beliefs_per_depth;  // [d]: belief nodes of depth d (the root at 0)
  std::vector<long long> visits_per_depth;   // [d]: simulations that reached depth d
  double reward_s = 0;                // seconds in the rewards (and refinements)
  double time_s = 0;                  // the whole search
};

struct PftResult {
  int chosen = -1;      // index into children: argmax Q (the first on ties)
  Vector action;        // children[chosen].action
  std::vector<PftChild> children;  // the root's actions, in the order they were added
  PftStats stats;
};

// The search from `root` (resampled to C = p.particles particles with the low-variance resampler
// from stream (p.seed, kPlanner, {0}) when it holds another number, else used as it is).
// threads: the entropy kernels' threads (<= 0: OpenMP's default); when *cancel becomes true the
// search throws Cancelled between simulations. Throws Error on bad params (validate,
// check_pft_fits) or a root of the wrong dimension.
PftResult pft_search(const Problem& problem, const ParticleBelief& root, const PftParams& p, int threads = 0,
                     const std::atomic<bool>* cancel = nullptr);

}  // namespace ploss
