#include "ploss/config/config.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <limits>
#include <sstream>
#include <toml++/toml.h>

#include "config/scenario_registry.hpp"
#include "config/toml_reader.hpp"
#include "ploss/core/error.hpp"
#include "ploss/policy/generate.hpp"

// The mapping from the keys to parameter structs (docs/CONFIG.md). The TOML side
// (typed reads, positions in messages, unknown keys, --set) is toml_reader.hpp; the scenario
// kinds and their [scenario] keys are scenario_registry.cpp.

namespace ploss {

namespace {

using config::ConfigReader;
using config::open_unit;
using config::positive;
using config::unit_interval;
using config::vec_of;

// The config offers every reward kind but custom (a function: RewardSpec::custom_reward).
constexpr auto kConfigRewardNames = [] {
  NameTable<RewardSpec::Kind, kRewardKindNames.size() - 1> t{};
  std::size_t i = 0;
  for (const auto& e : kRewardKindNames)
    if (e.value != RewardSpec::Kind::kCustom) t[i++] = e;
  return t;
}();

// The schema: every key, in output order ([scenario]'s model keys come from the table of kinds,
// which an application may extend before it reads a config: built anew at each call).
std::vector<std::string> keys() {
  std::vector<std::string> out = {"scenario.kind"};
  for (const auto& kind : scenario_kinds())
    for (const auto& key : kind.keys)
      if (std::find(out.begin(), out.end(), key) == out.end()) out.push_back(key);
  for (const char* key :
       {"scenario.reward", "scenario.reward_terms", "scenario.reward_weights", "scenario.reward_vector",
        "scenario.reward_precision", "policy.pi", "policy.pi_prime", "policy.candidates", "policy.names",
        "policy.closed_loop_goal", "policy.closed_loop_step", "policy.generate_actions", "policy.generate_depth",
        "policy.generate_then", "policy.generate_random", "belief.particles",
        "tree.horizon", "tree.root_observations", "tree.dwindle", "tree.beliefs_per_observation",
        "simplification.operator", "simplification.n", "simplification.repetitions", "bounds.kind", "bounds.alpha",
        "bounds.z", "characterization.delta_step", "decision.levels", "decision.projection", "decision.cvar_level",
        "decision.delta", "decision.risk", "decision.guarantee", "decision.objective_histories", "decision.objective_replicates", "decision.cost_aware", "planner.kind", "planner.open_loop", "planner.reward_mode", "planner.iterations", "planner.time_limit_s", "planner.depth", "planner.discount", "planner.exploration", "planner.k_action", "planner.alpha_action", "planner.k_observation", "planner.alpha_observation", "planner.particles", "planner.subset", "planner.bounds", "planner.bounds_cutoff", "planner.leaf", "planner.actions", "planner.action_low", "planner.action_high", "episode.count", "episode.steps", "episode.planners", "episode.goal", "episode.goal_radius", "episode.horizon", "episode.open_loop", "filter.resampling", "filter.ess_fraction", "run.seed", "run.threads"})
    out.emplace_back(key);
  return out;
}

// Peak memory of a run, an upper estimate: the filter steps of both trees while a level is built
// (each FilterStep holds the propagated set, the posterior and the log-likelihoods; a belief with
// one child is computed in place over its parent's step, the parents of several children keep
// theirs until their children are made: build_coupled_forest), the tree nodes, (b)'s replicates
// and the per-belief bounds, the samples.
double memory_estimate(const CharacterizationParams& p, int dim) {
  const double N = p.particles, d = dim, m = p.simplification.repetitions;
  const double K = static_cast<double>(p.simplification.n.size());
  double total_nodes = 0, level_steps = 0;
  for (int l = 0; l <= p.tree.horizon; ++l) total_nodes += static_cast<double>(beliefs_at_depth(p.tree, l));
  for (int l = 0; l < p.tree.horizon; ++l) {  // building depth l + 1 from depth l
    const double parents = static_cast<double>(beliefs_at_depth(p.tree, l));
    const double children = static_cast<double>(beliefs_at_depth(p.tree, l + 1));
    level_steps = std::max(level_steps, children + (l > 0 && children > parents ? parents : 0.0));
  }
  const double belief = 8.0 * (N * d + N);
  const double step = 2 * belief + 8.0 * N;
  double bytes = belief;                                   // the root
  bytes += 2 * level_steps * step;                         // the steps of one level (two while parents wait)
  bytes += 2 * total_nodes * (160 + 24 * d);               // tree nodes
  if (p.simplification.op == SimplificationOperator::kB) bytes += 2 * K * total_nodes * m * 8;
  if (p.bounds.kind != BoundKind::kClt) bytes += 2 * 2 * K * total_nodes * 8;
  const double pairs = static_cast<double>(beliefs_at_depth(p.tree, p.tree.horizon));
  bytes += K * pairs * (12 * 8 + 2 * m * 8);               // samples and replicates
  return bytes + 64.0 * 1024 * 1024;                       // the program itself
}

// The vector of a state reward (c of mean_state, the goal of goal_distance): scenario.reward_vector,
// by default the kind's own, else ones (mean_state) or zeros (goal_distance).
Vector read_reward_vector(ConfigReader& r, const ScenarioRead& kind, int dim, bool mean) {
  const Vector def = kind.reward_vector ? *kind.reward_vector : Vector(Vector::Constant(dim, mean ? 1.0 : 0.0));
  return vec_of(r.numbers("scenario.reward_vector", std::vector<double>(def.data(), def.data() + def.size()),
                          static_cast<std::size_t>(dim)));
}

// scenario.reward = "weighted": rho = sum_t w_t rho_t over scenario.reward_terms (distinct names
// among entropy, mean_state, goal_distance; at most one state term, whose vector is
// scenario.reward_vector) with scenario.reward_weights (finite, one per term).
void read_weighted_reward(ConfigReader& r, Problem& problem, const ScenarioRead& kind, int dim) {
  const auto names = r.strings("scenario.reward_terms");
  if (names.empty())
    r.fail("scenario.reward_terms", "scenario.reward = \"weighted\" needs a non-empty list of terms among "
                                    "\"entropy\", \"mean_state\", \"goal_distance\"");
  const auto weights = r.numbers("scenario.reward_weights", {}, names.size());
  std::vector<RewardSpec::Term> terms;
  int state_terms = 0;
  bool mean = false;
  for (std::size_t t = 0; t < names.size(); ++t) {
    const auto k = value_of(kRewardKindNames, names[t]);
    if (!k || (*k != RewardSpec::Kind::kEntropy && *k != RewardSpec::Kind::kMeanState &&
               *k != RewardSpec::Kind::kGoalDistance))
      r.fail("scenario.reward_terms",
             fmt::format("entry {} is '{}'; a term is one of: entropy, mean_state, goal_distance", t, names[t]));
    for (const auto& u : terms)
      if (u.kind == *k) r.fail("scenario.reward_terms", fmt::format("'{}' appears twice", names[t]));
    if (!std::isfinite(weights[t]))
      r.fail("scenario.reward_weights", fmt::format("entry {} is {}; a weight must be finite", t, weights[t]));
    if (*k != RewardSpec::Kind::kEntropy) {
      ++state_terms;
      mean = *k == RewardSpec::Kind::kMeanState;
    }
    terms.push_back({*k, weights[t]});
  }
  if (state_terms > 1)
    r.fail("scenario.reward_terms", "mean_state and goal_distance together would need two vectors; use one of them");
  const Vector v = state_terms ? read_reward_vector(r, kind, dim, mean) : Vector();
  problem.reward = RewardSpec::weighted(std::move(terms), v);
  problem.reward.precision = r.choice("scenario.reward_precision", KernelPrecision::kDouble, kKernelPrecisionNames);
}

// scenario.reward and its keys; the default is the kind's own reward.
void read_reward(ConfigReader& r, Problem& problem, const ScenarioRead& kind, int dim) {
  const RewardSpec::Kind reward = r.choice("scenario.reward", kind.problem.reward.kind, kConfigRewardNames);
  if (reward == RewardSpec::Kind::kEntropy) {
    problem.reward = RewardSpec::entropy();
    problem.reward.precision = r.choice("scenario.reward_precision", KernelPrecision::kDouble, kKernelPrecisionNames);
    return;
  }
  if (reward == RewardSpec::Kind::kWeighted) {
    read_weighted_reward(r, problem, kind, dim);
    return;
  }
  const bool mean = reward == RewardSpec::Kind::kMeanState;
  const Vector v = read_reward_vector(r, kind, dim, mean);
  problem.reward = mean ? RewardSpec::mean_state(v) : RewardSpec::goal_distance(v);
}

// belief.*, tree.* and the two policies of `run`.
void read_tree(ConfigReader& r, RunConfig& c, const ScenarioRead& kind, int dim) {
  CharacterizationParams& p = c.params;
  const CharacterizationParams& d = kind.params;
  p.particles = static_cast<int>(r.integer("belief.particles", d.particles, 2, 2147483647));
  p.tree.horizon = static_cast<int>(r.integer("tree.horizon", d.tree.horizon, 1, 100000));
  p.tree.root_observations = static_cast<int>(r.integer("tree.root_observations", d.tree.root_observations, 1, 2147483647));
  p.tree.dwindle = r.number("tree.dwindle", d.tree.dwindle, "finite and > 0", positive);
  p.tree.beliefs_per_observation = static_cast<int>(r.integer("tree.beliefs_per_observation", 1, 1, 1000000));
  const auto pi = r.vectors("policy.pi", kind.pi(p.tree.horizon), dim);
  const auto pi2 = r.vectors("policy.pi_prime", kind.pi_prime(p.tree.horizon), dim);
  for (const auto& [key, seq] : {std::pair{"policy.pi", &pi}, std::pair{"policy.pi_prime", &pi2}}) {
    if (static_cast<int>(seq->size()) != p.tree.horizon)
      r.fail(key, fmt::format("has {} actions but tree.horizon = {}: one action per depth", seq->size(), p.tree.horizon));
  }
  c.pi = Policy::open_loop(pi, "pi");
  c.pi_prime = Policy::open_loop(pi2, "pi_prime");
}

// simplification.*, bounds.*, characterization.*, filter.*, run.*.
void read_simplification(ConfigReader& r, RunConfig& c, const CharacterizationParams& d) {
  CharacterizationParams& p = c.params;
  p.simplification.op = r.choice("simplification.operator", SimplificationOperator::kA, kSimplificationOperatorNames);
  std::vector<long long> def_n(d.simplification.n.begin(), d.simplification.n.end());
  const auto ns = r.integers("simplification.n", def_n);
  if (ns.empty()) r.fail("simplification.n", "needs at least one level");
  p.simplification.n.clear();
  for (std::size_t i = 0; i < ns.size(); ++i) {
    if (ns[i] < 2 || ns[i] > p.particles)
      r.fail("simplification.n", fmt::format("entry {} is {}; each n must be in [2, belief.particles = {}]", i, ns[i], p.particles));
    // The same level twice would only compute it twice (its draws depend on n, not on its place).
    for (std::size_t j = 0; j < i; ++j)
      if (ns[j] == ns[i])
        r.fail("simplification.n", fmt::format("entry {} is {}, the same level as entry {}; each n may appear only once", i, ns[i], j));
    p.simplification.n.push_back(static_cast<int>(ns[i]));
  }
  p.simplification.repetitions = static_cast<int>(r.integer("simplification.repetitions", d.simplification.repetitions, 2, 1000000));
  p.bounds.kind = r.choice("bounds.kind", BoundKind::kClt, kBoundKindNames);
  p.bounds.alpha = r.number("bounds.alpha", d.bounds.alpha, "in (0, 1)", open_unit);
  if (r.has("bounds.z") || d.bounds.z) {
    p.bounds.z = r.number("bounds.z", d.bounds.z.value_or(2.56), "finite and > 0", positive);
  } else {
    p.bounds.z.reset();
  }
  p.delta_step = r.number("characterization.delta_step", d.delta_step, "finite and > 0", positive);
  c.problem.filter.resampling =
      r.choice("filter.resampling", ParticleFilterParams::Resampling::kAlways, kResamplingNames);
  c.problem.filter.ess_fraction = r.number("filter.ess_fraction", 0.5, "in (0, 1]", unit_interval);
  p.seed = static_cast<std::uint64_t>(r.integer("run.seed", 1, 0, std::numeric_limits<long long>::max()));
  p.threads = static_cast<int>(r.integer("run.threads", 0, 0, 4096));
}

// Cross-checks that need several keys.
void check_combinations(ConfigReader& r, const RunConfig& c) {
  const CharacterizationParams& p = c.params;
  if (p.tree.root_observations > p.particles)
    r.fail("tree.root_observations", fmt::format("exceeds belief.particles = {}: observations are drawn without replacement", p.particles));
  if (p.bounds.kind == BoundKind::kMinMax && c.problem.reward.kind != RewardSpec::Kind::kMeanState)
    r.fail("bounds.kind", "minmax bounds hold for scenario.reward = \"mean_state\" only; a weighted sum is "
                          "not one (use bounds.kind = \"clt\")");
  if (p.bounds.kind == BoundKind::kEntropyAnalytic && c.problem.reward.kind != RewardSpec::Kind::kEntropy)
    r.fail("bounds.kind", "entropy_analytic bounds hold for scenario.reward = \"entropy\" only; a weighted sum is "
                          "not one (use bounds.kind = \"clt\")");
}

// The tree search's [planner] keys (search/pft.hpp), read only for planner.kind = "pft" or an
// episode.planners list that names a pft-* planner (the candidates planner's resolved config
// stays as it was otherwise); given with neither they are an error.
void read_tree_search(ConfigReader& r, RunConfig& c, int dim, bool pft_named) {
  static const char* const kKeys[] = {"reward_mode", "iterations", "time_limit_s", "depth", "discount",
                                      "exploration", "k_action", "alpha_action", "k_observation",
                                      "alpha_observation", "particles", "subset", "bounds", "bounds_cutoff", "leaf", "actions",
                                      "action_low", "action_high"};
  if (c.planner.kind != PlannerKind::kPft && !pft_named) {
    for (const char* k : kKeys)
      if (r.has(std::string("planner.") + k))
        r.fail(std::string("planner.") + k,
               fmt::format("is a key of planner.kind = \"pft\"; planner.kind is \"{}\" and episode.planners names no "
                           "pft-* planner (pft-full, pft-bounds, pft-simplified)",
                           to_string(c.planner.kind)));
    return;
  }
  PftParams& p = c.planner.pft;
  const PftParams d;
  p.reward_mode = r.choice("planner.reward_mode", d.reward_mode, kPftRewardModeNames);
  p.iterations = static_cast<int>(r.integer("planner.iterations", d.iterations, 0, 2147483647));
  p.time_limit_s = r.number("planner.time_limit_s", d.time_limit_s, "finite and >= 0", [](double v) {
    return std::isfinite(v) && v >= 0;
  });
  p.depth = static_cast<int>(r.integer("planner.depth", d.depth, 1, 100000));
  p.discount = r.number("planner.discount", d.discount, "in (0, 1]", [](double v) { return v > 0 && v <= 1; });
  p.exploration = r.number("planner.exploration", d.exploration, "finite and >= 0", [](double v) {
    return std::isfinite(v) && v >= 0;
  });
  p.k_action = r.number("planner.k_action", d.k_action, "finite and > 0", positive);
  p.alpha_action = r.number("planner.alpha_action", d.alpha_action, "in [0, 1)", [](double v) { return v >= 0 && v < 1; });
  p.k_observation = r.number("planner.k_observation", d.k_observation, "finite and > 0", positive);
  p.alpha_observation =
      r.number("planner.alpha_observation", d.alpha_observation, "in [0, 1)", [](double v) { return v >= 0 && v < 1; });
  p.particles = static_cast<int>(r.integer("planner.particles", d.particles, 2, 2147483647));
  p.subset = static_cast<int>(r.integer("planner.subset", std::min(d.subset, p.particles), 1, p.particles));
  p.bounds = r.choice("planner.bounds", d.bounds, kPftBoundsNames);
  p.bounds_cutoff = r.number("planner.bounds_cutoff", d.bounds_cutoff, "in (0, 100]", [](double v) {
    return v > 0 && v <= 100;
  });
  p.leaf = r.choice("planner.leaf", d.leaf, kPftLeafNames);
  if (r.has("planner.actions")) p.actions = r.vectors("planner.actions", {}, dim);
  if (r.has("planner.action_low") || r.has("planner.action_high")) {
    if (!p.actions.empty())
      r.fail("planner.action_low", "is given with planner.actions: give a discrete set or a box, not both");
    p.action_low = vec_of(r.numbers("planner.action_low", {}, static_cast<std::size_t>(dim)));
    p.action_high = vec_of(r.numbers("planner.action_high", {}, static_cast<std::size_t>(dim)));
  }
  p.seed = c.decision.seed;  // a Planner keys each plan with plan_seed(run.seed, step key) instead
  try {
    p.validate(dim);
    check_pft_fits(c.problem, p);
  } catch (const Error& e) {
    const std::string what = e.what();
    const auto colon = what.find(": ");
    if (colon == std::string::npos) throw;
    r.fail(what.substr(0, colon), what.substr(colon + 2));
  }
}

// policy.generate_*: generated candidates (policy/generate.hpp), none when no generate key is set.
std::vector<Policy> read_generated(ConfigReader& r, const CharacterizationParams& p, int dim,
                                   const Policy::Fn& goal_seeking) {
  if (!r.has("policy.generate_actions") && !r.has("policy.generate_depth") && !r.has("policy.generate_random") &&
      !r.has("policy.generate_then"))
    return {};
  CandidateGeneration g;
  g.actions = r.vectors("policy.generate_actions", {}, dim);
  if (g.actions.empty())
    r.fail("policy.generate_actions", fmt::format("needs a non-empty list of actions of dimension {} (e.g. [[1, 0], [0, 1]])", dim));
  g.horizon = p.tree.horizon;
  g.depth = static_cast<int>(r.integer("policy.generate_depth", 0, 0, p.tree.horizon));
  g.random = static_cast<int>(r.integer("policy.generate_random", 0, 0, kMaxGeneratedCandidates));
  if (g.depth == 0 && g.random == 0)
    r.fail("policy.generate_depth", "policy.generate_actions needs policy.generate_depth >= 1 or policy.generate_random >= 1");
  const std::string then = r.str("policy.generate_then", "repeat", {"repeat", "goal-seeking"});
  if (then == "goal-seeking") {
    if (!goal_seeking) r.fail("policy.generate_then", "'goal-seeking' needs policy.closed_loop_goal");
    g.then_policy = goal_seeking;
    g.then_name = "goal-seeking";
  }
  g.seed = p.seed;
  try {
    return generated_candidates(g);
  } catch (const Error& e) {
    r.fail(g.depth > 0 ? "policy.generate_depth" : "policy.generate_random", e.what());
  }
  return {};
}

// `decide`: the candidates (policy.candidates, the generated ones, the closed-loop one) and [decision].
void read_decision(ConfigReader& r, RunConfig& c, int dim) {
  const CharacterizationParams& p = c.params;
  const auto seqs = r.sequences("policy.candidates", dim);
  const auto names = r.strings("policy.names");
  for (std::size_t k = 0; k < seqs.size(); ++k) {
    if (static_cast<int>(seqs[k].size()) != p.tree.horizon)
      r.fail("policy.candidates", fmt::format("candidate {} has {} actions but tree.horizon = {}", k, seqs[k].size(), p.tree.horizon));
    c.candidates.push_back(Policy::open_loop(seqs[k], k < names.size() ? names[k] : fmt::format("candidate{}", k)));
  }
  // Closed loop: head for the goal from the belief's mean, at most `step` per action.
  Policy::Fn goal_seeking;
  if (r.has("policy.closed_loop_goal")) {
    const auto goal = vec_of(r.numbers("policy.closed_loop_goal", {}, static_cast<std::size_t>(dim)));
    const double step = r.number("policy.closed_loop_step", 1.0, "finite and > 0", positive);
    goal_seeking = [goal, step](const ParticleBelief& b, int) -> Vector {
      const Vector d = goal - b.mean();
      const double len = d.norm();
      return len > step ? Vector(d * (step / len)) : d;
    };
  }
  for (auto& g : read_generated(r, p, dim, goal_seeking)) c.candidates.push_back(std::move(g));
  if (goal_seeking)
    c.candidates.push_back(Policy::closed_loop(
        goal_seeking, dim, seqs.size() + 1 <= names.size() ? names[seqs.size()] : "goal-seeking (closed loop)",
        p.tree.horizon));
  if (c.candidates.empty()) c.candidates = {c.pi, c.pi_prime};
  if (c.candidates.size() < 2) r.fail("policy.candidates", "decide needs at least 2 candidates (with the closed-loop one)");
  DecisionParams& dp = c.decision;
  dp = decision_params(p);
  const std::vector<long long> def_levels(dp.levels.begin(), dp.levels.end());
  const auto levels = r.integers("decision.levels", def_levels);
  if (levels.empty()) r.fail("decision.levels", "needs at least one level");
  dp.levels.clear();
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (levels[i] < 2 || levels[i] > p.particles)
      r.fail("decision.levels", fmt::format("entry {} is {}; each n must be in [2, belief.particles = {}]", i, levels[i], p.particles));
    if (i > 0 && levels[i] <= levels[i - 1]) r.fail("decision.levels", "must be strictly increasing (cheapest first)");
    dp.levels.push_back(static_cast<int>(levels[i]));
  }
  dp.projection = r.choice("decision.projection", Projection::kExpectation, kProjectionNames);
  dp.cvar_level = r.number("decision.cvar_level", 0.1, "in (0, 1]", unit_interval);
  dp.delta = r.number("decision.delta", 1.0, "finite and >= 0", [](double v) { return v >= 0; });
  dp.risk = r.number("decision.risk", 0.1, "in (0, 1)", open_unit);
  // The rules' names are the table's (a rule added to it is a value here too).
  const std::string rule = r.str("decision.guarantee", "objective", {});
  try {
    dp.guarantee = decision_guarantee(rule);
  } catch (const Error&) {
    r.fail("decision.guarantee", fmt::format("'{}' is not one of: {}", rule, fmt::join(decision_guarantee_names(), ", ")));
  }
  dp.objective_histories = static_cast<int>(r.integer("decision.objective_histories", 0, 0, 1LL << 30));
  if (dp.objective_histories == 1)
    r.fail("decision.objective_histories", "must be 0 (max(30, P / 10)) or >= 2 (a standard deviation needs two histories)");
  dp.objective_replicates = static_cast<int>(r.integer("decision.objective_replicates", 0, 0, 1 << 20));
  dp.cost_aware = r.boolean("decision.cost_aware", true);
  // `ploss plan` (experiment/planner.hpp): the planner over these candidates and decision settings.
  c.planner.kind = r.choice("planner.kind", PlannerKind::kCandidates, kPlannerKindNames);
  c.planner.open_loop = r.choice("planner.open_loop", OpenLoopMode::kShift, kOpenLoopModeNames);
  // `ploss episode` (experiment/episode.hpp): episodes of the planners in a simulated world (the
  // planners first: a pft-* planner makes the [planner] pft keys readable).
  EpisodeParams& ep = c.episode;
  if (r.has("episode.planners")) {
    const auto names = r.strings("episode.planners");
    if (names.empty()) r.fail("episode.planners", "needs at least one planner");
    ep.planners.clear();
    for (const auto& n : names) {
      const auto v = value_of(kEpisodePlannerNames, n);
      if (!v) r.fail("episode.planners", fmt::format("'{}' is not one of: {}", n, names_list(kEpisodePlannerNames)));
      ep.planners.push_back(*v);
    }
  }
  const bool pft_named = std::any_of(ep.planners.begin(), ep.planners.end(), is_pft);
  read_tree_search(r, c, dim, pft_named);
  ep.pft = c.planner.pft;
  ep.count = static_cast<int>(r.integer("episode.count", 50, 1, 1LL << 31));
  ep.steps = static_cast<int>(r.integer("episode.steps", p.tree.horizon, 1, 1LL << 31));
  if (r.has("episode.goal"))
    ep.goal = vec_of(r.numbers("episode.goal", {}, static_cast<std::size_t>(c.problem.prior.dim())));
  ep.goal_radius = r.number("episode.goal_radius", 0.5, "finite and > 0", positive);
  // The planning horizon: every candidate holds tree.horizon actions (policy.candidates), and at
  // step 0 both modes read actions 0 .. L - 1, so a longer L would plan with actions the config
  // never gave (the last one repeated); shorter is a plan's first L actions (restart) or the
  // window from step t (shift, the last action repeated once the sequence runs out).
  ep.horizon = static_cast<int>(r.integer("episode.horizon", p.tree.horizon, 1, 1LL << 31));
  if (ep.horizon > p.tree.horizon)
    r.fail("episode.horizon", fmt::format("is {}; the candidates hold tree.horizon = {} actions, so the planning "
                                          "horizon must be in [1, {}] (with open_loop = shift or restart alike, step 0 "
                                          "reads actions 0 .. horizon - 1)",
                                          ep.horizon, p.tree.horizon, p.tree.horizon));
  ep.open_loop = r.choice("episode.open_loop", c.planner.open_loop, kOpenLoopModeNames);
  ep.seed = dp.seed;  // run.seed: the world's streams; the decisions' are plan_seed(run.seed, key)
  ep.threads = dp.threads;
  // The rule must apply to the reward and the projection (experiment/decision.hpp).
  try {
    check_guarantee_fits(c.problem, dp);
  } catch (const Error& e) {
    std::string what = e.what();
    const std::string prefix = "decision.guarantee: ";
    if (what.rfind(prefix, 0) == 0) what = what.substr(prefix.size());
    r.fail("decision.guarantee", fmt::format("'{}': {}", to_string(dp.guarantee), what));
  }
}

// The resolved configuration, in schema order: TOML, JSON and the fingerprint for --resume.
void resolve(ConfigReader& r, RunConfig& c) {
  toml::table& res = r.resolved();
  std::ostringstream tml, js;
  tml << res;
  js << toml::json_formatter{res};
  c.resolved_toml = tml.str();
  c.resolved_json = js.str();
  toml::table fp = res;
  if (auto* run = fp["run"].as_table()) run->erase("threads");
  std::ostringstream f;
  f << fp;
  c.fingerprint = f.str();
}

const ScenarioKind& read_kind(ConfigReader& r) {
  const auto& kinds = scenario_kinds();
  std::string v(kinds.front().name);
  if (const auto* n = r.node("scenario.kind")) {
    if (!n->is_string()) r.fail("scenario.kind", fmt::format("expected a string, got {}", config::type_name(*n)));
    v = n->as_string()->get();
  }
  for (const auto& k : kinds) {
    if (k.name != v) continue;
    r.record("scenario.kind", v);
    return k;
  }
  std::string list;
  for (const auto& k : kinds) list += (list.empty() ? "" : ", ") + std::string(k.name);
  r.fail("scenario.kind", fmt::format("'{}' is not one of: {}", v, list));
}

// A [scenario] key of another kind (scenario.beacons with kind = "toy") is an error: the kind
// would never read it, so it would be ignored without a word. The keys every kind reads (kind
// and the reward's) are listed by no kind.
void check_kind_keys(const ConfigReader& r, const toml::table& t, const ScenarioKind& kind) {
  const auto* section = t["scenario"].as_table();
  if (!section) return;
  const auto& kinds = scenario_kinds();
  const auto lists = [](const ScenarioKind& k, const std::string& key) {
    return std::find(k.keys.begin(), k.keys.end(), key) != k.keys.end();
  };
  for (const auto& [name, value] : *section) {
    const std::string key = "scenario." + std::string(name.str());
    if (lists(kind, key)) continue;
    std::string owners;
    for (const auto& k : kinds)
      if (lists(k, key)) owners += (owners.empty() ? "" : ", ") + std::string(k.name);
    if (owners.empty()) continue;  // a key of every kind (or unknown: check_known)
    std::string accepted = "kind";
    for (const auto& k : kind.keys) accepted += ", " + k.substr(std::string("scenario.").size());
    for (const auto& k : config::common_scenario_keys())
      if (k != "scenario.kind" && k != "scenario.kind" &&
          std::none_of(kinds.begin(), kinds.end(), [&](const auto& other) { return lists(other, k); }))
        accepted += ", " + k.substr(std::string("scenario.").size());
    r.fail(key, fmt::format("scenario.kind = \"{}\" does not read this key (a key of kind {}); the keys of kind {}: {}",
                            kind.name, owners, kind.name, accepted));
  }
}

RunConfig build(toml::table& t, const std::string& source, std::vector<std::string> overridden) {
  ConfigReader r(t, source, std::move(overridden));
  const ScenarioKind& kind = read_kind(r);
  check_kind_keys(r, t, kind);
  ScenarioReader reader(r);
  ScenarioRead read = kind.read(reader);
  RunConfig c(read.problem);
  c.source = source;
  c.kind = std::string(kind.name);
  c.beacons = read.beacons;
  const int dim = c.problem.prior.dim();
  read_reward(r, c.problem, read, dim);
  read_tree(r, c, read, dim);
  read_simplification(r, c, read.params);
  check_combinations(r, c);
  read_decision(r, c, dim);
  c.memory_estimate_bytes = memory_estimate(c.params, dim);
  resolve(r, c);
  return c;
}

RunConfig parse_impl(toml::table t, const std::string& source, const std::vector<std::string>& overrides) {
  const std::vector<std::string> known = keys();
  config::check_known(t, known, "", source);
  std::vector<std::string> set_keys;
  for (const auto& o : overrides) set_keys.push_back(config::apply_override(t, known, o));
  return build(t, source, std::move(set_keys));
}

}  // namespace

