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
//   first       always the first candidate (no decision is computed);
//   random      a candidate drawn uniformly at every step from the episode's stream
//               (seed, e, EpisodeStream::kRandomChoice, t): reproducible, thread-independent,
//               the same draws for every planner list (no decision is computed);
//   pft-full, pft-bounds, pft-simplified
//               the tree search (search/pft.hpp) with EpisodeParams::pft (the config's [planner]
//               pft keys) and its reward_mode replaced by the name's; the candidates are not used.
//               Each step plans from the agent's N-particle belief with the step key below (the
//               search resamples it to C = pft.particles with the low-variance resampler from
//               its keyed stream (plan_seed, kPlanner, {0}), used as it is when N = C) and acts
//               with the plan's first action. Their steps record chosen = -1 (no candidate),
//               certified as the Plan says (pft-bounds: true, the same action as pft-full with
//               probability one), level = C (pft-full, pft-bounds) or the subset n
//               (pft-simplified), decision_s = the plan's time.
// rule and pft-bounds report certified as their Plan; the other planners certified = false.
//
// The planning horizon is EpisodeParams::horizon (the decisions' trees have that depth; 0: the
// decision's tree.horizon) and open-loop candidates are read with EpisodeParams::open_loop
// (candidates_at_step: shift reads actions t .. t + L - 1, restart 0 .. L - 1, the last action
// repeated past a sequence's end).
//
// Validation (EpisodeParams::validate_full): at every step of `rule`, the `full` decision is also
// made on the same belief with the same step key; realized_loss = J^N(full's choice) - J^N(rule's
// choice) >= 0, both J^N from that full evaluation (0 when the choices agree).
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
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ploss/core/execution.hpp"
#include "ploss/core/names.hpp"
#include "ploss/core/types.hpp"
#include "ploss/experiment/planner.hpp"

namespace ploss {

// The values are stored in checkpoints: new planners go at the end.
enum class EpisodePlanner { kRule, kFull, kSimplified, kFirst, kRandom, kPftFull, kPftBounds, kPftSimplified };
// episode.planners' names.
inline constexpr NameTable<EpisodePlanner, 8> kEpisodePlannerNames{
    {{EpisodePlanner::kRule, "rule"},
     {EpisodePlanner::kFull, "full"},
     {EpisodePlanner::kSimplified, "simplified"},
     {EpisodePlanner::kFirst, "first"},
     {EpisodePlanner::kRandom, "random"},
     {EpisodePlanner::kPftFull, "pft-full"},
     {EpisodePlanner::kPftBounds, "pft-bounds"},
     {EpisodePlanner::kPftSimplified, "pft-simplified"}}};
inline std::string to_string(EpisodePlanner p) { return std::string(name_of(kEpisodePlannerNames, p)); }
// The planner named `name`; throws Error("episode.planners: '<name>' is not one of: rule, full,
// simplified, first, random, pft-full, pft-bounds, pft-simplified").
EpisodePlanner episode_planner(const std::string& name);
// Whether p is one of the tree-search planners (pft-*), and the reward mode its name gives.
inline bool is_pft(EpisodePlanner p) {
  return p == EpisodePlanner::kPftFull || p == EpisodePlanner::kPftBounds || p == EpisodePlanner::kPftSimplified;
}
inline PftRewardMode pft_reward_mode(EpisodePlanner p) {
  return p == EpisodePlanner::kPftBounds       ? PftRewardMode::kBounds
         : p == EpisodePlanner::kPftSimplified ? PftRewardMode::kSimplified
                                               : PftRewardMode::kFull;
}

// The roles of an episode's streams, ids[1] of (seed, Purpose::kEpisode, {episode, role, step}).
enum class EpisodeStream : std::uint64_t {
  kInitialState = 0,  // the true initial state (step 0)
  kMotion = 1,        // the true state's motion noise at step t
  kObservation = 2,   // the observation noise of the state reached at step t
  kBeliefPrior = 3,   // the agent's initial N particles (step 0)
  kFilter = 4,        // the agent's particle filter step t (resampling and motion noise)
  kRandomChoice = 5,  // the `random` planner's candidate at step t
};

// The runs k = planner * count + episode (EpisodeResults::runs' order) in the order they are
// made: episode by episode, every planner of an episode in turn, so that a shared machine's
// changing load falls on every planner alike (their planning times are compared within one run).
// The results do not depend on the order.
inline std::vector<long long> episode_run_order(int planners, int count) {
  std::vector<long long> order;
  order.reserve(static_cast<std::size_t>(planners) * static_cast<std::size_t>(count));
  for (int e = 0; e < count; ++e)
    for (int p = 0; p < planners; ++p) order.push_back(static_cast<long long>(p) * count + e);
  return order;
}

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
  int horizon = 0;                  // episode.horizon: the planning horizon L; <= 0: the decision's tree.horizon
  OpenLoopMode open_loop = OpenLoopMode::kShift;  // episode.open_loop: how open-loop candidates are read
  bool validate_full = false;       // --validate: also the full decision at every step of `rule`
  std::uint64_t seed = 1;           // the episodes' seed (run.seed); the decisions use DecisionParams::seed
  // The pft-* planners' search ([planner] pft keys); reward_mode is replaced by the planner's
  // name and seed by plan_seed(DecisionParams::seed, step key) at every step.
  PftParams pft;
  int threads = 0;                  // threads over episodes; <= 0: default_threads()
  void validate() const;            // throws Error naming episode.* keys
};

