"""ploss: simplified decision making under uncertainty with online guarantees (PLoss / PbLoss).

Python bindings of the ploss C++ library (Zhitnikov & Indelman, *Probabilistic Loss and its Online
Characterization for Simplified Decision Making Under Uncertainty*): particle beliefs and the
bootstrap particle filter, the particle entropy reward and its analytical bounds, the paper's
scenarios, the online characterization (Algorithm 1) and decisions among candidate policies with
a chosen (Delta, risk) guarantee. numpy arrays in and out; the heavy work runs in C++ (OpenMP)
without the GIL.

Quick start::

    import ploss
    c = ploss.run("configs/beacons_scenario1.toml",
                  overrides=["belief.particles=300", "tree.root_observations=100",
                             "simplification.n=[50,25]", "simplification.repetitions=10"])
    c.samples["loss_bound"]          # samples.csv's columns as numpy arrays
    c.levels[0].tdf["beta"]          # beta(Delta) at the first n

The guide is docs/PYTHON.md; every function and class has a docstring (help(ploss.run)).
"""
from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping, Sequence

from . import _ploss
from ._ploss import (
    MAX_DIM,
    BeaconObservation,
    BoundParams,
    Characterization,
    CharacterizationParams,
    Decision,
    DecisionParams,
    EntropyTerms,
    Error,
    FilterCounters,
    FilterStep,
    GaussianBelief,
    GaussianMixturePrior,
    GaussianPrior,
    LaplaceMotion,
    LevelDecision,
    LightDarkObservation,
    LevelResult,
    LinearGaussianMotion,
    LinearGaussianObservation,
    ObservationModel,
    ParticleBelief,
    ParticleFilterParams,
    Plan,
    Policy,
    Prior,
    Problem,
    Purpose,
    RunConfig,
    Scenario,
    SimplificationParams,
    Stream,
    TransitionModel,
    TreeParams,
    UniformBoxPrior,
    UpdateReport,
    WorkStats,
    __version__,
    beacon_layout,
    beacon_scenario1,
    beacon_scenario2,
    beta_bound,
    config_choices,
    config_keys,
    delta_star,
    entropy_bounds,
    filter_step,
    gaussian_entropy,
    git_revision,
    kalman_step,
    load_config,
    low_variance_resample,
    max_threads,
    parse_config,
    particle_entropy,
    particle_entropy_terms,
    pbloss_value,
    plan_seed,
    ploss_value,
    project,
    tdf_curve,
    toy_prior,
    toy_scenario,
)

try:  # optional: DataFrames when pandas is installed
    import pandas as _pandas
except ImportError:  # pragma: no cover - pandas is not a dependency
    _pandas = None

#: True when pandas is importable (the *_dataframe() methods need it).
HAVE_PANDAS = _pandas is not None

#: The columns of samples.csv, in order (Characterization.samples has exactly these keys).
SAMPLE_COLUMNS = ("n", "pair", "g", "g_prime", "g_simpl", "g_simpl_prime", "se", "se_prime", "l", "u",
                  "l_prime", "u_prime", "loss", "loss_bound")
#: The columns of characterization.csv, in order (Characterization.curves has exactly these keys).
CHARACTERIZATION_COLUMNS = ("n", "delta", "ploss_tdf", "pbloss_tdf", "beta")


# ------------------------------------------------------------------------------------ TOML


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_string(s):
    # JSON string escapes are TOML basic-string escapes; DEL must be escaped too in TOML.
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _toml_key(k):
    if not isinstance(k, str):
        raise ValueError(f"to_toml: keys must be strings, got {k!r}")
    return k if _BARE_KEY.match(k) else _toml_string(k)


def _toml_value(v, where):
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):  # numpy arrays and scalars
        v = v.tolist()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, os.PathLike):
        return _toml_string(os.fspath(v))
    if isinstance(v, Mapping):
        items = [f"{_toml_key(k)} = {_toml_value(x, f'{where}.{k}')}" for k, x in v.items() if x is not None]
        return "{ " + ", ".join(items) + " }" if items else "{}"
    if isinstance(v, Sequence) and not isinstance(v, (bytes, bytearray)):
        return "[" + ", ".join(_toml_value(x, f"{where}[{i}]") for i, x in enumerate(v)) + "]"
    raise ValueError(f"to_toml: {where}: {type(v).__name__} has no TOML form")


