#pragma once
// The simplification nu (section sec: spec; docs/METHOD.md): plan with n < N particles.
//
// (a) subsample n of the N root particles once, according to weights, with a fixed seed — the
//     same breve-b_k for every history and both policies — then re-run psi_st with n particles
//     along each history's actions and observations (eq:ConditionalJointTimeReward).
// (b) at every depth subsample n particles of the tree's own belief and evaluate the reward on
//     them (eq:ConditionalJointTimeReward2); nothing simplified is propagated.
// Both produce m replicates of the simplified return per history: new psi_st randomness for (a),
// new subsamples for (b). The first replicate is the simplified return; the replicates' sample
// standard deviation is se_m.
#include <cstdint>
#include <span>
#include <vector>

#include "ploss/belief/particle_belief.hpp"
#include "ploss/core/simplification_operator.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/problem/problem.hpp"
#include "ploss/tree/belief_tree.hpp"

namespace ploss {

struct SimplificationParams {
  SimplificationOperator op = SimplificationOperator::kA;
  std::vector<int> n = {175, 150, 125, 100, 75, 50, 25};  // the levels, each 2 <= n <= N
  int repetitions = 50;                                  // m >= 2
  // Throws Error naming the bad key (simplification.n, simplification.repetitions).
  void validate(int particles) const;
};

// (a)'s shared root breve-b_k: n draws of the low-variance resampler from the root's weights,
// stream (seed, kSubsample, {0, n}), uniform weights. The same for every history and policy.
ParticleBelief simplified_root(const ParticleBelief& root, int n, std::uint64_t seed);

// (b)'s subsampled estimator: the step restricted to the indices A (the same indices in the
// propagated set and in the posterior, so that each kept posterior particle keeps the particle
// it came from). Prior weights are renormalised over A; posterior weights are recomputed in the
// log domain as w_j O(z | x'_j) / sum_{i in A} w_i O(z | x'_i), which equals renormalising
// w'_j over A and cannot divide 0 by 0; the log evidence is that of the subset.
FilterStep subsample_step(const FilterStep& step, std::span<const int> idx);
// The same into `out` (out must not be `step`), reusing its storage and per-thread scratch: the
// same bits as subsample_step(step, idx) in every field, and no allocation once `out` has held a
// subset of this size.
void subsample_step_into(FilterStep& out, const FilterStep& step, std::span<const int> idx);

// (b)'s subset of replicate r at one belief: n distinct indices of [0, N) (Fisher-Yates with
// early termination; the propagated set is the resampled one, with uniform weights), stream
// (seed, kSubsample, {1 + policy, node, n, r}).
std::vector<int> subsample_indices(int N, int n, std::uint64_t seed, int policy, int node, int replicate);
// The same indices into `out` (resized to n), in O(n) and without allocating once out has the
// capacity (draw_without_replacement_into).
void subsample_indices_into(int N, int n, std::uint64_t seed, int policy, int node, int replicate,
                            std::vector<int>& out);

// (b): the m simplified rewards of one belief at level n (eq:ConditionalJointTimeReward2), with
// N = step.prior.size(): out[r] = problem.reward(subsample_step(step, subsample_indices(N, n,
// seed, policy, node, r)), problem.transition), the same bits, for r in [0, m). The m subsets are
// evaluated together, in groups of two blocks of the entropy kernel's SIMD lanes where the
// replicate-lane kernel pays (entropy reward, small n: detail::replicate_lanes_pay), one after the
// other elsewhere; the subsets' FilterSteps are per-thread storage reused across calls. A reward
// that splits (RewardSpec::splits) keeps its state terms exact: out[r] = state_part(step) +
// simplified_part()(subset r).
void simplified_rewards_b(const Problem& problem, const FilterStep& step, int n, std::uint64_t seed, int policy,
                          int node, int m, double* out);

// (a): one replicate of the n-particle filter along a history, returning rho at depth 1..L.
// The stream is consumed in depth order; the filter's reports are added to `counters` if given.
std::vector<double> simplified_rewards_along(const Problem& problem, const ParticleBelief& root_n,
                                             std::span<const Vector> actions, std::span<const Vector> observations,
                                             rng::Stream& s, FilterCounters* counters = nullptr);

// se_m: the sample standard deviation (denominator m - 1) of m >= 2 replicates, the standard
// error of one simplified return (docs/METHOD.md, "Bounds on the return").
double replicate_sd(const double* replicates, int m);

// (a): the m simplified returns of one history (the nodes `path` of `tree`, depth 1..L), replicate
// r from the stream (seed, kReplicate, {policy, history, n, r}) with n = root_n.size(), written to
// out[0..m). Shared by the characterization and the decisions. A reward that splits
// (RewardSpec::splits) keeps its state terms exact: the nodes' state_reward (the N-particle
// beliefs') plus simplified_part() of the n-particle filter's beliefs.
void simplified_returns_a(const Problem& problem, const ParticleBelief& root_n, const BeliefTree& tree,
                          std::span<const int> path, std::uint64_t seed, int policy, int history, int m, double* out,
                          FilterCounters* counters = nullptr);
// The same along the history's actions and observations (depth 1..L). The m replicates step
// together, depth by depth, each with its own stream and its own order of draws: out[r] is the
// same bits as the sum, in depth order, of simplified_rewards_along with replicate r's stream.
// state_rewards (non-empty, one per depth; only for a reward that splits): rho at depth l is
// state_rewards[l] + simplified_part() of the replicate's belief, summed in depth order.
void simplified_returns_a(const Problem& problem, const ParticleBelief& root_n, std::span<const Vector> actions,
                          std::span<const Vector> observations, std::uint64_t seed, int policy, int history, int m,
                          double* out, FilterCounters* counters = nullptr, std::span<const double> state_rewards = {});

}  // namespace ploss