// One step of one episode under one planner.
struct EpisodeStep {
  int chosen = -1;         // the candidate chosen; -1 for pft-*
  bool certified = false;  // the Plan's certified (rule, pft-bounds); false otherwise
  int level = 0;           // the decision's accepted level n (N when none); 0 for first and random;
                           // pft-*: C (full, bounds) or the subset n (simplified)
  double decision_s = 0;   // the decision's time
  double reward = 0;       // the problem's reward of the real filter step
  double error = 0;        // |belief mean - true state| after the update
  Vector action;           // the action taken
  Vector state;            // the true state after the step
  Vector mean;             // the belief's mean after the update
  double cov_trace = 0;    // the trace of the belief's covariance after the update
  // The covariance's upper triangle, row by row: d (d + 1) / 2 entries (more than a Vector holds
  // for d >= 4).
  std::vector<double> cov;
  // Validation (rule with validate_full only): J^N(full's choice) - J^N(this choice) >= 0 and
  // full's choice on the same belief; NaN and -1 otherwise.
  double realized_loss = std::numeric_limits<double>::quiet_NaN();
  int full_chosen = -1;
};

struct EpisodeRun {
  bool finished = false;    // false: not run by this call (EpisodeHooks::only) or cancelled
  int episode = 0;
  int planner_index = 0;    // the position in EpisodeParams::planners
  EpisodePlanner planner = EpisodePlanner::kRule;
  Vector initial_state;
  std::vector<EpisodeStep> steps;
  double ret = 0;           // the sum of the steps' rewards
  bool reached_goal = false;
};

struct EpisodeResults {
  // runs[p * count + e]: planner params.planners[p], episode e (the run index k = p * count + e).
  std::vector<EpisodeRun> runs;
};

// What a caller adds to run_episodes: a subset of the runs (to resume, or one rank's share), a
// cancel flag, and callbacks. Each run is a pure function of its keys, so running a subset and
// merging gives the bits of running them all.
struct EpisodeHooks {
  std::optional<std::vector<long long>> only;  // the run indices k to run; nullopt: all
  const std::atomic<bool>* cancel = nullptr;   // checked between steps and inside the decisions
  // After each finished run, under a lock, from the thread that ran it: the run, runs finished
  // by this call, runs this call makes.
  std::function<void(const EpisodeRun& run, long long done, long long total)> on_run;
  // After each step, under the same lock: the run index, the step.
  std::function<void(long long k, int step)> on_step;
};

// What run_episodes refuses, without running anything (for a caller that must refuse bad input
// before it writes): EpisodeParams::validate, the goal's dimension, a closed-loop candidate
// defined for fewer depths than the horizon (episode.horizon), `full` or validate_full with a
// projection the objective rule does not take, a pft-* planner whose search params do not
// validate (planner.<key>) or whose reward mode the problem does not fit (episode.planners). The
// Planner's own checks are not repeated.
void check_episodes(const Problem& problem, const std::vector<Policy>& candidates, const DecisionParams& decision,
                    const EpisodeParams& params);

// Runs params.count episodes for every planner of params.planners (those of hooks.only). Throws
// Error naming the key for bad parameters (the Planner's checks for the decision's,
// EpisodeParams::validate, a goal of another dimension than the state's, a closed-loop candidate
// shorter than the horizon), Cancelled when *hooks.cancel became true (the runs finished until
// then were given to on_run).
EpisodeResults run_episodes(const Problem& problem, const std::vector<Policy>& candidates,
                            const DecisionParams& decision, const EpisodeParams& params,
                            const EpisodeHooks& hooks = {});

// The runs as bytes (native byte order: checkpoints and ranks of one machine family) and back.
// parse_episode_runs checks the structure against the parameters (planner, episode, dimensions,
// step counts) and throws Error("checkpoint: <what is wrong>") otherwise.
std::string serialize_episode_runs(const std::vector<EpisodeRun>& runs);
std::vector<EpisodeRun> parse_episode_runs(std::string_view bytes, const EpisodeParams& params, int state_dim,
                                           int action_dim);

}  // namespace ploss
