// The Python bindings: scenarios, configs and the results of characterizations and decisions.
#include "bindings.hpp"

namespace ploss_py {

namespace {

// The tree search's keys (planner.* without the prefix) from a dict, and back.
PftParams pft_params_of(const py::dict& d) {
  PftParams p;
  for (const auto& [k, v] : d) {
    const std::string key = py::str(k);
    const std::string where = "planner." + key;
    if (key == "reward_mode") p.reward_mode = parse_name(kPftRewardModeNames, std::string(py::str(v)), where);
    else if (key == "iterations") p.iterations = v.cast<int>();
    else if (key == "time_limit_s") p.time_limit_s = v.cast<double>();
    else if (key == "depth") p.depth = v.cast<int>();
    else if (key == "discount") p.discount = v.cast<double>();
    else if (key == "exploration") p.exploration = v.cast<double>();
    else if (key == "k_action") p.k_action = v.cast<double>();
    else if (key == "alpha_action") p.alpha_action = v.cast<double>();
    else if (key == "k_observation") p.k_observation = v.cast<double>();
    else if (key == "alpha_observation") p.alpha_observation = v.cast<double>();
    else if (key == "particles") p.particles = v.cast<int>();
    else if (key == "subset") p.subset = v.cast<int>();
    else if (key == "bounds") p.bounds = parse_name(kPftBoundsNames, std::string(py::str(v)), where);
    else if (key == "bounds_cutoff") p.bounds_cutoff = v.cast<double>();
    else if (key == "leaf") p.leaf = parse_name(kPftLeafNames, std::string(py::str(v)), where);
    else if (key == "actions") {
      for (const auto& a : v) p.actions.push_back(to_vector(a, where));
    } else if (key == "action_low") p.action_low = to_vector(v, where);
    else if (key == "action_high") p.action_high = to_vector(v, where);
    else
      throw Error(fmt::format("{}: not a key of the tree search; the keys: reward_mode, iterations, time_limit_s, "
                              "depth, discount, exploration, k_action, alpha_action, k_observation, "
                              "alpha_observation, particles, subset, bounds, bounds_cutoff, leaf, actions, action_low, "
                              "action_high",
                              where));
  }
  return p;
}

py::dict pft_dict(const PftParams& p) {
  py::dict d;
  d["reward_mode"] = to_string(p.reward_mode);
  d["iterations"] = p.iterations;
  d["time_limit_s"] = p.time_limit_s;
  d["depth"] = p.depth;
  d["discount"] = p.discount;
  d["exploration"] = p.exploration;
  d["k_action"] = p.k_action;
  d["alpha_action"] = p.alpha_action;
  d["k_observation"] = p.k_observation;
  d["alpha_observation"] = p.alpha_observation;
  d["particles"] = p.particles;
  d["subset"] = p.subset;
  d["bounds"] = to_string(p.bounds);
  d["bounds_cutoff"] = p.bounds_cutoff;
  d["leaf"] = to_string(p.leaf);
  if (!p.actions.empty()) d["actions"] = rows_numpy(p.actions);
  if (p.action_low.size() > 0) {
    d["action_low"] = vec_numpy(p.action_low);
    d["action_high"] = vec_numpy(p.action_high);
  }
  return d;
}

py::list children_list(const std::vector<PftChild>& children) {
  py::list out;
  for (const auto& c : children) {
    py::dict d;
    d["action"] = vec_numpy(c.action);
    d["visits"] = c.visits;
    d["observations"] = c.observations;
    d["value"] = c.value;
    d["lower"] = c.lower;
    d["upper"] = c.upper;
    out.append(d);
  }
  return out;
}

py::dict search_dict(const PftStats& s) {
  py::dict d;
  d["iterations"] = s.iterations;
  d["time_limited"] = s.time_limited;
  d["beliefs"] = s.beliefs;
  d["exact_rewards"] = s.exact_rewards;
  d["subset_rewards"] = s.subset_rewards;
  d["refinements"] = s.refinements;
  d["local_exact"] = s.local_exact;
  d["kernel_terms"] = s.kernel_terms;
  d["beliefs_per_depth"] = s.beliefs_per_depth;
  d["visits_per_depth"] = s.visits_per_depth;
  d["reward_s"] = s.reward_s;
  d["search_s"] = s.time_s;
  return d;
}

}  // namespace

void bind_experiments(py::module_& m) {
  // ----------------------------------------------------------------------------------- scenarios, configs
  py::class_<Scenario>(m, "Scenario",
                       "A paper experiment: problem, the two candidate policies and the paper's settings.")
      .def_readwrite("problem", &Scenario::problem, "The Problem.")
      .def_readwrite("pi", &Scenario::pi, "The first policy.")
      .def_readwrite("pi_prime", &Scenario::pi_prime, "The second policy.")
      .def_readwrite("params", &Scenario::params, "CharacterizationParams; edit in place to run smaller.")
      .def("__repr__", [](const Scenario& s) {
        return fmt::format("Scenario(problem='{}', N={}, n={})", s.problem.name, s.params.particles,
                           list_str(s.params.simplification.n));
      });
  m.def("beacon_scenario1", &beacon_scenario1,
        "Scenario 1: capped beacon noise w = 0.1, N = 1500, n in {175, ..., 25}, m = 50, alpha = 0.01, z = 2.56, "
        "L = 12, 500 histories, simplification (a).");
  m.def("beacon_scenario2", &beacon_scenario2,
        "Scenario 2: quadratic noise, one beacon removed on pi''s route, N = 1000, n in {100, 75, 50, 25}.");
  m.def("toy_scenario", &toy_scenario, "The toy example: 1-D, bimodal prior, Laplace motion, reward = sample mean.");
  m.def(
      "beacon_layout", [](bool scenario2) { return rows_numpy(beacon_layout(scenario2)); },
      py::arg("scenario2") = false, "The beacons of scenario 1 (or 2), shape (B, 2).");

  py::class_<RunConfig>(m, "RunConfig", "A parsed configuration: the runnable experiment and its resolved keys.")
      .def_readonly("source", &RunConfig::source, "The file, or the source name given to parse_config.")
      .def_readonly("kind", &RunConfig::kind, "scenario.kind.")
      .def_readwrite("problem", &RunConfig::problem, "The Problem.")
      .def_readwrite("pi", &RunConfig::pi, "The first policy (policy.pi).")
      .def_readwrite("pi_prime", &RunConfig::pi_prime, "The second policy (policy.pi_prime).")
      .def_readwrite("params", &RunConfig::params, "CharacterizationParams of `ploss run`.")
      .def_readwrite("candidates", &RunConfig::candidates, "The candidates of `ploss decide` (a list of Policy).")
      .def_readwrite("decision", &RunConfig::decision, "DecisionParams of `ploss decide`.")
      .def_property_readonly(
          "planner",
          [](const RunConfig& c) {
            py::dict d;
            d["kind"] = to_string(c.planner.kind);
            d["open_loop"] = to_string(c.planner.open_loop);
            if (c.planner.kind == PlannerKind::kPft) d["search"] = pft_dict(c.planner.pft);
            return d;
          },
          "[planner] of `ploss plan`: {'kind': planner.kind, 'open_loop': planner.open_loop}, and with kind 'pft' "
          "'search': the tree search's keys.")
      .def_property_readonly(
          "episode",
          [](const RunConfig& c) {
            const EpisodeParams& e = c.episode;
            py::dict d;
            d["count"] = e.count;
            d["steps"] = e.steps;
            py::list names;
            for (EpisodePlanner p : e.planners) names.append(to_string(p));
            d["planners"] = names;
            d["goal"] = e.goal ? py::object(values_numpy(std::vector<double>(e.goal->data(), e.goal->data() + e.goal->size())))
                               : py::object(py::none());
            d["goal_radius"] = e.goal_radius;
            d["horizon"] = e.horizon;
            d["open_loop"] = to_string(e.open_loop);
            return d;
          },
          "[episode] of `ploss episode`: {'count', 'steps', 'planners', 'goal' (None or (d,)), 'goal_radius', "
          "'horizon', 'open_loop'}.")
      .def_property_readonly(
          "beacons",
          [](const RunConfig& c) -> py::object {
            if (c.beacons.empty()) return py::none();
            return rows_numpy(c.beacons);
          },
          "Beacon scenarios: the layout, shape (B, 2); else None.")
      .def_readonly("resolved_toml", &RunConfig::resolved_toml, "Every key with its resolved value, as TOML text.")
      .def_readonly("resolved_json", &RunConfig::resolved_json, "The same as JSON text (summary.json's config).")
      .def_readonly("memory_estimate_bytes", &RunConfig::memory_estimate_bytes,
                    "An upper estimate of a run's peak memory.")
      .def_readonly("fingerprint", &RunConfig::fingerprint, "The resolved configuration without run.threads.")
      .def("__repr__", [](const RunConfig& c) {
        return fmt::format("RunConfig(source='{}', kind='{}', N={}, n={})", c.source, c.kind, c.params.particles,
                           list_str(c.params.simplification.n));
      });

  m.def(
      "load_config",
      [](const std::filesystem::path& path, const std::vector<std::string>& overrides) {
        return load_config(path.string(), overrides);
      },
      py::arg("path"), py::arg("overrides") = std::vector<std::string>{},
      "Parses a TOML config file; overrides are 'key=value' strings as for `ploss run --set` (a TOML value after "
      "'='). Raises ValueError naming the file, line, key and value on bad input (unknown keys included).");
  m.def(
      "parse_config",
      [](const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
        return parse_config(text, source, overrides);
      },
      py::arg("text"), py::arg("source") = "<string>", py::arg("overrides") = std::vector<std::string>{},
      "Parses TOML text (see load_config); `source` names it in messages.");
  m.def("config_keys", &config_keys, "Every key a config may hold, dotted.");
  m.def(
      "config_choices",
      [] {
        py::dict d;
        for (const auto& c : config_choices()) d[py::str(c.key)] = c.names;
        return d;
      },
      "The keys whose value is one of a closed set of names, each with its names (the spellings this module "
      "also accepts).");

  // ----------------------------------------------------------------------------------- results
  py::class_<LevelResult>(m, "LevelResult", "The characterization at one simplification level n.")
      .def_readonly("n", &LevelResult::n, "n.")
      .def_property_readonly(
          "pair_count", [](const LevelResult& l) { return l.pairs.size(); }, "Number of pairs.")
      .def_property_readonly(
          "samples", [](const LevelResult& l) { return samples_of({&l}); },
          "This level's rows of samples.csv: a dict of column arrays (n, pair, g, ..., loss, loss_bound).")
      .def_property_readonly(
          "tdf",
          [](const LevelResult& l) {
            py::dict d;
            d["delta"] = values_numpy(l.tdf.delta);
            d["ploss_tdf"] = values_numpy(l.tdf.ploss_tdf);
            d["pbloss_tdf"] = values_numpy(l.tdf.pbloss_tdf);
            d["beta"] = values_numpy(l.tdf.beta);
            return d;
          },
          "The TDFs on the Delta grid: a dict of arrays delta, ploss_tdf (P(L > Delta)), pbloss_tdf (P(Lbar > Delta)), "
          "beta.")
      .def_readonly("delta_star", &LevelResult::delta_star, "Delta* = |mean g_simpl - mean g_simpl'|.")
      .def_readonly("ploss_tdf_half", &LevelResult::ploss_tdf_half, "P(L > 0.5 Delta*).")
      .def_readonly("pbloss_tdf_half", &LevelResult::pbloss_tdf_half, "P(Lbar > 0.5 Delta*).")
      .def_readonly("beta_half", &LevelResult::beta_half, "beta(0.5 Delta*).")
      .def_readonly("ploss_tdf_star", &LevelResult::ploss_tdf_star, "P(L > Delta*).")
      .def_readonly("pbloss_tdf_star", &LevelResult::pbloss_tdf_star, "P(Lbar > Delta*).")
      .def_readonly("beta_star", &LevelResult::beta_star, "beta(Delta*).")
      .def_readonly("ploss_tdf_zero", &LevelResult::ploss_tdf_zero, "P(L > 0).")
      .def_readonly("pbloss_tdf_zero", &LevelResult::pbloss_tdf_zero, "P(Lbar > 0).")
      .def_readonly("beta_zero", &LevelResult::beta_zero, "beta(0).")
      .def_readonly("coverage", &LevelResult::coverage, "P(l <= g <= u) for pi.")
      .def_readonly("coverage_prime", &LevelResult::coverage_prime, "P(l' <= g' <= u') for pi'.")
      .def_readonly("bound_dominates", &LevelResult::bound_dominates, "Fraction of pairs with Lbar >= L (Theorem 1).")
      .def_readonly("time_simplified_s", &LevelResult::time_simplified_s, "Seconds for the simplified returns.")
      .def_readonly("time_bounds_s", &LevelResult::time_bounds_s, "Seconds for the bounds.")
      .def_readonly("speedup_predicted", &LevelResult::speedup_predicted, "N^2 / (n^2 m).")
      .def_readonly("speedup_measured", &LevelResult::speedup_measured, "time_original_s / time_simplified_s.")
      .def_readonly("simplified_counters", &LevelResult::simplified_counters, "Filter events of (a)'s n-particle runs.")
      .def("__repr__", [](const LevelResult& l) {
        return fmt::format("LevelResult(n={}, pairs={}, delta_star={:.4g}, beta_star={:.4g}, ploss_tdf_star={:.4g})",
                           l.n, l.pairs.size(), l.delta_star, l.beta_star, l.ploss_tdf_star);
      });

  py::class_<Characterization>(m, "Characterization", py::dynamic_attr(),
                               "The result of Algorithm 1: per level n the samples, TDFs, beta, Delta*, coverage and "
                               "timings. `samples` and `curves` hold exactly the columns of samples.csv and "
                               "characterization.csv, the same numbers as `ploss run`.")
      .def_readonly("levels", &Characterization::levels, "LevelResult per n, in the order of simplification.n.")
      .def_readonly("pairs", &Characterization::pairs, "Pairs of histories.")
      .def_readonly("alpha", &Characterization::alpha, "The alpha entering beta (0 for probability-one bounds).")
      .def_readonly("z", &Characterization::z, "z_{alpha/2} of the clt bounds (0 otherwise).")
      .def_readonly("kappa", &Characterization::kappa, "kappa of the clt bounds.")
      .def_readonly("time_tree_s", &Characterization::time_tree_s, "Seconds building both trees.")
      .def_readonly("time_original_s", &Characterization::time_original_s, "Seconds for the original rewards.")
      .def_readonly("time_total_s", &Characterization::time_total_s, "Seconds in all.")
      .def_readonly("tree_counters", &Characterization::tree_counters, "Filter events of both trees.")
      .def_readonly("work", &Characterization::work, "WorkStats: this process's share of the distributed work.")
      .def_property_readonly(
          "samples", [](const Characterization& c) { return samples_of(all_levels(c)); },
          "samples.csv as a dict of column arrays: n, pair (int64), g, g_prime, g_simpl, g_simpl_prime, se, "
          "se_prime, l, u, l_prime, u_prime, loss, loss_bound (float64).")
      .def_property_readonly(
          "curves", [](const Characterization& c) { return curves_of(all_levels(c)); },
          "characterization.csv as a dict of column arrays: n (int64), delta, ploss_tdf, pbloss_tdf, beta.")
      .def_property_readonly(
          "rows",
          [](const Characterization& c) {
            py::list out;
            for (const auto& l : c.levels) out.append(row_of(l, c.time_original_s));
            return out;
          },
          "summary.json's rows: one dict per n (delta_star, beta_star, coverage, timings, ...).")
      .def("__repr__", [](const Characterization& c) {
        std::vector<int> ns;
        for (const auto& l : c.levels) ns.push_back(l.n);
        return fmt::format("Characterization(pairs={}, n={})", c.pairs, list_str(ns));
      });

  py::class_<LevelDecision>(m, "LevelDecision",
                            "One stage of a decision: a level of the ladder (paper, elimination), a round of the "
                            "multilevel estimate (objective) or of the refinement (exact). Lists are per candidate.")
      .def_readonly("stage", &LevelDecision::stage, "What this stage computed, in words ('n = 25', ...).")
      .def_readonly("n", &LevelDecision::n, "n.")
      .def_readonly("chosen", &LevelDecision::chosen, "Index of the best candidate at this level.")
      .def_readonly("objective", &LevelDecision::objective, "phi(g_simpl_k) per candidate.")
      .def_readonly("pbloss_tdf", &LevelDecision::pbloss_tdf, "P(Lbar_ck > Delta) per candidate (0 for the chosen).")
      .def_readonly("beta", &LevelDecision::beta, "beta_ck(Delta) per candidate (0 for the chosen).")
      .def_readonly("beta_union", &LevelDecision::beta_union, "sum_k beta_ck.")
      .def_readonly("accepted", &LevelDecision::accepted, "beta_union <= risk.")
      .def_readonly("time_s", &LevelDecision::time_s, "Seconds spent by this stage.")
      .def_readonly("predicted_time_s", &LevelDecision::predicted_time_s,
                    "Its cost predicted before it ran (-1: not predicted).")
      .def_readonly("saved_s", &LevelDecision::saved_s,
                    "The N evaluation's time minus everything spent up to here.")
      .def_readonly("skipped", &LevelDecision::skipped, "Predicted to cost more than it could save: not run.")
      .def_readonly("in_play", &LevelDecision::in_play, "Candidates still contested after this stage.")
      .def_readonly("lower", &LevelDecision::lower,
                    "Per candidate: the lower end of an interval on its objective (empty: none).")
      .def_readonly("upper", &LevelDecision::upper,
                    "Per candidate: the upper end of that interval (empty: none).")
      .def("__repr__", [](const LevelDecision& l) {
        return fmt::format("LevelDecision(n={}, chosen={}, beta_union={:.4g}, accepted={})", l.n, l.chosen,
                           l.beta_union, pyb(l.accepted));
      });

  py::class_<WorkStats>(m, "WorkStats", "The work of one call on this process (one rank).")
      .def_readonly("busy_s", &WorkStats::busy_s, "Wall time spent on this rank's own items.")
      .def_readonly("items", &WorkStats::items, "Items this rank computed.")
      .def_readonly("share", &WorkStats::share, "This rank's share of the last loop's items.")
      .def("__repr__", [](const WorkStats& w) {
        return fmt::format("WorkStats(busy_s={:.4g}, items={}, share={:.4g})", w.busy_s, w.items, w.share);
      });

  py::class_<Decision>(m, "Decision", py::dynamic_attr(), "The result of decide.")
      .def_readonly("names", &Decision::names, "Candidate names.")
      .def_readonly("chosen", &Decision::chosen, "Index of the chosen candidate.")
      .def_property_readonly(
          "chosen_name",
          [](const Decision& d) -> py::object {
            if (d.chosen < 0 || static_cast<std::size_t>(d.chosen) >= d.names.size()) return py::none();
            return py::str(d.names[static_cast<std::size_t>(d.chosen)]);
          },
          "Name of the chosen candidate.")
      .def_readonly("n", &Decision::n, "The accepted level, or N when none was.")
      .def_readonly("guaranteed", &Decision::guaranteed, "A level met the risk.")
      .def_readonly("levels", &Decision::levels, "Every level tried (LevelDecision), in order.")
      .def_readonly("objectives", &Decision::objectives, "Objectives at the decision.")
      .def_readonly("beta", &Decision::beta, "beta against the chosen one at the accepted level.")
      .def_readonly("beta_union", &Decision::beta_union, "sum of beta at the accepted level.")
      .def_readonly("delta", &Decision::delta, "Delta.")
      .def_readonly("risk", &Decision::risk, "risk.")
      .def_readonly("time_tree_s", &Decision::time_tree_s, "Seconds building the trees (once).")
      .def_readonly("tree_reuse_saved_s", &Decision::tree_reuse_saved_s, "(levels tried - 1) x time_tree_s.")
      .def_readonly("time_decision_s", &Decision::time_decision_s, "Seconds for the whole decision.")
      .def_readonly("time_full_estimate_s", &Decision::time_full_estimate_s,
                    "Seconds an evaluation with N particles takes.")
      .def_readonly("time_full_measured", &Decision::time_full_measured, "time_full_estimate_s was measured.")
      .def_readonly("validated", &Decision::validated, "The original returns were computed (params.validate).")
      .def_readonly("original_objectives", &Decision::original_objectives, "Objectives with N particles (validated).")
      .def_readonly("original_best", &Decision::original_best, "Best candidate with N particles (validated).")
      .def_readonly("actual_loss_tdf_union", &Decision::actual_loss_tdf_union,
                    "P(max_k L_ck > Delta) with the original returns (validated).")
      .def_readonly("speedup", &Decision::speedup, "Time with N particles / time of the decision (validated).")
      .def_readonly("statement", &Decision::statement, "The guarantee in one sentence (as decision.json's statement).")
      .def_property_readonly(
          "guarantee", [](const Decision& d) { return to_string(d.guarantee); }, "The rule that decided.")
      .def_readonly("realized_loss", &Decision::realized_loss,
                    "max_k J^N_k - J^N_chosen with the N-particle objectives (validated).")
      .def_readonly("guarantee_held", &Decision::guarantee_held, "The rule's statement held on this run (validated).")
      .def_readonly("work", &Decision::work, "WorkStats: the work of this call.")
      .def_readonly("warnings", &Decision::warnings,
                    "What the statement rests on that these settings strain, one sentence each.")
      .def("__repr__", [](const Decision& d) {
        return fmt::format("Decision(chosen='{}', n={}, guaranteed={}, beta_union={:.4g})",
                           d.chosen >= 0 ? d.names[static_cast<std::size_t>(d.chosen)] : "", d.n, pyb(d.guaranteed),
                           d.beta_union);
      });

  py::class_<Plan>(m, "Plan", "One step's plan of a Planner (experiment/planner.hpp).")
      .def_readonly("chosen", &Plan::chosen, "Index of the chosen candidate.")
      .def_readonly("name", &Plan::name, "The chosen candidate's name.")
      .def_property_readonly(
          "action", [](const Plan& p) { return vec_numpy(p.action); },
          "The chosen candidate's action at depth 0 from the belief, shape (d,).")
      .def_readonly("certified", &Plan::certified, "The rule certified its statement below the N evaluation.")
      .def_readonly("statement", &Plan::statement, "The guarantee (or its absence) in one sentence.")
      .def_property_readonly(
          "objectives", [](const Plan& p) { return values_numpy(p.objectives); }, "Per candidate, at the decision (K,).")
      .def_property_readonly(
          "lower", [](const Plan& p) { return values_numpy(p.lower); },
          "Per candidate, the lower end of the last stage's interval on its objective (objective, exact; else empty).")
      .def_property_readonly(
          "upper", [](const Plan& p) { return values_numpy(p.upper); },
          "Per candidate, the upper end of that interval (empty where the rule has none).")
      .def_readonly("time_s", &Plan::time_s, "Seconds of the plan() call.")
      .def_readonly("work", &Plan::work, "WorkStats: this rank's share of the decision's work.")
      .def_readonly("step_key", &Plan::step_key, "The step key given.")
      .def_readonly("step", &Plan::step, "The step given.")
      .def_readonly("decision_seed", &Plan::decision_seed, "plan_seed(params.seed, step_key): the decision's seed.")
      .def_readonly("decision", &Plan::decision, "The Decision itself: every stage, beta, timings.")
      .def_property_readonly(
          "children", [](const Plan& p) { return children_list(p.children); },
          "A tree search's root actions: dicts of action, visits, observations, value, lower, upper (else empty).")
      .def_property_readonly(
          "search", [](const Plan& p) { return search_dict(p.search); },
          "What a tree search did: iterations, beliefs, exact_rewards, subset_rewards, refinements, kernel_terms, "
          "beliefs_per_depth, visits_per_depth, reward_s, search_s.")
      .def("__repr__", [](const Plan& p) {
        return fmt::format("Plan(chosen='{}', certified={}, step={}, step_key={})", p.name, pyb(p.certified), p.step,
                           p.step_key);
      });

  py::class_<Planner>(m, "_Planner", "The C++ Planner (internal; use ploss.Planner).")
      .def(py::init([](Problem problem, std::vector<Policy> candidates, DecisionParams params,
                       const std::string& open_loop) {
             PlannerParams pp;
             pp.open_loop = parse_name(kOpenLoopModeNames, open_loop, "planner.open_loop");
             return Planner(std::move(problem), std::move(candidates), std::move(params), pp);
           }),
           py::arg("problem"), py::arg("candidates"), py::arg("params"), py::arg("open_loop") = "shift")
      .def(py::init([](Problem problem, const py::dict& search, DecisionParams params) {
             return Planner(std::move(problem), pft_params_of(search), std::move(params));
           }),
           py::arg("problem"), py::arg("search"), py::arg("params"))
      .def(
          "plan",
          [](const Planner& planner, const ParticleBelief& belief, std::uint64_t key, int step, int threads,
             py::object progress) {
            Interruptible intr(std::move(progress));
            Plan p;
            bool cancelled = false;
            {
              py::gil_scoped_release nogil;
              ExecutionContext ctx;
              ctx.threads = threads;
              ctx.cancel = intr.flag();
              ctx.progress = intr.fn();
              try {
                p = planner.plan(belief, key, step, ctx);
              } catch (const Cancelled&) {
                cancelled = true;
              }
            }
            if (cancelled) intr.rethrow();
            return p;
          },
          py::arg("belief"), py::arg("key"), py::arg("step") = 0, py::arg("threads") = 0,
          py::arg("progress") = py::none(), "Planner::plan (threads <= 0: params.threads).");
  m.def(
      "_run_episodes",
      [](const RunConfig& cfg, bool validate, int threads, py::object progress) {
        EpisodeParams ep = cfg.episode;
        ep.validate_full = validate;
        ep.threads = threads;
        Interruptible intr(std::move(progress));
        EpisodeResults res;
        bool cancelled = false;
        {
          py::gil_scoped_release nogil;
          EpisodeHooks hooks;
          hooks.cancel = intr.flag();
          const ProgressFn fn = intr.fn();
          hooks.on_run = [&](const EpisodeRun&, long long done, long long total) { fn("episodes", done, total); };
          try {
            res = run_episodes(cfg.problem, cfg.candidates, cfg.decision, ep, hooks);
          } catch (const Cancelled&) {
            cancelled = true;
          }
        }
        if (cancelled) intr.rethrow();
        // steps.csv's columns, one entry per (planner, episode, step) in the file's order.
        std::vector<double> episode, step, chosen, level, decision_s, reward, error, cov_trace, loss, full_chosen;
        std::vector<double> certified;
        std::vector<Vector> action, state, mean;
        std::vector<double> cov;  // row-major (M, d (d + 1) / 2)
        py::list planner;
        std::vector<double> returns, reached;
        for (const auto& run : res.runs) {
          returns.push_back(run.ret);
          reached.push_back(run.reached_goal ? 1.0 : 0.0);
          for (std::size_t t = 0; t < run.steps.size(); ++t) {
            const EpisodeStep& s = run.steps[t];
            episode.push_back(run.episode);
            planner.append(to_string(run.planner));
            step.push_back(static_cast<double>(t));
            chosen.push_back(s.chosen);
            certified.push_back(s.certified ? 1.0 : 0.0);
            level.push_back(s.level);
            decision_s.push_back(s.decision_s);
            reward.push_back(s.reward);
            error.push_back(s.error);
            cov_trace.push_back(s.cov_trace);
            loss.push_back(s.realized_loss);
            full_chosen.push_back(s.full_chosen);
            action.push_back(s.action);
            state.push_back(s.state);
            mean.push_back(s.mean);
            cov.insert(cov.end(), s.cov.begin(), s.cov.end());
          }
        }
        py::dict steps;
        steps["episode"] = values_numpy(episode).attr("astype")("int64");
        steps["planner"] = planner;
        steps["step"] = values_numpy(step).attr("astype")("int64");
        steps["chosen"] = values_numpy(chosen).attr("astype")("int64");
        steps["certified"] = values_numpy(certified).attr("astype")("bool");
        steps["level"] = values_numpy(level).attr("astype")("int64");
        steps["decision_s"] = values_numpy(decision_s);
        steps["reward"] = values_numpy(reward);
        steps["error"] = values_numpy(error);
        steps["action"] = rows_numpy(action);
        steps["state"] = rows_numpy(state);
        steps["mean"] = rows_numpy(mean);
        steps["cov_trace"] = values_numpy(cov_trace);
        const int d = cfg.problem.prior.dim();
        steps["cov"] = values_numpy(cov).attr("reshape")(-1, d * (d + 1) / 2);
        if (validate) {
          steps["realized_loss"] = values_numpy(loss);
          steps["full_chosen"] = values_numpy(full_chosen).attr("astype")("int64");
        }
        py::list names;
        for (EpisodePlanner p : ep.planners) names.append(to_string(p));
        py::dict out;
        out["planners"] = names;
        out["steps"] = steps;
        out["returns"] = values_numpy(returns).attr("reshape")(static_cast<py::ssize_t>(ep.planners.size()), ep.count);
        out["reached_goal"] =
            values_numpy(reached).attr("astype")("bool").attr("reshape")(static_cast<py::ssize_t>(ep.planners.size()), ep.count);
        return out;
      },
      py::arg("config"), py::arg("validate") = false, py::arg("threads") = 0, py::arg("progress") = py::none(),
      "run_episodes on a RunConfig's problem, candidates, [decision] and [episode] (internal; use ploss.run_episodes).");
  m.def("_student_t_upper_quantile", &student_t_upper_quantile, py::arg("q"), py::arg("nu"),
        "The upper q-quantile of Student's t with nu degrees of freedom (internal: Episodes.paired_diff).");
  m.def("plan_seed", &plan_seed, py::arg("seed"), py::arg("step_key"),
        "The seed of a Planner's decision at step key step_key of a loop seeded seed (a bijection of the key for "
        "one seed: distinct keys never share a stream).");

  m.def("_characterize", &run_characterization, py::arg("problem"), py::arg("pi"), py::arg("pi_prime"),
        py::arg("params"), py::arg("progress") = py::none(),
        "Algorithm 1 (internal; use ploss.characterize or ploss.run): releases the GIL, calls progress(phase, done, "
        "total) from the calling thread, stops on Ctrl-C.");
  m.def("_decide", &run_decision, py::arg("problem"), py::arg("candidates"), py::arg("params"),
        py::arg("progress") = py::none(), "decide (internal; use ploss.decide).");
  m.def(
      "_time_policy_calls",
      [](const Policy& p, const ParticleBelief& b, long long calls, int threads) {
        if (calls < 1) throw Error("_time_policy_calls: calls must be >= 1");
        const int depths = p.horizon() > 0 ? p.horizon() : 1;
        py::gil_scoped_release nogil;
        const auto t0 = std::chrono::steady_clock::now();
        detail::parallel_for(calls, threads, [&](long long k) { (void)p.action(b, static_cast<int>(k % depths)); });
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      },
      py::arg("policy"), py::arg("belief"), py::arg("calls"), py::arg("threads") = 0,
      "Seconds for `calls` calls of policy(belief, depth) from the library's OpenMP threads, as the belief "
      "trees make them (internal: the callback cost in docs/PYTHON.md).");
  m.def(
      "project",
      [](const py::object& returns, const std::string& projection, double cvar_level) {
        const auto r = to_doubles(returns, "project: returns");
        return project(r, parse_projection(projection), cvar_level);
      },
      py::arg("returns"), py::arg("projection") = "expectation", py::arg("cvar_level") = 0.1,
      "phi(returns): the mean ('expectation') or CVaR_q ('cvar': the mean of the ceil(q P) smallest).");
}

}  // namespace ploss_py