def _nest(config, where=""):
    """Dotted keys ("belief.particles") to nested dicts, merged with the tables given."""
    out = {}
    for key, value in config.items():
        if not isinstance(key, str):
            raise ValueError(f"to_toml: keys must be strings, got {key!r}")
        parts = key.split(".")
        node = out
        for i, part in enumerate(parts[:-1]):
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"to_toml: {where}{'.'.join(parts[:i + 1])} is both a value and a table")
        last = parts[-1]
        if isinstance(value, Mapping):
            sub = _nest(value, f"{where}{key}.")
            target = node.setdefault(last, {})
            if not isinstance(target, dict):
                raise ValueError(f"to_toml: {where}{key} is both a value and a table")
            for k, v in sub.items():
                if k in target and (isinstance(target[k], dict) != isinstance(v, dict)):
                    raise ValueError(f"to_toml: {where}{key}.{k} is both a value and a table")
                if isinstance(v, dict) and isinstance(target.get(k), dict):
                    target[k].update(v)
                else:
                    target[k] = v
        else:
            if isinstance(node.get(last), dict):
                raise ValueError(f"to_toml: {where}{key} is both a value and a table")
            node[last] = value
    return out


def to_toml(config):
    """TOML text of a configuration given as a dict.

    Tables are nested dicts ({"belief": {"particles": 300}}) or dotted keys
    ({"belief.particles": 300}), or both; values are bool, int, float, str, lists (numpy arrays
    too) and dicts; None means "leave the key out" (its default applies). The text is what
    parse_config reads, so a config given as a dict is checked like a file: an unknown key is a
    ValueError.
    """
    if not isinstance(config, Mapping):
        raise ValueError(f"to_toml: expected a dict, got {type(config).__name__}")
    tree = _nest(config)
    lines = []

    def emit(table, path):
        scalars = [(k, v) for k, v in table.items() if not isinstance(v, dict) and v is not None]
        tables = [(k, v) for k, v in table.items() if isinstance(v, dict)]
        if path and (scalars or not tables):
            lines.append("[" + ".".join(_toml_key(p) for p in path) + "]")
        for k, v in scalars:
            lines.append(f"{_toml_key(k)} = {_toml_value(v, '.'.join(path + [k]))}")
        if scalars or (path and not tables):
            lines.append("")
        for k, v in tables:
            emit(v, path + [k])

    emit(tree, [])
    return "\n".join(lines).rstrip("\n") + "\n"


def config_from_dict(config, overrides=None, source="<dict>"):
    """A RunConfig from a dict (see to_toml), with optional "key=value" overrides."""
    return parse_config(to_toml(config), source, list(overrides or []))


#: The most threads a call may ask for (the limit of run.threads and `--threads`).
_MAX_THREADS = 4096


def _threads(threads, where):
    """threads of a call: an int in [0, 4096] (0: OpenMP's default, ploss.max_threads())."""
    if isinstance(threads, bool) or not hasattr(threads, "__index__"):  # int, numpy integers
        raise TypeError(f"{where}: threads must be an int, got {type(threads).__name__}")
    t = threads.__index__()
    if not 0 <= t <= _MAX_THREADS:
        raise ValueError(f"{where}: threads = {t}: must be in [0, {_MAX_THREADS}] (0: OpenMP's default, "
                         f"ploss.max_threads() = {max_threads()})")
    return t


def _overrides(overrides, seed, threads):
    if isinstance(overrides, str):
        raise ValueError("overrides: expected a list of 'key=value' strings, got one string")
    out = list(overrides or [])
    if seed is not None:
        out.append(f"run.seed={int(seed)}")
    if threads is not None:
        out.append(f"run.threads={_threads(threads, 'run')}")
    return out