std::vector<std::string> config_keys() { return keys(); }

namespace {
template <class E, std::size_t K>
std::vector<std::string> canonical(const NameTable<E, K>& t) {
  std::vector<std::string> out;
  for (const auto& e : t)
    if (!e.alias) out.emplace_back(e.name);
  return out;
}
}  // namespace

std::vector<ConfigChoice> config_choices() {
  std::vector<ConfigChoice> out;
  {  // built anew at each call: an application may add scenario kinds
    ConfigChoice kinds{"scenario.kind", {}};
    for (const auto& k : scenario_kinds()) kinds.names.emplace_back(k.name);
    out.push_back(kinds);
    out.push_back({"scenario.noise", canonical(kBeaconNoiseNames)});
    out.push_back({"scenario.reward", canonical(kConfigRewardNames)});
    out.push_back({"scenario.reward_precision", canonical(kKernelPrecisionNames)});
    out.push_back({"simplification.operator", canonical(kSimplificationOperatorNames)});
    out.push_back({"bounds.kind", canonical(kBoundKindNames)});
    out.push_back({"decision.projection", canonical(kProjectionNames)});
    out.push_back({"decision.guarantee", decision_guarantee_names()});
    out.push_back({"planner.kind", canonical(kPlannerKindNames)});
    out.push_back({"planner.open_loop", canonical(kOpenLoopModeNames)});
    out.push_back({"planner.reward_mode", canonical(kPftRewardModeNames)});
    out.push_back({"planner.bounds", canonical(kPftBoundsNames)});
    out.push_back({"planner.leaf", canonical(kPftLeafNames)});
    out.push_back({"episode.open_loop", canonical(kOpenLoopModeNames)});
    out.push_back({"filter.resampling", canonical(kResamplingNames)});
  }
  return out;
}

RunConfig parse_config(std::string_view text, const std::string& source, const std::vector<std::string>& overrides) {
  toml::table t;
  try {
    t = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw Error(fmt::format("{}:{}:{}: not valid TOML: {}", source, e.source().begin.line, e.source().begin.column,
                            e.description()));
  }
  return parse_impl(std::move(t), source, overrides);
}

RunConfig load_config(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open the config file (missing or unreadable)", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw Error(fmt::format("{}: the config file is empty", path));
  return parse_config(text, path, overrides);
}

}  // namespace ploss
