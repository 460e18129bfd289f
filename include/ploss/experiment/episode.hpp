#pragma once
// Episodes: planning in the loop against a simulated world. Each episode draws a true initial
// state from the prior; at every step a planner chooses a candidate from the agent's belief, the
// true state moves with that candidate's first action, the world emits an observation, and the
// agent updates its N-particle belief with the particle filter. The reward of a step is the
// problem's reward of that real filter step; the return is their sum.
//
// Planners, by name (kEpisodePlannerNames):
//   rule        the Planner with the configured DecisionParams (its guarantee and levels);
//   full        every candidate evaluated with all N particles: the objective rule with
//               objective_histories = every history (its estimate is then the N-particle
//               objective J^N exactly), projection and other settings as configured;
//   simplified  the argmax of the simplified objective at the cheapest level levels[0], no
//               guarantee (the paper rule on that one level with a Delta it always accepts);
//   first       always the first candidate (no decision is computed).
// A planner other than rule reports certified = false.
//
// Keys (rng/stream.hpp): every draw of the world and of the agent's belief comes from a stream
// (params.seed, Purpose::kEpisode, {episode, role, step}) (EpisodeStream below), so:
// - the world of episode e is a pure function of (seed, e) and the actions taken: two planners
//   that take the same actions meet the same true states and observations (common random numbers);
// - the agent's belief of episode e, step t, is a pure function of (seed, e) and the actions;
// - the decision at step t of episode e is keyed by plan_seed(seed, step_key) with step_key =
//   e << 32 | t, which never coincides with an episode stream (another purpose).
// Results are the same bits on any thread count (timings aside): episodes run in parallel, each
// a pure function of its keys, the decisions inside on one thread.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ploss/core/execution.hpp"
#include "ploss/core/names.hpp"
#include "ploss/core/types.hpp"
#include "ploss/experiment/planner.hpp"

namespace ploss {

enum class EpisodePlanner { kRule, kFull, kSimplified, kFirst };
// episode.planners' names.
inline constexpr NameTable<EpisodePlanner, 4> kEpisodePlannerNames{{{EpisodePlanner::kRule, "rule"},
                                                                    {EpisodePlanner::kFull, "full"},
                                                                    {EpisodePlanner::kSimplified, "simplified"},
                                                                    {EpisodePlanner::kFirst, "first"}}};
inline std::string to_string(EpisodePlanner p) { return std::string(name_of(kEpisodePlannerNames, p)); }
// The planner named `name`; throws Error("episode.planners: '<name>' is not one of: rule, full,
// simplified, first").
EpisodePlanner episode_planner(const std::string& name);

// The roles of an episode's streams, ids[1] of (seed, Purpose::kEpisode, {episode, role, step}).
enum class EpisodeStream : std::uint64_t {
  kInitialState = 0,  // the true initial state (step 0)
  kMotion = 1,        // the true state's motion noise at step t
  kObservation = 2,   // the observation noise of the state reached at step t
  kBeliefPrior = 3,   // the agent's initial N particles (step 0)
  kFilter = 4,        // the agent's particle filter step t (resampling and motion noise)
};

// The step key of step t of episode e (the decision's seed is plan_seed(seed, key)).
inline std::uint64_t episode_step_key(int episode, int step) {
  return (static_cast<std::uint64_t>(episode) << 32) | static_cast<std::uint32_t>(step);
}

struct EpisodeParams {
  int count = 50;                   // episode.count >= 1
  int steps = 12;                   // episode.steps >= 1: the most steps of an episode
  std::vector<EpisodePlanner> planners = {EpisodePlanner::kRule, EpisodePlanner::kFull};  // episode.planners
  std::optional<Vector> goal;       // episode.goal: stop when |true state - goal| <= goal_radius
  double goal_radius = 0.5;         // episode.goal_radius > 0 (used only with a goal)
  std::uint64_t seed = 1;           // the episodes' seed (run.seed); the decisions use DecisionParams::seed
  int threads = 0;                  // threads over episodes; <= 0: default_threads()
  void validate() const;            // throws Error naming episode.* keys
};

// One step of one episode under one planner.
struct EpisodeStep {
  int chosen = -1;         // the candidate chosen
  bool certified = false;  // the rule certified its statement (rule only)
  int level = 0;           // the decision's accepted level n (N when none); 0 for first
  double decision_s = 0;   // the decision's time
  double reward = 0;       // the problem's reward of the real filter step
  double error = 0;        // |belief mean - true state| after the update
  Vector action;           // the action taken
  Vector state;            // the true state after the step
  Vector mean;             // the belief's mean after the update
  double cov_trace = 0;    // the trace of the belief's covariance after the update
};

struct EpisodeRun {
  int episode = 0;
  EpisodePlanner planner = EpisodePlanner::kRule;
  Vector initial_state;
  std::vector<EpisodeStep> steps;
  double ret = 0;           // the sum of the steps' rewards
  bool reached_goal = false;
};

struct EpisodeResults {
  // runs[p * count + e]: planner params.planners[p], episode e.
  std::vector<EpisodeRun> runs;
};

// Called after each finished (planner, episode) run, under a lock, from the thread that ran it:
// runs done, total.
using EpisodeProgressFn = std::function<void(long long done, long long total)>;

// Runs params.count episodes for every planner of params.planners. Throws Error naming the key
// for bad parameters (the Planner's checks for the decision's, EpisodeParams::validate, a goal of
// another dimension than the state's).
EpisodeResults run_episodes(const Problem& problem, const std::vector<Policy>& candidates,
                            const DecisionParams& decision, const PlannerParams& planner,
                            const EpisodeParams& params, const EpisodeProgressFn& progress = {});

}  // namespace ploss
