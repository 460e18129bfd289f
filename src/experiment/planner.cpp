// Planner: decide() from the caller's belief, with the step's key in its seed and the open-loop
// candidates read receding-horizon (experiment/planner.hpp).
#include "ploss/experiment/planner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

#include "ploss/core/error.hpp"

namespace ploss {

namespace {

// The SplitMix64 finalizer: a bijection of 64-bit words with good avalanche.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// "ploss-pl" in ASCII: keeps plan_seed(s, 0) away from mix64 of small words.
constexpr std::uint64_t kPlanTag = 0x706c6f73732d706cULL;

void require_covers(const std::vector<Policy>& candidates, int horizon) {
  for (const auto& c : candidates)
    if (!c.is_open_loop() && c.horizon() != 0 && c.horizon() < horizon)
      throw Error(
          fmt::format("tree.horizon: {} depths, but the closed-loop candidate '{}' is defined for {} "
                      "(a closed-loop policy must cover the planning horizon; an open-loop one repeats "
                      "its last action)",
                      horizon, c.name(), c.horizon()));
}

}  // namespace

std::uint64_t plan_seed(std::uint64_t seed, std::uint64_t step_key) { return mix64(seed ^ mix64(step_key ^ kPlanTag)); }

std::vector<Policy> candidates_at_step(const std::vector<Policy>& candidates, int step, int horizon,
                                       OpenLoopMode mode) {
  detail::require(step >= 0, "plan", fmt::format("the step is {}; steps count from 0", step));
  detail::require(horizon >= 1, "tree.horizon", fmt::format("is {}; must be >= 1", horizon));
  require_covers(candidates, horizon);
  std::vector<Policy> out;
  out.reserve(candidates.size());
  for (const auto& c : candidates) {
    if (!c.is_open_loop()) {
      out.push_back(c);
      continue;
    }
    const auto& a = c.actions();
    const std::size_t last = a.size() - 1;  // an open-loop policy has at least one action
    const std::size_t start = mode == OpenLoopMode::kShift ? static_cast<std::size_t>(step) : 0;
    std::vector<Vector> seq;
    seq.reserve(static_cast<std::size_t>(horizon));
    for (std::size_t l = 0; l < static_cast<std::size_t>(horizon); ++l) seq.push_back(a[std::min(start + l, last)]);
    out.push_back(Policy::open_loop(std::move(seq), c.name()));
  }
  return out;
}

Planner::Planner(Problem problem, std::vector<Policy> candidates, DecisionParams params, PlannerParams planner)
    : problem_(std::move(problem)), candidates_(std::move(candidates)), params_(std::move(params)), planner_(planner) {
  if (planner_.kind == PlannerKind::kPft) {
    problem_.validate();
    planner_.pft.validate(problem_.prior.dim());
    check_pft_fits(problem_, planner_.pft);
    return;
  }
  params_.validate_params();
  problem_.validate();
  const int K = static_cast<int>(candidates_.size());
  detail::require(K >= 2, "policy.candidates", fmt::format("needs at least 2 candidates, got {}", K));
  check_guarantee_fits(problem_, params_);
  require_covers(candidates_, params_.tree.horizon);
}

Planner::Planner(Problem problem, PftParams search, DecisionParams params)
    : problem_(std::move(problem)), params_(std::move(params)) {
  planner_.kind = PlannerKind::kPft;
  planner_.pft = std::move(search);
  problem_.validate();
  planner_.pft.validate(problem_.prior.dim());
  check_pft_fits(problem_, planner_.pft);
}

namespace {

std::string pft_statement(const PftParams& p, const PftResult& r) {
  const std::string what = fmt::format("PFT-DPW, {} simulations of depth {} on C = {} particles", r.stats.iterations,
                                       p.depth, p.particles);
  switch (p.reward_mode) {
    case PftRewardMode::kFull:
      return fmt::format("The root action of highest value in {}, with rewards on all C particles", what);
    case PftRewardMode::kBounds:
      return fmt::format(
          "With probability one, the action and visit counts of {} with rewards on all C particles ({}, "
          "refined where a UCB choice needed them)",
          what,
          p.bounds == PftBounds::kLocal
              ? fmt::format("local entropy bounds with a cutoff of {} motion standard deviations", p.bounds_cutoff)
              : fmt::format("subset entropy bounds from n = {}", p.subset));
    case PftRewardMode::kSimplified:
      break;
  }
  return fmt::format("The root action of highest value in {}, with rewards on n = {} particles (no guarantee "
                     "relative to all C)",
                     what, p.subset);
}

}  // namespace

Plan Planner::plan_search(const ParticleBelief& belief, std::uint64_t step_key, int step, const ExecutionContext& ctx) const {
  const auto t0 = std::chrono::steady_clock::now();
  detail::require(step >= 0, "plan", fmt::format("the step is {}; steps count from 0", step));
  PftParams p = planner_.pft;
  p.seed = plan_seed(params_.seed, step_key);
  const int threads = ctx.threads > 0 ? ctx.threads : params_.threads;
  const PftResult r = pft_search(problem_, belief, p, threads, ctx.cancel);
  Plan out;
  out.step_key = step_key;
  out.step = step;
  out.decision_seed = p.seed;
  out.chosen = r.chosen;
  out.action = r.action;
  out.name = fmt::format("action {}", r.chosen);
  out.certified = p.reward_mode == PftRewardMode::kBounds;
  out.statement = pft_statement(p, r);
  for (const auto& c : r.children) {
    out.objectives.push_back(c.value);
    out.lower.push_back(c.lower);
    out.upper.push_back(c.upper);
  }
  out.children = r.children;
  out.search = r.stats;
  out.work.busy_s = r.stats.time_s;
  out.work.items = r.stats.iterations;
  out.work.share = 1.0;
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

Plan Planner::plan(const ParticleBelief& belief, std::uint64_t step_key, int step) const {
  return plan(belief, step_key, step, ExecutionContext{});
}

Plan Planner::plan(const ParticleBelief& belief, std::uint64_t step_key, int step, const ExecutionContext& ctx) const {
  if (planner_.kind == PlannerKind::kPft) return plan_search(belief, step_key, step, ctx);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Policy> now = candidates_at_step(candidates_, step, params_.tree.horizon, planner_.open_loop);
  DecisionParams dp = params_;
  dp.seed = plan_seed(params_.seed, step_key);
  Plan p;
  // The belief is the trees' root (checked by decide(): N particles of the prior's dimension).
  p.decision = decide(problem_, now, dp, ctx, CheckpointHooks{}, &belief);
  const Decision& d = p.decision;
  p.step_key = step_key;
  p.step = step;
  p.decision_seed = dp.seed;
  p.chosen = d.chosen;
  p.name = d.names[static_cast<std::size_t>(d.chosen)];
  p.action = now[static_cast<std::size_t>(d.chosen)].action(belief, 0);
  p.certified = d.guaranteed;
  p.statement = d.statement;
  p.objectives = d.objectives;
  for (auto it = d.levels.rbegin(); it != d.levels.rend(); ++it)
    if (!it->skipped) {
      p.lower = it->lower;
      p.upper = it->upper;
      break;
    }
  p.work = d.work;
  p.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return p;
}

}  // namespace ploss
