// Episodes: planners in the loop against a simulated world (experiment/episode.hpp).
#include "ploss/experiment/episode.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <mutex>

#include "core/parallel.hpp"
#include "ploss/core/error.hpp"
#include "ploss/filter/particle_filter.hpp"
#include "ploss/rng/stream.hpp"

namespace ploss {

namespace {

rng::Stream episode_stream(std::uint64_t seed, int episode, EpisodeStream role, int step) {
  return rng::Stream(seed, rng::Purpose::kEpisode,
                     {static_cast<std::uint64_t>(episode), static_cast<std::uint64_t>(role), static_cast<std::uint64_t>(step)});
}

// The decision parameters of each planner (rule: as configured); see the header.
DecisionParams params_for(EpisodePlanner p, const DecisionParams& d) {
  DecisionParams out = d;
  out.threads = 1;  // the episodes run in parallel; each decision on one thread
  switch (p) {
    case EpisodePlanner::kFull:
      // Every history with N particles in the first round: the multilevel estimate is then
      // mean_P(g^N), the N evaluation itself, whatever the base level (whose simplified returns
      // the estimate also computes: full's time includes them).
      out.guarantee = DecisionGuarantee::kObjective;
      out.objective_histories = 1 << 30;  // capped at P by the rule
      break;
    case EpisodePlanner::kSimplified:
      // The paper rule on the cheapest level alone, with a Delta so large that the level is
      // accepted: its argmax is the simplified objectives' (taken from the stage itself below).
      out.guarantee = DecisionGuarantee::kPaper;
      out.levels = {d.levels.front()};
      out.delta = 1e300;
      out.cost_aware = false;
      break;
    default:
      break;
  }
  return out;
}

}  // namespace

EpisodePlanner episode_planner(const std::string& name) {
  const auto v = value_of(kEpisodePlannerNames, name);
  if (!v) throw Error(fmt::format("episode.planners: '{}' is not one of: {}", name, names_list(kEpisodePlannerNames)));
  return *v;
}

void EpisodeParams::validate() const {
  detail::require(count >= 1, "episode.count", fmt::format("is {}; must be >= 1", count));
  detail::require(steps >= 1, "episode.steps", fmt::format("is {}; must be >= 1", steps));
  detail::require(!planners.empty(), "episode.planners", "needs at least one planner");
  detail::require(std::isfinite(goal_radius) && goal_radius > 0, "episode.goal_radius",
                  fmt::format("is {}; must be finite and > 0", goal_radius));
  detail::require(static_cast<long long>(count) < (1LL << 32), "episode.count", "must be below 2^32");
}

EpisodeResults run_episodes(const Problem& problem, const std::vector<Policy>& candidates,
                            const DecisionParams& decision, const PlannerParams& planner_params,
                            const EpisodeParams& params, const EpisodeProgressFn& progress) {
  params.validate();
  const int dim = problem.prior.dim();
  if (params.goal)
    detail::require(params.goal->size() == dim, "episode.goal",
                    fmt::format("has {} entries; the state has {}", params.goal->size(), dim));
  const int P = static_cast<int>(params.planners.size());
  std::vector<Planner> planners;
  planners.reserve(static_cast<std::size_t>(P));
  for (EpisodePlanner p : params.planners)
    planners.emplace_back(problem, candidates, params_for(p, decision), planner_params);
  const int N = decision.particles;
  const int horizon = decision.tree.horizon;

  EpisodeResults res;
  res.runs.resize(static_cast<std::size_t>(P) * static_cast<std::size_t>(params.count));
  std::mutex progress_lock;
  long long done = 0;
  const long long total = static_cast<long long>(res.runs.size());
  detail::parallel_for(total, params.threads, [&](long long k) {
    const int pi = static_cast<int>(k / params.count);
    const int e = static_cast<int>(k % params.count);
    const EpisodePlanner kind = params.planners[static_cast<std::size_t>(pi)];
    const Planner& planner = planners[static_cast<std::size_t>(pi)];
    EpisodeRun& run = res.runs[static_cast<std::size_t>(k)];
    run.episode = e;
    run.planner = kind;
    rng::Stream init = episode_stream(params.seed, e, EpisodeStream::kInitialState, 0);
    rng::Stream belief_stream = episode_stream(params.seed, e, EpisodeStream::kBeliefPrior, 0);
    Vector x = ParticleBelief::sample(problem.prior, 1, init).particles().row(0).transpose();
    run.initial_state = x;
    ParticleBelief belief = ParticleBelief::sample(problem.prior, N, belief_stream);
    ExecutionContext ctx;
    ctx.threads = 1;
    for (int t = 0; t < params.steps; ++t) {
      EpisodeStep st;
      if (kind == EpisodePlanner::kFirst) {
        st.chosen = 0;
        st.action = candidates_at_step(candidates, t, horizon, planner_params.open_loop)[0].action(belief, 0);
      } else {
        const Plan plan = planner.plan(belief, episode_step_key(e, t), t, ctx);
        const Decision& d = plan.decision;
        st.decision_s = d.time_decision_s;
        if (kind == EpisodePlanner::kSimplified) {
          st.chosen = d.levels.front().chosen;
          st.action = candidates_at_step(candidates, t, horizon, planner_params.open_loop)[static_cast<std::size_t>(st.chosen)]
                          .action(belief, 0);
          st.level = d.levels.front().n;
        } else {
          st.chosen = plan.chosen;
          st.action = plan.action;
          st.certified = kind == EpisodePlanner::kRule && plan.certified;
          st.level = kind == EpisodePlanner::kFull ? N : d.n;
        }
      }
      rng::Stream motion = episode_stream(params.seed, e, EpisodeStream::kMotion, t);
      rng::Stream obs = episode_stream(params.seed, e, EpisodeStream::kObservation, t);
      rng::Stream filter = episode_stream(params.seed, e, EpisodeStream::kFilter, t);
      x = problem.transition.sample(x, st.action, motion);
      const Vector z = problem.observation.sample(x, obs);
      FilterStep fs = particle_filter_step(belief, st.action, z, problem.transition, problem.observation, filter,
                                           problem.filter);
      st.reward = problem.reward(fs, problem.transition);
      belief = std::move(fs.posterior);
      st.state = x;
      st.mean = belief.mean();
      st.error = (st.mean - x).norm();
      st.cov_trace = belief.covariance().trace();
      run.ret += st.reward;
      run.steps.push_back(std::move(st));
      if (params.goal && (x - *params.goal).norm() <= params.goal_radius) {
        run.reached_goal = true;
        break;
      }
    }
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_lock);
      progress(++done, total);
    }
  });
  return res;
}

}  // namespace ploss
