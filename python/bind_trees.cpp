// The Python bindings: policies, problems and the parameters of trees, simplification and bounds.
#include "bindings.hpp"

namespace ploss_py {

void bind_trees(py::module_& m) {
  // ----------------------------------------------------------------------------------- policies, problems
  py::class_<Policy>(m, "Policy",
                     "A policy pi(belief, depth) -> action: an open-loop action sequence or a closed-loop function. "
                     "Calling it gives the action.")
      .def_static(
          "open_loop",
          [](const py::object& actions, std::string name) {
            return Policy::open_loop(rows_of(to_rows(actions, "Policy.open_loop: actions", "(L, d)")), std::move(name));
          },
          py::arg("actions"), py::arg("name") = "open-loop", "a_l = actions[l]; actions of shape (L, d).")
      .def_static("closed_loop", &py_closed_loop, py::arg("fn"), py::arg("action_dim"), py::arg("name") = "closed-loop",
                  py::arg("horizon") = 0,
                  "a_l = fn(belief, depth) for a Python callable returning an array of shape (action_dim,); horizon = "
                  "how many depths it is defined for (0: any). The library calls fn from its worker threads, one at "
                  "a time under the GIL; each call gets a copy of the belief.")
      .def(
          "__call__", [](const Policy& p, const ParticleBelief& b, int depth) { return vec_numpy(p.action(b, depth)); },
          py::arg("belief"), py::arg("depth"), "The action at this belief and depth, shape (d,).")
      .def_property_readonly("is_open_loop", &Policy::is_open_loop, "True for an action sequence.")
      .def_property_readonly(
          "actions",
          [](const Policy& p) -> py::object {
            if (!p.is_open_loop()) return py::none();
            return rows_numpy(p.actions());
          },
          "The sequence, shape (L, d), or None for a closed-loop policy.")
      .def_property_readonly("action_dim", &Policy::action_dim, "d of the actions.")
      .def_property_readonly("horizon", &Policy::horizon, "Open loop: L; closed loop: the horizon given (0: any).")
      .def_property_readonly("name", &Policy::name, "The policy's name (in decisions).")
      .def("__repr__", [](const Policy& p) {
        return p.is_open_loop()
                   ? fmt::format("Policy.open_loop(name='{}', L={}, d={})", p.name(), p.horizon(), p.action_dim())
                   : fmt::format("Policy.closed_loop(name='{}', d={})", p.name(), p.action_dim());
      });

  py::class_<Problem>(m, "Problem",
                      "A planning problem: transition and observation models, the prior of the root belief, the "
                      "belief-dependent reward and the filter's settings.")
      .def(py::init([](const py::object& transition, const py::object& observation, const py::object& prior,
                       const py::object& reward, const py::object& reward_vector,
                       std::optional<ParticleFilterParams> filter, std::string name) {
             RewardSpec r;
             if (PyCallable_Check(reward.ptr())) {
               r = py_custom_reward(reward);
             } else if (py::isinstance<py::dict>(reward)) {
               // {term: weight, ...} in order: the weighted sum (scenario.reward = "weighted").
               std::vector<RewardSpec::Term> terms;
               for (const auto& [key, weight] : reward.cast<py::dict>()) {
                 const std::string name = py::str(key);
                 const auto k = value_of(kRewardKindNames, name);
                 if (!k || !(*k == RewardSpec::Kind::kEntropy || *k == RewardSpec::Kind::kMeanState ||
                             *k == RewardSpec::Kind::kGoalDistance))
                   throw Error(fmt::format("Problem: a weighted reward's term is 'entropy', 'mean_state' or "
                                           "'goal_distance', got '{}'",
                                           name));
                 terms.push_back({*k, weight.cast<double>()});
               }
               r = RewardSpec::weighted(std::move(terms), reward_vector.is_none()
                                                              ? Vector()
                                                              : to_vector(reward_vector, "Problem: reward_vector"));
             } else {
               if (!py::isinstance<py::str>(reward))
                 throw py::type_error("Problem: reward must be a string, a dict {term: weight} or a callable");
               const std::string kind = reward.cast<std::string>();
               const auto k = value_of(kRewardKindNames, kind);  // the config's spellings
               if (k == RewardSpec::Kind::kEntropy) {
                 r = RewardSpec::entropy();
               } else if (k == RewardSpec::Kind::kMeanState || k == RewardSpec::Kind::kGoalDistance) {
                 if (reward_vector.is_none())
                   throw Error(fmt::format("Problem: the {} reward needs reward_vector", kind));
                 const Vector v = to_vector(reward_vector, "Problem: reward_vector");
                 r = k == RewardSpec::Kind::kMeanState ? RewardSpec::mean_state(v) : RewardSpec::goal_distance(v);
               } else {
                 throw Error(fmt::format(
                     "Problem: reward must be 'entropy', 'mean_state', 'goal_distance', a dict {{term: weight}} or a callable, got '{}'", kind));
               }
             }
             Problem p{to_transition(transition),
                       to_observation(observation),
                       to_prior(prior),
                       std::move(r),
                       filter.value_or(ParticleFilterParams{}),
                       std::move(name)};
             p.validate();
             return p;
           }),
           py::arg("transition"), py::arg("observation"), py::arg("prior"), py::arg("reward") = "entropy",
           py::arg("reward_vector") = py::none(), py::kw_only(), py::arg("filter") = py::none(),
           py::arg("name") = "problem",
           "Problem(transition, observation, prior, reward='entropy', reward_vector=None, *, filter=None, "
           "name='problem'): reward is 'entropy' (rho = -H), 'mean_state' (rho = c . mean, c = reward_vector), "
           "'goal_distance' (rho = -E|x - goal|, goal = reward_vector), a dict {term: weight} of those names (the "
           "weighted sum in the dict's order, e.g. {'goal_distance': 1.0, 'entropy': 0.5} for -E|x - goal| - 0.5 H; "
           "the simplification keeps its state term exact) or a callable reward(step: FilterStep) -> float (called "
           "under the GIL from worker threads).")
      .def_readonly("transition", &Problem::transition, "The transition model.")
      .def_readonly("observation", &Problem::observation, "The observation model.")
      .def_readonly("prior", &Problem::prior, "The prior of the root belief.")
      .def_readwrite("filter", &Problem::filter, "The particle filter's settings.")
      .def_readwrite("name", &Problem::name, "The problem's name.")
      .def_property_readonly(
          "reward", [](const Problem& p) { return p.reward.name(); },
          "'entropy', 'mean_state', 'goal_distance', 'weighted' or 'custom'.")
      .def_property_readonly(
          "reward_terms",
          [](const Problem& p) -> py::object {
            if (p.reward.kind != RewardSpec::Kind::kWeighted) return py::none();
            py::dict d;
            for (const auto& t : p.reward.terms) d[py::str(to_string(t.kind))] = t.weight;
            return d;
          },
          "The weighted reward's {term: weight}, else None.")
      .def_property_readonly(
          "reward_vector",
          [](const Problem& p) -> py::object {
            if (p.reward.vector.size() == 0) return py::none();
            return vec_numpy(p.reward.vector);
          },
          "c of mean_state or the goal of goal_distance, else None.")
      .def_property_readonly(
          "state_dim", [](const Problem& p) { return p.prior.dim(); }, "d.")
      .def_property_readonly(
          "obs_dim", [](const Problem& p) { return p.observation.obs_dim(); }, "k.")
      .def(
          "reward_of", [](const Problem& p, const FilterStep& step) { return p.reward(step, p.transition); },
          py::arg("step"), "rho of one filter step with this problem's reward.")
      .def("validate", &Problem::validate,
           "Raises ValueError if the models' dimensions disagree or the reward is unusable.")
      .def("__repr__", [](const Problem& p) {
        return fmt::format("Problem(name='{}', d={}, reward='{}')", p.name, p.prior.dim(), p.reward.name());
      });

  // ----------------------------------------------------------------------------------- parameters
  py::class_<TreeParams>(m, "TreeParams", "Shape of the extended belief trees (tree.*).")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<TreeParams>(kw, "TreeParams"); }),
           "TreeParams(**fields).")
      .def_readwrite("horizon", &TreeParams::horizon, "L >= 1 (tree.horizon).")
      .def_readwrite("root_observations", &TreeParams::root_observations,
                     "n_z(1) >= 1: histories per tree with the default dwindle (tree.root_observations).")
      .def_readwrite("dwindle", &TreeParams::dwindle, "c > 0 (tree.dwindle).")
      .def_readwrite("beliefs_per_observation", &TreeParams::beliefs_per_observation,
                     "n_b >= 1 (tree.beliefs_per_observation).")
      .def("validate", &TreeParams::validate, "Raises ValueError naming the bad field.");

  py::class_<SimplificationParams>(m, "SimplificationParams", "The simplification (simplification.*).")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<SimplificationParams>(kw, "SimplificationParams"); }),
           "SimplificationParams(**fields).")
      .def_property(
          "operator", [](const SimplificationParams& p) { return operator_name(p.op); },
          [](SimplificationParams& p, const std::string& s) { p.op = parse_operator(s); },
          "'a' (subsample the root once, re-filter with n particles) or 'b' (subsample every tree belief).")
      .def_readwrite("n", &SimplificationParams::n, "The levels n, each in [2, N] (a list; assign a new list).")
      .def_readwrite("repetitions", &SimplificationParams::repetitions, "m >= 2 replicates per history.")
      .def("validate", &SimplificationParams::validate, py::arg("particles"), "Raises ValueError naming the bad key.");

  py::class_<BoundParams>(m, "BoundParams", "Bounds on the return (bounds.*).")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<BoundParams>(kw, "BoundParams"); }),
           "BoundParams(**fields).")
      .def_property(
          "kind", [](const BoundParams& p) { return to_string(p.kind); },
          [](BoundParams& p, const std::string& s) { p.kind = parse_bound_kind(s); },
          "'clt', 'minmax' (mean_state reward) or 'entropy_analytic' (entropy reward).")
      .def_readwrite("alpha", &BoundParams::alpha, "alpha in (0, 1) of the clt bounds.")
      .def_readwrite("z", &BoundParams::z, "z_{alpha/2} override (> 0), or None for Phi^-1(1 - alpha/2).")
      .def("z_value", &BoundParams::z_value, "The z the clt bounds use.")
      .def("effective_alpha", &BoundParams::effective_alpha, "The alpha entering beta (0 for probability-one bounds).")
      .def("validate", &BoundParams::validate, "Raises ValueError naming the bad key.");

  py::class_<CharacterizationParams>(m, "CharacterizationParams", "Settings of a characterization run (Algorithm 1).")
      .def(py::init(
               [](const py::kwargs& kw) { return from_kwargs<CharacterizationParams>(kw, "CharacterizationParams"); }),
           "CharacterizationParams(**fields).")
      .def_readwrite("seed", &CharacterizationParams::seed, "run.seed.")
      .def_readwrite("particles", &CharacterizationParams::particles, "N >= 2 (belief.particles).")
      .def_readwrite("tree", &CharacterizationParams::tree, "TreeParams (tree.*); edit in place.")
      .def_readwrite("simplification", &CharacterizationParams::simplification,
                     "SimplificationParams (simplification.*); edit in place.")
      .def_readwrite("bounds", &CharacterizationParams::bounds, "BoundParams (bounds.*); edit in place.")
      .def_readwrite("delta_step", &CharacterizationParams::delta_step, "Step > 0 of the Delta grid.")
      .def_readwrite("threads", &CharacterizationParams::threads,
                     "Threads (<= 0: OpenMP's default); results do not depend on it.")
      .def("validate", &CharacterizationParams::validate, "Raises ValueError naming the bad key.")
      .def(
          "copy", [](const CharacterizationParams& p) { return p; }, "A copy.")
      .def(
          "__copy__", [](const CharacterizationParams& p) { return p; }, "A copy.")
      .def(
          "__deepcopy__", [](const CharacterizationParams& p, const py::object&) { return p; }, py::arg("memo"),
          "A copy.");

  py::class_<DecisionParams>(m, "DecisionParams", "Settings of a decision among K candidates ([decision] and friends).")
      .def(py::init([](const py::kwargs& kw) { return from_kwargs<DecisionParams>(kw, "DecisionParams"); }),
           "DecisionParams(**fields).")
      .def_readwrite("seed", &DecisionParams::seed, "run.seed.")
      .def_readwrite("particles", &DecisionParams::particles, "N >= 2.")
      .def_readwrite("tree", &DecisionParams::tree, "TreeParams; edit in place.")
      .def_property(
          "operator", [](const DecisionParams& p) { return operator_name(p.op); },
          [](DecisionParams& p, const std::string& s) { p.op = parse_operator(s); }, "'a' or 'b'.")
      .def_readwrite("levels", &DecisionParams::levels, "Strictly increasing levels n, cheapest first.")
      .def_readwrite("repetitions", &DecisionParams::repetitions, "m >= 2.")
      .def_readwrite("bounds", &DecisionParams::bounds, "BoundParams; edit in place.")
      .def_property(
          "projection", [](const DecisionParams& p) { return projection_name(p.projection); },
          [](DecisionParams& p, const std::string& s) { p.projection = parse_projection(s); },
          "'expectation' or 'cvar' (the mean of the worst cvar_level of the returns).")
      .def_readwrite("cvar_level", &DecisionParams::cvar_level, "q of the CVaR, in (0, 1].")
      .def_readwrite("delta", &DecisionParams::delta, "Delta >= 0.")
      .def_readwrite("risk", &DecisionParams::risk, "Accepted probability of losing more than Delta, in (0, 1).")
      .def_readwrite("validate", &DecisionParams::validate,
                     "Also compute the original returns (offline) and check the claim.")
      .def_readwrite("threads", &DecisionParams::threads, "Threads (<= 0: OpenMP's default).")
      .def_property(
          "guarantee", [](const DecisionParams& p) { return to_string(p.guarantee); },
          [](DecisionParams& p, const std::string& s) { p.guarantee = decision_guarantee(s); },
          "The rule and its statement: 'objective' (default), 'paper', 'elimination' or 'exact'.")
      .def_readwrite("cost_aware", &DecisionParams::cost_aware,
                     "paper, elimination: skip a level predicted to cost more than the rest of the N evaluation "
                     "and stop when acceptance is out of reach (False: climb every level).")
      .def_readwrite("objective_histories", &DecisionParams::objective_histories,
                     "objective: histories with N particles in the first round (0: max(30, P / 10)).")
      .def_readwrite("objective_replicates", &DecisionParams::objective_replicates,
                     "objective: replicates per history at the base level (0: min(m, 8)).")
      .def("validate_params", &DecisionParams::validate_params, "Raises ValueError naming the bad key.")
      .def(
          "copy", [](const DecisionParams& p) { return p; }, "A copy.")
      .def(
          "__copy__", [](const DecisionParams& p) { return p; }, "A copy.")
      .def(
          "__deepcopy__", [](const DecisionParams& p, const py::object&) { return p; }, py::arg("memo"), "A copy.");
  // Behind ploss.decision_params (python/ploss/__init__.py), which adds the keyword fields.
  m.def("_decision_params", &decision_params, py::arg("params"),
        "DecisionParams from CharacterizationParams (the library's decision_params).");

}

}  // namespace ploss_py