def _config(config, overrides=None, seed=None, threads=None):
    """A RunConfig from a path, a dict or a RunConfig (re-parsed when overrides are given)."""
    extra = _overrides(overrides, seed, threads)
    if isinstance(config, RunConfig):
        return parse_config(config.resolved_toml, config.source, extra) if extra else config
    if isinstance(config, Mapping):
        return config_from_dict(config, extra)
    if isinstance(config, (str, os.PathLike)):
        return load_config(os.fspath(config), extra)
    raise TypeError(f"config: expected a path, a dict or a RunConfig, got {type(config).__name__}")


# ------------------------------------------------------------------------------------ scenarios


_SCENARIOS = {
    "scenario1": beacon_scenario1, "beacons_scenario1": beacon_scenario1, "beacon_scenario1": beacon_scenario1,
    "scenario2": beacon_scenario2, "beacons_scenario2": beacon_scenario2, "beacon_scenario2": beacon_scenario2,
    "toy": toy_scenario,
}


def scenario(name):
    """A built-in scenario by name: "scenario1", "scenario2" or "toy" (at the paper's settings).

    Edit its params before running it smaller, e.g. s.params.particles = 300.
    """
    try:
        return _SCENARIOS[name]()
    except KeyError:
        raise ValueError(f"scenario: unknown name {name!r}; expected one of "
                         f"{', '.join(sorted(set(_SCENARIOS)))}") from None


# ------------------------------------------------------------------------------------ policies


def as_policy(policy, action_dim=None, name=None, horizon=0):
    """A Policy from a Policy, an action array of shape (L, d) or a callable policy(belief, depth).

    For a callable, action_dim is the dimension of its actions (required) and horizon how many
    depths it is defined for (0: any); name defaults to the function's __name__.
    """
    if isinstance(policy, Policy):
        return policy
    if callable(policy):
        if action_dim is None:
            raise ValueError("as_policy: a callable policy needs action_dim")
        if name is None:
            name = getattr(policy, "__name__", None)
            if not name or name == "<lambda>":
                name = "closed-loop"
        return Policy.closed_loop(policy, int(action_dim), name, int(horizon))
    return Policy.open_loop(policy, name if name is not None else "open-loop")


# ------------------------------------------------------------------------------------ runs


def _check_memory(cfg):
    """Refuses a run that would not fit the machine's memory, as `ploss run` does."""
    try:
        limit = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not on Linux
        return
    if limit > 0 and cfg.memory_estimate_bytes > 0.9 * limit:
        raise ValueError(f"{cfg.source}: this run needs about {cfg.memory_estimate_bytes / 2**30:.1f} GiB of memory "
                         f"(estimate: beliefs of N = {cfg.params.particles} particles over a tree level, per-belief "
                         f"results, samples), more than 90% of this machine's {limit / 2**30:.1f} GiB; reduce "
                         "belief.particles or tree.root_observations")


def characterize(problem, pi=None, pi_prime=None, params=None, *, threads=None, progress=None):
    """Algorithm 1 end to end: the samples and the online characterization of two policies.

    Either characterize(problem, pi, pi_prime, params) with a Problem, two policies (Policy,
    action arrays (L, d) or callables policy(belief, depth) -> action) and CharacterizationParams,
    or characterize(scenario_or_config) with a Scenario or a RunConfig (their policies and params
    unless given). threads: the threads of this call (0: OpenMP's default; None: params.threads);
    the results do not depend on it. progress(phase, done, total) is called now and then from the
    calling thread; Ctrl-C stops the run (KeyboardInterrupt). Returns a Characterization, the same
    numbers as `ploss run` gives for the same configuration and seed.
    """
    config = None
    if isinstance(problem, RunConfig):
        _check_memory(problem)
    if isinstance(problem, (Scenario, RunConfig)):
        config = problem if isinstance(problem, RunConfig) else None
        src = problem
        problem = src.problem
        pi = src.pi if pi is None else pi
        pi_prime = src.pi_prime if pi_prime is None else pi_prime
        params = src.params if params is None else params
    if not isinstance(problem, Problem):
        raise TypeError(f"characterize: expected a Problem, Scenario or RunConfig, got {type(problem).__name__}")
    if pi is None or pi_prime is None or params is None:
        raise ValueError("characterize: give pi, pi_prime and params with a Problem")
    horizon = params.tree.horizon
    pi = as_policy(pi, problem.state_dim, "pi", horizon)
    pi_prime = as_policy(pi_prime, problem.state_dim, "pi_prime", horizon)
    if threads is not None:
        params = params.copy()
        params.threads = _threads(threads, "characterize")
    result = _ploss._characterize(problem, pi, pi_prime, params, progress)
    result.config = config
    return result


