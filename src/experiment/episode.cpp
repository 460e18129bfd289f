// Episodes: planners in the loop against a simulated world (experiment/episode.hpp).
#include "ploss/experiment/episode.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <set>
#include <type_traits>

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
  detail::require(static_cast<long long>(steps) < (1LL << 32), "episode.steps", "must be below 2^32");
}

namespace {

bool needs_full_evaluation(const EpisodeParams& params) {
  if (params.validate_full) return true;
  for (EpisodePlanner p : params.planners)
    if (p == EpisodePlanner::kFull) return true;
  return false;
}

int horizon_of(const EpisodeParams& params, const DecisionParams& decision) {
  return params.horizon > 0 ? params.horizon : decision.tree.horizon;
}

}  // namespace

void check_episodes(const Problem& problem, const std::vector<Policy>& candidates, const DecisionParams& decision,
                    const EpisodeParams& params) {
  params.validate();
  const int dim = problem.prior.dim();
  if (params.goal)
    detail::require(params.goal->size() == dim, "episode.goal",
                    fmt::format("has {} entries; the state has {}", params.goal->size(), dim));
  const int horizon = horizon_of(params, decision);
  for (const auto& c : candidates)
    if (!c.is_open_loop() && c.horizon() != 0 && c.horizon() < horizon)
      throw Error(fmt::format("episode.horizon: is {}, but the closed-loop candidate '{}' is defined for {} depths "
                              "(the horizon must be <= {})",
                              horizon, c.name(), c.horizon(), c.horizon()));
  for (EpisodePlanner p : params.planners) {
    if (!is_pft(p)) continue;
    PftParams q = params.pft;
    q.reward_mode = pft_reward_mode(p);
    q.validate(dim);
    try {
      check_pft_fits(problem, q);
    } catch (const Error& e) {
      std::string what = e.what();
      const std::string prefix = "planner.reward_mode: ";
      if (what.rfind(prefix, 0) == 0) what = what.substr(prefix.size());
      const std::string modes = "use full or simplified";
      if (const auto at = what.find(modes); at != std::string::npos)
        what.replace(at, modes.size(), "use pft-full or pft-simplified");
      throw Error(fmt::format("episode.planners: '{}': {}", to_string(p), what));
    }
  }
  if (needs_full_evaluation(params) && decision.projection != Projection::kExpectation)
    throw Error(fmt::format("episode.planners: {} evaluates with the objective rule, which needs decision.projection = "
                            "expectation (it is {})",
                            params.validate_full ? "--validate (the full decision at every step)" : "'full'",
                            to_string(decision.projection)));
}

