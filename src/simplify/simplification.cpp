#include "ploss/simplify/simplification.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <memory>
#include <vector>

#include "ploss/core/error.hpp"
#include "ploss/core/log_sum_exp.hpp"
#include "ploss/filter/resample.hpp"
#include "ploss/reward/particle_entropy.hpp"
#include "ploss/tree/belief_tree.hpp"

namespace ploss {

void SimplificationParams::validate(int particles) const {
  detail::require(!n.empty(), "simplification.n", "needs at least one level");
  for (std::size_t k = 0; k < n.size(); ++k) {
    detail::require(n[k] >= 2 && n[k] <= particles, "simplification.n",
                    fmt::format("entry {} is {}; each n must be in [2, N = {}]", k, n[k], particles));
  }
  detail::require(repetitions >= 2, "simplification.repetitions", fmt::format("must be >= 2, got {}", repetitions));
}

ParticleBelief simplified_root(const ParticleBelief& root, int n, std::uint64_t seed) {
  detail::require(n >= 1 && n <= root.size(), "simplified_root", fmt::format("n = {} not in [1, {}]", n, root.size()));
  rng::Stream s(seed, rng::Purpose::kSubsample, {0, static_cast<std::uint64_t>(n)});
  const auto idx = low_variance_resample(std::span<const double>(root.weights().data(), root.size()), n, s);
  ParticleBelief out(n, root.dim());
  for (int k = 0; k < n; ++k) out.mutable_particles().row(k) = root.particles().row(idx[static_cast<std::size_t>(k)]);
  return out;
}

FilterStep subsample_step(const FilterStep& step, std::span<const int> idx) {
  const int N = step.prior.size();
  detail::require(!idx.empty(), "subsample_step", "empty subset");
  const int n = static_cast<int>(idx.size());
  Eigen::MatrixXd xp(n, step.prior.dim()), xq(n, step.posterior.dim());
  Eigen::VectorXd w(n), ll(n);
  for (int k = 0; k < n; ++k) {
    const int i = idx[static_cast<std::size_t>(k)];
    detail::require(i >= 0 && i < N, "subsample_step", fmt::format("index {} out of [0, {})", i, N));
    xp.row(k) = step.prior.particles().row(i);
    xq.row(k) = step.posterior.particles().row(i);
    w[k] = step.prior.weight(i);
    ll[k] = step.log_likelihood[i];
  }
  FilterStep out;
  out.action = step.action;
  out.observation = step.observation;
  out.prior = ParticleBelief(std::move(xp), w);
  out.log_likelihood = ll;
  const Eigen::VectorXd lw = out.prior.log_weights() + ll;
  const double lse = log_sum_exp(lw);
  if (std::isfinite(lse)) {
    out.posterior = ParticleBelief(std::move(xq), lw.unaryExpr([lse](double v) { return std::exp(v - lse); }));
    out.log_evidence = lse;
  } else {
    out.posterior = ParticleBelief(std::move(xq), out.prior.weights());
    out.log_evidence = std::numeric_limits<double>::lowest();
    out.report.no_support = true;
  }
  out.report.posterior_ess = out.posterior.ess();
  return out;
}

namespace {
// This thread's storage for subsets of one size n, kept for every size in use: a run cycles
// through its levels' n at every depth, and resizing one set of buffers at each change would
// interleave reallocations with the tree's own allocations and fragment the heap.
struct SubsetStorage {
  int n = 0;
  std::vector<FilterStep> steps;  // simplified_rewards_b's group
  Eigen::VectorXd w, lw;          // subsample_step_into's scratch
};
SubsetStorage& subset_storage(int n) {
  thread_local std::vector<std::unique_ptr<SubsetStorage>> all;
  for (auto& s : all)
    if (s->n == n) return *s;
  all.push_back(std::make_unique<SubsetStorage>());
  all.back()->n = n;
  return *all.back();
}
}  // namespace

void subsample_step_into(FilterStep& out, const FilterStep& step, std::span<const int> idx) {
  // subsample_step's operations, in its order, on reused storage: the weights' sums and norms run
  // on Eigen vectors of the same size and alignment guarantee, so they reduce in the same order.
  detail::require(&out != &step, "subsample_step_into", "out must not be the step");
  const int N = step.prior.size();
  detail::require(!idx.empty(), "subsample_step", "empty subset");
  const int n = static_cast<int>(idx.size());
  for (int k = 0; k < n; ++k) {  // messages formatted only on failure: this runs m times per belief
    const int i = idx[static_cast<std::size_t>(k)];
    if (!(i >= 0 && i < N)) detail::require(false, "subsample_step", fmt::format("index {} out of [0, {})", i, N));
  }
  SubsetStorage& storage = subset_storage(n);
  Eigen::VectorXd& w = storage.w;
  Eigen::VectorXd& lw = storage.lw;
  w.resize(n);
  lw.resize(n);
  const int dp = step.prior.dim(), dq = step.posterior.dim();
  Eigen::MatrixXd& xp = out.prior.mutable_particles();
  Eigen::MatrixXd& xq = out.posterior.mutable_particles();
  xp.resize(n, dp);
  xq.resize(n, dq);
  for (int c = 0; c < dp; ++c) {  // column by column: the SoA layout
    const double* src = step.prior.particles().col(c).data();
    double* dst = xp.col(c).data();
    for (int k = 0; k < n; ++k) dst[k] = src[idx[static_cast<std::size_t>(k)]];
  }
  for (int c = 0; c < dq; ++c) {
    const double* src = step.posterior.particles().col(c).data();
    double* dst = xq.col(c).data();
    for (int k = 0; k < n; ++k) dst[k] = src[idx[static_cast<std::size_t>(k)]];
  }
  out.log_likelihood.resize(n);
  for (int k = 0; k < n; ++k) {
    const int i = idx[static_cast<std::size_t>(k)];
    w[k] = step.prior.weight(i);
    out.log_likelihood[k] = step.log_likelihood[i];
  }
  out.action = step.action;
  out.observation = step.observation;
  out.report = UpdateReport{};
  out.prior.set_weights(w);  // what ParticleBelief(xp, w) does
  // lw = prior.log_weights() + ll, one std::log per run of equal weights (the same values).
  detail::log_weights_into(out.prior.weights(), lw.data());
  lw += out.log_likelihood;
  const double lse = log_sum_exp(lw);
  if (std::isfinite(lse)) {
    for (int k = 0; k < n; ++k) w[k] = std::exp(lw[k] - lse);
    out.posterior.set_weights(w);
    out.log_evidence = lse;
  } else {
    out.posterior.set_weights(out.prior.weights());
    out.log_evidence = std::numeric_limits<double>::lowest();
    out.report.no_support = true;
  }
  out.report.posterior_ess = out.posterior.ess();
}

std::vector<int> subsample_indices(int N, int n, std::uint64_t seed, int policy, int node, int replicate) {
  rng::Stream s(seed, rng::Purpose::kSubsample,
                {static_cast<std::uint64_t>(1 + policy), static_cast<std::uint64_t>(node), static_cast<std::uint64_t>(n),
                 static_cast<std::uint64_t>(replicate)});
  return draw_without_replacement(N, n, s);
}

void subsample_indices_into(int N, int n, std::uint64_t seed, int policy, int node, int replicate,
                            std::vector<int>& out) {
  rng::Stream s(seed, rng::Purpose::kSubsample,
                {static_cast<std::uint64_t>(1 + policy), static_cast<std::uint64_t>(node), static_cast<std::uint64_t>(n),
                 static_cast<std::uint64_t>(replicate)});
  draw_without_replacement_into(N, n, s, out);
}

void simplified_rewards_b(const Problem& problem, const FilterStep& step, int n, std::uint64_t seed, int policy,
                          int node, int m, double* out) {
  // Groups of `chunk` subsets, as simplified_returns_a groups its replicates: two blocks of the
  // replicate-lane kernel's SIMD lanes where that kernel pays, so that a group's kernels fill
  // the lanes and its n-particle steps stay in cache; one subset at a time elsewhere. Each subset
  // has its own stream, so the order of evaluation changes no bit.
  const int N = step.prior.size();
  const int lanes2 = 2 * detail::replicate_kernel_lanes(problem.reward.precision);
  // Models with grouped calls (models written in Python) get all m subsets in one group.
  const int chunk = prefers_groups(problem.transition) ? m
                    : problem.reward.has_entropy() &&
                            detail::replicate_lanes_pay(std::min(lanes2, m), n, n, problem.reward.precision)
                        ? lanes2
                        : 1;
  // A reward that splits: its state terms on the N particles, once, and its entropy on each subset.
  const bool splits = problem.reward.splits();
  const RewardSpec split_reward = splits ? problem.reward.simplified_part() : RewardSpec{};
  const RewardSpec& reward = splits ? split_reward : problem.reward;
  const double state = splits ? problem.reward.state_part(step, problem.transition) : 0.0;
  std::vector<FilterStep>& ws = subset_storage(n).steps;  // one per subset of a group, reused
  thread_local std::vector<const FilterStep*> steps;
  thread_local std::vector<int> idx;
  const std::size_t uc = static_cast<std::size_t>(std::max(1, std::min(chunk, m)));
  if (ws.size() < uc) ws.resize(uc);
  for (int r0 = 0; r0 < m; r0 += chunk) {
    const int c = std::min(chunk, m - r0);
    steps.resize(static_cast<std::size_t>(c));
    for (int r = 0; r < c; ++r) {
      subsample_indices_into(N, n, seed, policy, node, r0 + r, idx);
      FilterStep& st = ws[static_cast<std::size_t>(r)];
      subsample_step_into(st, step, idx);
      steps[static_cast<std::size_t>(r)] = &st;
    }
    if (c == 1)
      out[r0] = reward(*steps[0], problem.transition);
    else
      reward(steps, problem.transition, out + r0);
    if (splits)
      for (int r = 0; r < c; ++r) out[r0 + r] = state + out[r0 + r];
  }
}

std::vector<double> simplified_rewards_along(const Problem& problem, const ParticleBelief& root_n,
                                             std::span<const Vector> actions, std::span<const Vector> observations,
                                             rng::Stream& s, FilterCounters* counters) {
  detail::require(actions.size() == observations.size(), "simplified_rewards_along", "one observation per action");
  std::vector<double> rewards;
  rewards.reserve(actions.size());
  // Two FilterSteps per thread, reused across calls: step l reads the posterior of step l - 1
  // and writes the other one, so that after the first call a history allocates almost nothing.
  thread_local std::array<FilterStep, 2> ws;
  const ParticleBelief* b = &root_n;
  for (std::size_t l = 0; l < actions.size(); ++l) {
    FilterStep& st = ws[l % 2];
    particle_filter_step_into(st, *b, actions[l], observations[l], problem.transition, problem.observation, s,
                              problem.filter);
    if (counters) counters->add(st.report);
    rewards.push_back(problem.reward(st, problem.transition));
    b = &st.posterior;
  }
  return rewards;
}

double replicate_sd(const double* v, int m) {
  double mean = 0;
  for (int r = 0; r < m; ++r) mean += v[r];
  mean /= m;
  double ss = 0;
  for (int r = 0; r < m; ++r) ss += (v[r] - mean) * (v[r] - mean);
  return std::sqrt(ss / (m - 1));
}

void simplified_returns_a(const Problem& problem, const ParticleBelief& root_n, const BeliefTree& tree,
                          std::span<const int> path, std::uint64_t seed, int policy, int history, int m, double* out,
                          FilterCounters* counters) {
  std::vector<Vector> actions, observations;
  std::vector<double> state;
  const bool splits = problem.reward.splits();
  for (int node : path) {
    actions.push_back(tree.nodes[static_cast<std::size_t>(node)].action);
    observations.push_back(tree.nodes[static_cast<std::size_t>(node)].observation);
    if (splits) state.push_back(tree.nodes[static_cast<std::size_t>(node)].state_reward);
  }
  simplified_returns_a(problem, root_n, actions, observations, seed, policy, history, m, out, counters, state);
}

void simplified_returns_a(const Problem& problem, const ParticleBelief& root_n, std::span<const Vector> actions,
                          std::span<const Vector> observations, std::uint64_t seed, int policy, int history, int m,
                          double* out, FilterCounters* counters, std::span<const double> state_rewards) {
  detail::require(actions.size() == observations.size(), "simplified_returns_a", "one observation per action");
  const bool split = !state_rewards.empty();
  if (split)
    detail::require(problem.reward.splits() && state_rewards.size() == actions.size(), "simplified_returns_a",
                    "state rewards go with a reward that splits, one per depth");
  const RewardSpec split_reward = split ? problem.reward.simplified_part() : RewardSpec{};
  const RewardSpec& reward = split ? split_reward : problem.reward;
  // The replicates step together, depth by depth, in groups of `chunk` (two blocks of the
  // entropy kernel's SIMD lanes, so that a group's kernels fill the lanes and its filters stay in
  // cache): replicate r keeps its own stream and draws in the order simplified_rewards_along
  // would (its stream is used by nothing else), so its return is the same bits as that
  // function's; the rewards of one depth of a group are evaluated in one call (the entropy's
  // kernels with the replicates in SIMD lanes). Per thread: two FilterSteps per replicate of a
  // group, alternated between depths and reused across calls.
  // Where the replicate lanes do not pay (large n, or a short last group), one replicate at a
  // time, as before: its two FilterSteps stay in L1.
  const int n = root_n.size();
  const int lanes2 = 2 * detail::replicate_kernel_lanes(problem.reward.precision);
  // Models with grouped calls (models written in Python) get all m replicates in one group.
  const int chunk = prefers_groups(problem.transition) ? m
                    : problem.reward.has_entropy() &&
                            detail::replicate_lanes_pay(std::min(lanes2, m), n, n, problem.reward.precision)
                        ? lanes2
                        : 1;
  const std::size_t uc = static_cast<std::size_t>(std::min(chunk, m));
  thread_local std::vector<std::array<FilterStep, 2>> ws;
  thread_local std::vector<rng::Stream> streams;
  thread_local std::vector<const FilterStep*> steps;
  thread_local std::vector<FilterStep*> out_steps;
  thread_local std::vector<const ParticleBelief*> in_beliefs;
  thread_local std::vector<double> rho;
  if (ws.size() < uc) ws.resize(uc);
  for (int r0 = 0; r0 < m; r0 += chunk) {
    const int c = std::min(chunk, m - r0);
    const std::size_t ucc = static_cast<std::size_t>(c);
    streams.clear();
    for (int r = r0; r < r0 + c; ++r)
      streams.emplace_back(seed, rng::Purpose::kReplicate,
                           std::initializer_list<std::uint64_t>{static_cast<std::uint64_t>(policy),
                                                                static_cast<std::uint64_t>(history),
                                                                static_cast<std::uint64_t>(root_n.size()),
                                                                static_cast<std::uint64_t>(r)});
    steps.assign(ucc, nullptr);
    rho.resize(ucc);
    double* o = out + r0;
    for (int r = 0; r < c; ++r) o[r] = 0.0;
    for (std::size_t l = 0; l < actions.size(); ++l) {
      // The group's filter steps together (its normals in one SIMD pass), the same draws as one
      // replicate after the other.
      out_steps.resize(ucc);
      in_beliefs.resize(ucc);
      for (std::size_t r = 0; r < ucc; ++r) {
        out_steps[r] = &ws[r][l % 2];
        in_beliefs[r] = l == 0 ? &root_n : &ws[r][(l + 1) % 2].posterior;
      }
      particle_filter_steps_into(out_steps, in_beliefs, actions[l], observations[l], problem.transition,
                                 problem.observation, std::span<rng::Stream>(streams.data(), ucc), problem.filter);
      for (std::size_t r = 0; r < ucc; ++r) {
        if (counters) counters->add(out_steps[r]->report);
        steps[r] = out_steps[r];
      }
      reward(steps, problem.transition, rho.data());
      if (split)
        for (std::size_t r = 0; r < ucc; ++r) rho[r] = state_rewards[l] + rho[r];
      for (std::size_t r = 0; r < ucc; ++r) o[r] += rho[r];  // the return in depth order, from 0
    }
  }
}

}  // namespace ploss