def run(config, overrides=None, *, seed=None, threads=None, progress=None):
    """`ploss run` from Python: a config file, a dict or a RunConfig / Scenario to a Characterization.

    config: a path to a TOML file, a dict (see to_toml), a RunConfig or a Scenario. overrides:
    "key=value" strings as for `ploss run --set` (a TOML value after "="); seed and threads as
    `--seed` / `--threads` (threads: 0 is OpenMP's default; the results do not depend on it). Bad input raises ValueError with the library's message (the file,
    line, key and value). The samples (result.samples, result.curves) are the same bits as the
    CLI's samples.csv and characterization.csv for the same configuration and seed.
    result.config is the RunConfig that ran (None for a Scenario).
    """
    if isinstance(config, Scenario):
        if overrides:
            raise ValueError("run: overrides apply to configs; edit scenario.params instead")
        params = config.params.copy()
        if seed is not None:
            params.seed = int(seed)
        return characterize(config.problem, config.pi, config.pi_prime, params, threads=threads, progress=progress)
    cfg = _config(config, overrides, seed, threads)
    return characterize(cfg, progress=progress)


def decision_params(params, **fields):
    """DecisionParams from CharacterizationParams (seed, N, tree, operator, m, bounds; levels =
    the sorted n), then the given fields (delta=..., risk=..., ...)."""
    d = _ploss._decision_params(params)
    for k, v in fields.items():
        if k.startswith("_") or not hasattr(d, k):
            raise TypeError(f"decision_params: unknown field {k!r}")
        setattr(d, k, v)
    return d


def _decision_inputs(who, problem, candidates, params, names, overrides):
    """What decide and Planner take, normalized: (problem, policies, params, cfg), with cfg the
    RunConfig the inputs came from (None for a Problem or a Scenario)."""
    cfg = None
    if isinstance(problem, (str, os.PathLike, Mapping)):
        problem = _config(problem, overrides)
    elif overrides:
        if not isinstance(problem, RunConfig):
            raise ValueError(f"{who}: overrides apply to configs only")
        problem = _config(problem, overrides)
    if isinstance(problem, RunConfig):
        cfg = problem
        problem = cfg.problem
        candidates = cfg.candidates if candidates is None else candidates
        params = cfg.decision if params is None else params
    elif isinstance(problem, Scenario):
        s = problem
        problem = s.problem
        candidates = [s.pi, s.pi_prime] if candidates is None else candidates
        params = decision_params(s.params) if params is None else params
    if not isinstance(problem, Problem):
        raise TypeError(f"{who}: expected a Problem, Scenario, RunConfig or config, got {type(problem).__name__}")
    if candidates is None or params is None:
        raise ValueError(f"{who}: give candidates and params with a Problem")
    if isinstance(candidates, (str, bytes)) or not isinstance(candidates, Sequence):
        candidates = list(candidates)
    if names is not None and len(names) != len(candidates):
        raise ValueError(f"{who}: {len(names)} names for {len(candidates)} candidates")
    policies = []
    for k, c in enumerate(candidates):
        name = names[k] if names is not None else None
        if name is None and not isinstance(c, Policy) and not callable(c):
            name = f"candidate{k}"
        p = as_policy(c, problem.state_dim, name, params.tree.horizon)
        if name is not None and p.name != name:  # a Policy renamed
            p = Policy.open_loop(p.actions, name) if p.is_open_loop else Policy.closed_loop(
                p, p.action_dim, name, p.horizon)
        policies.append(p)
    return problem, policies, params, cfg