EpisodeResults run_episodes(const Problem& problem, const std::vector<Policy>& candidates,
                            const DecisionParams& decision_in, const EpisodeParams& params, const EpisodeHooks& hooks) {
  check_episodes(problem, candidates, decision_in, params);
  DecisionParams decision = decision_in;
  decision.tree.horizon = horizon_of(params, decision_in);
  const int horizon = decision.tree.horizon;
  PlannerParams planner_params;
  planner_params.open_loop = params.open_loop;
  const int P = static_cast<int>(params.planners.size());
  const int K = static_cast<int>(candidates.size());
  std::vector<Planner> planners;
  planners.reserve(static_cast<std::size_t>(P));
  for (EpisodePlanner p : params.planners) {
    if (is_pft(p)) {
      PlannerParams search = planner_params;
      search.kind = PlannerKind::kPft;
      search.pft = params.pft;
      search.pft.reward_mode = pft_reward_mode(p);
      planners.emplace_back(problem, candidates, params_for(p, decision), search);
    } else {
      planners.emplace_back(problem, candidates, params_for(p, decision), planner_params);
    }
  }
  std::optional<Planner> full_check;  // --validate: the full decision beside the rule's
  if (params.validate_full) full_check.emplace(problem, candidates, params_for(EpisodePlanner::kFull, decision), planner_params);
  const int N = decision.particles;

  EpisodeResults res;
  const long long all = static_cast<long long>(P) * params.count;
  res.runs.resize(static_cast<std::size_t>(all));
  std::vector<long long> todo;
  if (hooks.only) {
    for (long long k : *hooks.only) {
      detail::require(k >= 0 && k < all, "episodes", fmt::format("run index {} is outside [0, {})", k, all));
      todo.push_back(k);
    }
  } else {
    todo = episode_run_order(P, params.count);
  }
  std::mutex lock;
  long long done = 0;
  const long long total = static_cast<long long>(todo.size());
  auto cancelled = [&] { return hooks.cancel && hooks.cancel->load(std::memory_order_relaxed); };
  detail::parallel_for(
      total, params.threads,
      [&](long long i) {
        const long long k = todo[static_cast<std::size_t>(i)];
        const int pi = static_cast<int>(k / params.count);
        const int e = static_cast<int>(k % params.count);
        const EpisodePlanner kind = params.planners[static_cast<std::size_t>(pi)];
        const Planner& planner = planners[static_cast<std::size_t>(pi)];
        EpisodeRun run;
        run.episode = e;
        run.planner_index = pi;
        run.planner = kind;
        rng::Stream init = episode_stream(params.seed, e, EpisodeStream::kInitialState, 0);
        rng::Stream belief_stream = episode_stream(params.seed, e, EpisodeStream::kBeliefPrior, 0);
        Vector x = ParticleBelief::sample(problem.prior, 1, init).particles().row(0).transpose();
        run.initial_state = x;
        ParticleBelief belief = ParticleBelief::sample(problem.prior, N, belief_stream);
        ExecutionContext ctx;
        ctx.threads = 1;
        ctx.cancel = hooks.cancel;
        for (int t = 0; t < params.steps; ++t) {
          if (cancelled()) throw Cancelled();
          EpisodeStep st;
          if (kind == EpisodePlanner::kFirst || kind == EpisodePlanner::kRandom) {
            if (kind == EpisodePlanner::kRandom) {
              rng::Stream pick = episode_stream(params.seed, e, EpisodeStream::kRandomChoice, t);
              st.chosen = std::min(K - 1, static_cast<int>(pick.uniform() * K));
            } else {
              st.chosen = 0;
            }
            st.action = candidates_at_step(candidates, t, horizon, params.open_loop)[static_cast<std::size_t>(st.chosen)]
                            .action(belief, 0);
          } else if (is_pft(kind)) {
            // The search's plan from the N-particle belief: its first action, no candidate.
            const Plan plan = planner.plan(belief, episode_step_key(e, t), t, ctx);
            st.action = plan.action;
            st.certified = plan.certified;
            st.level = kind == EpisodePlanner::kPftSimplified ? params.pft.subset : params.pft.particles;
            st.decision_s = plan.time_s;
          } else {
            const Plan plan = planner.plan(belief, episode_step_key(e, t), t, ctx);
            const Decision& d = plan.decision;
            st.decision_s = d.time_decision_s;
            if (kind == EpisodePlanner::kSimplified) {
              st.chosen = d.levels.front().chosen;
              st.action = candidates_at_step(candidates, t, horizon, params.open_loop)[static_cast<std::size_t>(st.chosen)]
                              .action(belief, 0);
              st.level = d.levels.front().n;
            } else {
              st.chosen = plan.chosen;
              st.action = plan.action;
              st.certified = kind == EpisodePlanner::kRule && plan.certified;
              st.level = kind == EpisodePlanner::kFull ? N : d.n;
            }
            if (kind == EpisodePlanner::kRule && full_check) {
              // The full decision on the same belief and key: its J^N of every candidate.
              const Plan full = full_check->plan(belief, episode_step_key(e, t), t, ctx);
              const auto& J = full.decision.objectives;
              st.full_chosen = full.chosen;
              st.realized_loss = *std::max_element(J.begin(), J.end()) - J[static_cast<std::size_t>(st.chosen)];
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
          const Matrix cov = belief.covariance();
          st.cov_trace = cov.trace();
          const Eigen::Index d = cov.rows();
          st.cov.reserve(static_cast<std::size_t>(d * (d + 1) / 2));
          for (Eigen::Index r = 0; r < d; ++r)
            for (Eigen::Index c = r; c < d; ++c) st.cov.push_back(cov(r, c));
          run.ret += st.reward;
          run.steps.push_back(std::move(st));
          if (hooks.on_step) {
            std::lock_guard<std::mutex> g(lock);
            hooks.on_step(k, t);
          }
          if (params.goal && (x - *params.goal).norm() <= params.goal_radius) {
            run.reached_goal = true;
            break;
          }
        }
        run.finished = true;
        std::lock_guard<std::mutex> g(lock);
        res.runs[static_cast<std::size_t>(k)] = std::move(run);
        ++done;
        if (hooks.on_run) hooks.on_run(res.runs[static_cast<std::size_t>(k)], done, total);
      },
      hooks.cancel);
  return res;
}

namespace {

// Native-order bytes: the runs of one machine family (checkpoints, ranks).
class Writer {
 public:
  template <class T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put_vector(const Vector& v) {
    put(static_cast<std::uint32_t>(v.size()));
    for (Eigen::Index i = 0; i < v.size(); ++i) put(v[i]);
  }
  void put_values(const std::vector<double>& v) {
    put(static_cast<std::uint32_t>(v.size()));
    for (double x : v) put(x);
  }
  std::string out;
};

class Reader {
 public:
  explicit Reader(std::string_view b) : bytes_(b) {}
  template <class T>
  T get() {
    if (bytes_.size() - at_ < sizeof(T)) throw Error("checkpoint: the episodes' payload is truncated");
    T v;
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  bool get_bool() {
    const auto b = get<std::uint8_t>();
    if (b > 1) throw Error("checkpoint: the episodes' payload holds a flag that is neither 0 nor 1");
    return b == 1;
  }
  Vector get_vector(int expected, const char* what) {
    const std::vector<double> x = get_values(expected, what);
    return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
  }
  std::vector<double> get_values(int expected, const char* what) {
    const auto n = get<std::uint32_t>();
    if (static_cast<long long>(n) != expected)
      throw Error(fmt::format("checkpoint: {} has {} entries; {} expected", what, n, expected));
    std::vector<double> v(n);
    for (double& x : v) x = get<double>();
    return v;
  }
  bool at_end() const { return at_ == bytes_.size(); }

 private:
  std::string_view bytes_;
  std::size_t at_ = 0;
};

constexpr std::uint64_t kRunsTag = 0x31534e5552495045ULL;  // "EPIRUNS1"

}  // namespace

std::string serialize_episode_runs(const std::vector<EpisodeRun>& runs) {
  Writer w;
  w.put(kRunsTag);
  w.put(static_cast<std::uint64_t>(runs.size()));
  for (const auto& r : runs) {
    w.put(static_cast<std::int32_t>(r.planner_index));
    w.put(static_cast<std::int32_t>(r.episode));
    w.put(static_cast<std::int32_t>(r.planner));
    w.put(static_cast<std::uint8_t>(r.reached_goal));
    w.put(r.ret);
    w.put_vector(r.initial_state);
    w.put(static_cast<std::uint32_t>(r.steps.size()));
    for (const auto& s : r.steps) {
      w.put(static_cast<std::int32_t>(s.chosen));
      w.put(static_cast<std::uint8_t>(s.certified));
      w.put(static_cast<std::int32_t>(s.level));
      w.put(s.decision_s);
      w.put(s.reward);
      w.put(s.error);
      w.put_vector(s.action);
      w.put_vector(s.state);
      w.put_vector(s.mean);
      w.put(s.cov_trace);
      w.put_values(s.cov);
      w.put(s.realized_loss);
      w.put(static_cast<std::int32_t>(s.full_chosen));
    }
  }
  return std::move(w.out);
}

std::vector<EpisodeRun> parse_episode_runs(std::string_view bytes, const EpisodeParams& params, int state_dim,
                                           int action_dim) {
  Reader r(bytes);
  if (r.get<std::uint64_t>() != kRunsTag) throw Error("checkpoint: the payload does not hold episodes");
  const auto n = r.get<std::uint64_t>();
  const long long P = static_cast<long long>(params.planners.size());
  if (n > static_cast<std::uint64_t>(P * params.count))
    throw Error(fmt::format("checkpoint: holds {} runs; this configuration has {}", n, P * params.count));
  std::vector<EpisodeRun> out;
  std::set<long long> seen;
  for (std::uint64_t i = 0; i < n; ++i) {
    EpisodeRun run;
    run.finished = true;
    run.planner_index = r.get<std::int32_t>();
    run.episode = r.get<std::int32_t>();
    const auto kind = r.get<std::int32_t>();
    if (run.planner_index < 0 || run.planner_index >= P || run.episode < 0 || run.episode >= params.count)
      throw Error(fmt::format("checkpoint: run {} names planner {} and episode {}, outside this configuration", i,
                              run.planner_index, run.episode));
    run.planner = params.planners[static_cast<std::size_t>(run.planner_index)];
    if (kind != static_cast<std::int32_t>(run.planner))
      throw Error(fmt::format("checkpoint: run {} is of another planner than episode.planners[{}]", i, run.planner_index));
    if (!seen.insert(static_cast<long long>(run.planner_index) * params.count + run.episode).second)
      throw Error(fmt::format("checkpoint: run {} repeats planner {} and episode {}", i, run.planner_index, run.episode));
    run.reached_goal = r.get_bool();
    run.ret = r.get<double>();
    run.initial_state = r.get_vector(state_dim, "an initial state");
    const auto steps = r.get<std::uint32_t>();
    if (steps < 1 || steps > static_cast<std::uint32_t>(params.steps))
      throw Error(fmt::format("checkpoint: run {} has {} steps; episode.steps is {}", i, steps, params.steps));
    double sum = 0;
    for (std::uint32_t t = 0; t < steps; ++t) {
      EpisodeStep s;
      s.chosen = r.get<std::int32_t>();
      s.certified = r.get_bool();
      s.level = r.get<std::int32_t>();
      s.decision_s = r.get<double>();
      s.reward = r.get<double>();
      s.error = r.get<double>();
      s.action = r.get_vector(action_dim, "an action");
      s.state = r.get_vector(state_dim, "a state");
      s.mean = r.get_vector(state_dim, "a belief mean");
      s.cov_trace = r.get<double>();
      s.cov = r.get_values(state_dim * (state_dim + 1) / 2, "a covariance");
      s.realized_loss = r.get<double>();
      s.full_chosen = r.get<std::int32_t>();
      sum += s.reward;
      run.steps.push_back(std::move(s));
    }
    if (sum != run.ret) throw Error(fmt::format("checkpoint: run {}'s return is not the sum of its rewards", i));
    out.push_back(std::move(run));
  }
  if (!r.at_end()) throw Error("checkpoint: the episodes' payload has bytes past its last run");
  return out;
}

}  // namespace ploss