def decide(problem, candidates=None, params=None, *, names=None, overrides=None, threads=None, progress=None):
    """Decides among K >= 2 candidate policies with a guarantee (`ploss decide`): params.guarantee
    picks the rule and its statement ('objective', the default: the chosen plan's N-particle
    objective is within Delta of the best's with probability >= 1 - risk; 'paper': it loses more
    than Delta against any alternative with probability at most risk; 'elimination'; 'exact').

    problem: a Problem, a Scenario, a RunConfig, or a config path / dict (read as by run, with
    overrides). candidates: a list of Policy objects, action arrays of shape (L, d) and callables
    policy(belief, depth) -> action (default: the config's candidates, or the scenario's pi and
    pi'); names: their names (default: the policies' names, a callable's __name__). params:
    DecisionParams (default: the config's [decision], or decision_params(scenario.params)).
    threads: the threads of this call (0: OpenMP's default; None: params.threads); the decision
    does not depend on it. Callables are called from the library's worker threads under the GIL (docs/PYTHON.md gives
    their cost). Ctrl-C stops the decision (KeyboardInterrupt). Returns a Decision.
    """
    problem, policies, params, _ = _decision_inputs("decide", problem, candidates, params, names, overrides)
    if threads is not None:
        params = params.copy()
        params.threads = _threads(threads, "decide")
    return _ploss._decide(problem, policies, params, progress)


class Planner:
    """Planning in the loop (`ploss plan`; docs/TUTORIAL.md, "In the loop"): at each step of your
    own loop (decide, act, observe, update the belief with ploss.filter_step, decide again), the
    choice among K >= 2 candidate policies from the current belief, with the guarantee of decide.

    Planner(problem, candidates=None, params=None, *, names=None, open_loop=None, overrides=None):
    problem, candidates, names, params and overrides as for decide (a RunConfig gives its
    candidates, [decision] and [planner]). open_loop: how open-loop candidates are read at step t
    for the horizon L = params.tree.horizon: 'shift' (actions t .. t + L - 1; the default, or the
    config's planner.open_loop) or 'restart' (0 .. L - 1); past a sequence's end its last action
    is repeated. Closed-loop candidates act from the current belief as they are. A Planner keeps
    no state between plans: the same (params.seed, key, step, belief) gives the same Plan on any
    thread count.

    Planner(problem, search={...}) (or a config with planner.kind = "pft") is the tree search
    instead (PFT-DPW over beliefs; docs/TUTORIAL.md, "A planner that finds its own plan"): search
    holds the [planner] keys without their prefix (reward_mode, bounds, bounds_cutoff, iterations,
    depth, particles, actions or action_low/action_high, ...); params (optional) gives the seed and the threads; no
    candidates. Its Plan has `children` (the root's actions: action, visits, observations, value,
    lower, upper) and `search` (what the search did).
    """

    def __init__(self, problem, candidates=None, params=None, *, names=None, open_loop=None, overrides=None,
                 search=None):
        """Checks the parameters, the problem and the candidates (ValueError naming the key); see the class."""
        if isinstance(problem, (str, os.PathLike, Mapping)) or (overrides and isinstance(problem, RunConfig)):
            problem = _config(problem, overrides)
            overrides = None
        if search is None and isinstance(problem, RunConfig) and problem.planner["kind"] == "pft":
            search = problem.planner["search"]
        if search is not None:
            cfg = problem if isinstance(problem, RunConfig) else None
            if isinstance(problem, RunConfig):
                params = problem.decision if params is None else params
                problem = problem.problem
            elif isinstance(problem, Scenario):
                params = decision_params(problem.params) if params is None else params
                problem = problem.problem
            if not isinstance(problem, Problem):
                raise TypeError(f"Planner: expected a Problem, Scenario, RunConfig or config, got {type(problem).__name__}")
            if candidates is not None or names is not None or open_loop is not None or overrides:
                raise ValueError("Planner: a tree search (search=...) takes no candidates, names, open_loop or overrides")
            self._params = (DecisionParams() if params is None else params).copy()
            self._open_loop = "shift"
            self._search = dict(search)
            self._planner = _ploss._Planner(problem, self._search, self._params)
            self._candidates = []
            return
        self._search = None
        problem, policies, params, cfg = _decision_inputs("Planner", problem, candidates, params, names, overrides)
        if cfg is not None and open_loop is None:
            open_loop = cfg.planner["open_loop"]
        self._open_loop = "shift" if open_loop is None else open_loop
        self._params = params.copy()
        self._planner = _ploss._Planner(problem, policies, self._params, self._open_loop)
        self._candidates = policies

    @property
    def candidates(self):
        """The candidates, as Policy objects."""
        return list(self._candidates)

    @property
    def params(self):
        """The DecisionParams (a copy)."""
        return self._params.copy()

    @property
    def open_loop(self):
        """'shift' or 'restart'."""
        return self._open_loop

    def plan(self, belief, key, step=0, *, weights=None, threads=None, progress=None):
        """The plan at step `step` (>= 0) from `belief`: a ParticleBelief, or particles of shape
        (N, d) with `weights` (N,) (None: uniform); N must be params.particles (resample first).
        key (an int >= 0) keys the decision's streams (its seed is plan_seed(params.seed, key));
        give every step of a loop its own key. threads: of this call (0: OpenMP's default; None:
        params.threads); the plan does not depend on it. Returns a Plan (action, chosen, name,
        certified, statement, objectives, lower, upper as numpy; time_s, work, decision).
        """
        if not isinstance(belief, ParticleBelief):
            belief = ParticleBelief(belief, weights)
        elif weights is not None:
            raise ValueError("Planner.plan: weights go with particles, not with a ParticleBelief")
        t = self._params.threads if threads is None else _threads(threads, "Planner.plan")
        return self._planner.plan(belief, key, step, t, progress)

    @property
    def search(self):
        """The tree search's keys (a dict), or None for the candidates planner."""
        return None if self._search is None else dict(self._search)

    def __repr__(self):
        if self._search is not None:
            return f"Planner(tree search, reward_mode='{self._search.get('reward_mode', 'full')}')"
        return (f"Planner({len(self._candidates)} candidates, guarantee='{self._params.guarantee}', "
                f"open_loop='{self._open_loop}')")


class Episodes:
    """The episodes of run_episodes (`ploss episode` from Python; docs/TUTORIAL.md, "In the loop").

    planners: the planner names, in episode.planners' order. steps: steps.csv's columns as numpy
    arrays, one entry per (planner, episode, step) in the file's order: 'episode', 'planner' (a
    list of names), 'step', 'chosen', 'certified', 'level', 'decision_s', 'reward', 'error',
    'action' (M, a), 'state' (M, d), 'mean' (M, d), 'cov_trace', 'cov' (M, d (d + 1) / 2, the
    upper triangle row by row) and with validate 'realized_loss', 'full_chosen' (NaN and -1 off
    the rule's rows). returns and reached_goal: (planners, episodes) arrays. config: the RunConfig.
    """

    def __init__(self, raw, config):
        """From _ploss._run_episodes' dict and the RunConfig that ran (use run_episodes)."""
        self._planners = list(raw["planners"])
        self._steps = raw["steps"]
        self._returns = raw["returns"]
        self._reached = raw["reached_goal"]
        self._config = config

    @property
    def planners(self):
        """The planner names, in episode.planners' order."""
        return list(self._planners)

    @property
    def steps(self):
        """steps.csv's columns (a dict of numpy arrays; see the class)."""
        return dict(self._steps)

    @property
    def returns(self):
        """The returns (the sums of the rewards), shape (planners, episodes)."""
        return self._returns.copy()

    @property
    def reached_goal(self):
        """Whether each run reached episode.goal, shape (planners, episodes)."""
        return self._reached.copy()

    @property
    def config(self):
        """The RunConfig that ran."""
        return self._config

    def _row(self, planner):
        if planner not in self._planners:
            raise ValueError(f"Episodes: planner {planner!r} is not one of: {', '.join(self._planners)}")
        return self._returns[self._planners.index(planner)]

    def mean_return(self, planner):
        """(mean, standard error) of the planner's returns (summary.json's mean_return, se_return)."""
        r = self._row(planner)
        se = float(r.std(ddof=1) / math.sqrt(len(r))) if len(r) > 1 else 0.0
        return float(r.mean()), se

    def paired_diff(self, planner, against="full"):
        """The mean of the per-episode differences of the returns (planner - against; the same
        worlds) and its 95 % Student t interval: (mean, lo, hi), summary.json's paired_diff_vs_full."""
        d = self._row(planner) - self._row(against)
        m = float(d.mean())
        if len(d) < 2:
            return m, m, m
        h = _ploss._student_t_upper_quantile(0.025, len(d) - 1) * float(d.std(ddof=1)) / math.sqrt(len(d))
        return m, m - h, m + h

    def __repr__(self):
        return f"Episodes({len(self._planners)} planners, {self._returns.shape[1]} episodes)"


def run_episodes(config, overrides=None, *, seed=None, threads=None, validate=False, progress=None):
    """`ploss episode` from Python: the episodes of every planner of [episode] planners.

    config: a path, a dict or a RunConfig; overrides, seed and threads as for run (the results do
    not depend on threads). validate: as `ploss episode --validate` (the full decision beside the
    rule's at every step: steps['realized_loss']). progress(phase, done, total) after each run;
    Ctrl-C raises KeyboardInterrupt. The numbers are the CLI's steps.csv for the same config and
    seed, bit for bit. Returns an Episodes.
    """
    cfg = _config(config, overrides, seed, threads)
    t = 0 if threads is None else _threads(threads, "run_episodes")
    if threads is None:
        t = cfg.decision.threads
    return Episodes(_ploss._run_episodes(cfg, bool(validate), t, progress), cfg)


# ------------------------------------------------------------------------------------ pandas


def _need_pandas():
    if _pandas is None:
        raise ImportError("pandas is not installed; use the dicts of numpy arrays (Characterization.samples, "
                          ".curves, .rows) or install pandas (Debian: python3-pandas)")
    return _pandas


def _samples_dataframe(self):
    """samples.csv as a pandas DataFrame (needs pandas; Characterization.samples is the same as a dict)."""
    return _need_pandas().DataFrame(self.samples, columns=list(SAMPLE_COLUMNS))


def _curves_dataframe(self):
    """characterization.csv as a pandas DataFrame (needs pandas; Characterization.curves as a dict)."""
    return _need_pandas().DataFrame(self.curves, columns=list(CHARACTERIZATION_COLUMNS))


def _rows_dataframe(self):
    """summary.json's rows as a pandas DataFrame, one row per n (needs pandas)."""
    return _need_pandas().DataFrame(self.rows)


Characterization.samples_dataframe = _samples_dataframe
Characterization.curves_dataframe = _curves_dataframe
Characterization.rows_dataframe = _rows_dataframe


# ------------------------------------------------------------------------------------ reprs


def _field_repr(fields):
    def __repr__(self):
        return f"{type(self).__name__}(" + ", ".join(f"{f}={getattr(self, f)!r}" for f in fields) + ")"
    return __repr__


def _field_eq(fields):
    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return all(getattr(self, f) == getattr(other, f) for f in fields)
    return __eq__


for _cls, _fields in (
        (TreeParams, ("horizon", "root_observations", "dwindle", "beliefs_per_observation")),
        (SimplificationParams, ("operator", "n", "repetitions")),
        (BoundParams, ("kind", "alpha", "z")),
        (ParticleFilterParams, ("resampling", "ess_fraction", "ess_collapse_fraction")),
        (CharacterizationParams, ("seed", "particles", "tree", "simplification", "bounds", "delta_step", "threads")),
        (DecisionParams, ("seed", "particles", "tree", "operator", "levels", "repetitions", "bounds", "projection",
                          "cvar_level", "delta", "risk", "guarantee", "cost_aware", "objective_histories",
                          "objective_replicates", "validate", "threads"))):
    _cls.__repr__ = _field_repr(_fields)
    _cls.__eq__ = _field_eq(_fields)
    _cls.__hash__ = None
del _cls, _fields

__all__ = [name for name in dir() if not name.startswith("_") and name not in (
    "annotations", "json", "math", "os", "re", "Mapping", "Sequence")]
