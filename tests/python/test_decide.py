"""decide from Python: candidates as action arrays, Policy objects and Python callables."""
import threading

import numpy as np
import pytest

import ploss

RIGHT_UP = np.array([[1.0, 0.0]] * 6 + [[0.0, 1.0]] * 6)
UP_RIGHT = np.array([[0.0, 1.0]] * 6 + [[1.0, 0.0]] * 6)
STAIRS = np.array([[1.0, 0.0], [0.0, 1.0]] * 6)


@pytest.fixture()
def setting():
    s = ploss.beacon_scenario1()
    p = ploss.decision_params(s.params, particles=80, levels=[10, 40], repetitions=4, delta=2.0, risk=0.3)
    p.tree.root_observations = 20
    return s.problem, p


def levels_of(d):
    return [(lv.n, lv.chosen, lv.objective, lv.beta, lv.accepted) for lv in d.levels]


def test_callable_policies_give_the_same_decision_as_arrays(setting):
    problem, p = setting
    names = ["right-then-up", "up-then-right", "staircase"]
    with_arrays = ploss.decide(problem, [RIGHT_UP, UP_RIGHT, STAIRS], p, names=names)
    seen = []
    lock = threading.Lock()

    def as_callable(route):
        def policy(belief, depth):
            assert isinstance(belief, ploss.ParticleBelief) and belief.size == 80
            with lock:
                seen.append(depth)
            return route[depth]
        return policy

    with_calls = ploss.decide(problem, [as_callable(r) for r in (RIGHT_UP, UP_RIGHT, STAIRS)], p, names=names)
    assert with_calls.names == names == with_arrays.names
    assert levels_of(with_calls) == levels_of(with_arrays)
    assert with_calls.objectives == with_arrays.objectives and with_calls.chosen == with_arrays.chosen
    assert set(seen) == set(range(12)) and len(seen) >= 3 * (1 + 20 * 11)


def test_beliefs_given_to_callables_are_copies(setting):
    problem, p = setting
    kept = []

    def keep(belief, depth):
        if len(kept) < 5:
            kept.append((depth, belief))
        return RIGHT_UP[depth]

    ploss.decide(problem, [UP_RIGHT, keep], p)
    for depth, b in kept:  # still valid after the run: each call got its own copy
        assert b.size == 80 and np.isfinite(b.particles).all() and b.weights.sum() == pytest.approx(1.0)


def test_a_belief_dependent_policy_is_reproducible(setting):
    problem, p = setting
    goal = np.array([6.5, 6.5])

    def goal_seeking(belief, depth):
        d = goal - belief.mean
        n = np.linalg.norm(d)
        return d / n if n > 1 else d

    cands = [RIGHT_UP, ploss.Policy.open_loop(UP_RIGHT, "up-then-right"), goal_seeking]
    d1 = ploss.decide(problem, cands, p)
    assert d1.names == ["candidate0", "up-then-right", "goal_seeking"]
    p1 = p.copy()
    p1.threads = 1
    d2 = ploss.decide(problem, cands, p1)  # another thread count: the same bits
    assert levels_of(d1) == levels_of(d2) and d1.objectives == d2.objectives
    assert d1.chosen_name in d1.names and isinstance(d1.statement, str)
    # a closed-loop Policy object works the same
    wrapped = ploss.Policy.closed_loop(goal_seeking, 2, "goal", horizon=12)
    assert not wrapped.is_open_loop and wrapped.actions is None
    b = ploss.ParticleBelief(np.zeros((5, 2)))
    np.testing.assert_allclose(wrapped(b, 0), goal / np.linalg.norm(goal))
    d3 = ploss.decide(problem, [RIGHT_UP, UP_RIGHT, wrapped], p)
    assert d3.objectives == d1.objectives


def test_decide_from_a_config(repo):
    sets = ["belief.particles=60", "tree.root_observations=10", "simplification.repetitions=3",
            "simplification.n=[30,10]", "decision.levels=[10,30]"]
    d = ploss.decide(repo / "configs" / "beacons_decide.toml", overrides=sets)
    assert len(d.names) == 5 and d.names[-1].startswith("goal-seeking")
    cfg = ploss.load_config(str(repo / "configs" / "beacons_decide.toml"), sets)
    again = ploss.decide(cfg)
    assert again.objectives == d.objectives
    # the config's problem and params with candidates from Python
    mine = ploss.decide(cfg, [RIGHT_UP, lambda b, depth: UP_RIGHT[depth]], names=["a", "b"])
    assert mine.names == ["a", "b"]


def test_decide_with_a_scenario():
    s = ploss.beacon_scenario1()
    p = ploss.decision_params(s.params, particles=60, levels=[10], repetitions=3, validate=True)
    p.tree.root_observations = 8
    d = ploss.decide(s, params=p)
    assert d.names == [s.pi.name, s.pi_prime.name] and d.validated and len(d.original_objectives) == 2


def test_errors_in_python_policies(setting):
    problem, p = setting

    def broken(belief, depth):
        raise KeyError("no route")

    with pytest.raises(KeyError, match="no route"):  # the callback's own exception, unchanged
        ploss.decide(problem, [RIGHT_UP, broken], p)
    with pytest.raises(ValueError, match="dimension 3"):
        ploss.decide(problem, [RIGHT_UP, lambda b, d: [1.0, 0.0, 0.0]], p)
    with pytest.raises(ValueError, match="non-finite"):
        ploss.decide(problem, [RIGHT_UP, lambda b, d: [np.nan, 0.0]], p)
    with pytest.raises(ValueError, match="array of numbers"):
        ploss.decide(problem, [RIGHT_UP, lambda b, d: "left"], p)


def test_bad_decisions_raise_value_error(setting):
    problem, p = setting
    with pytest.raises(ValueError, match="2"):
        ploss.decide(problem, [RIGHT_UP], p)
    with pytest.raises(ValueError, match=r"shape \(L, d\)"):
        ploss.decide(problem, [RIGHT_UP, np.array([1.0, 0.0])], p)
    with pytest.raises(ValueError, match="names"):
        ploss.decide(problem, [RIGHT_UP, UP_RIGHT], p, names=["only one"])
    bad = p.copy()
    bad.risk = 1.5
    with pytest.raises(ValueError, match="risk"):
        ploss.decide(problem, [RIGHT_UP, UP_RIGHT], bad)
    bad = p.copy()
    bad.levels = [40, 10]
    with pytest.raises(ValueError, match="levels"):
        ploss.decide(problem, [RIGHT_UP, UP_RIGHT], bad)
    with pytest.raises(ValueError, match="projection"):
        p.projection = "median"
    with pytest.raises(ValueError, match="give candidates"):
        ploss.decide(problem)


def test_decide_rules_from_python(repo):
    """decision.guarantee from Python: the default objective rule, its statement and validation."""
    sets = ["belief.particles=150", "tree.root_observations=40", "decision.levels=[10, 25]",
            "simplification.n=[25]", "simplification.repetitions=6"]
    cfg = ploss.load_config(str(repo / "configs" / "beacons_decide.toml"), sets)
    p = cfg.decision.copy()
    assert p.guarantee == "objective"
    p.validate = True
    d = ploss.decide(cfg, params=p)
    assert d.guarantee == "objective" and ("N-particle objective" in d.statement or "all N" in d.statement)
    assert d.validated and d.realized_loss >= 0 and isinstance(d.guarantee_held, bool)
    p.guarantee = "paper"
    assert ploss.decide(cfg, params=p).guarantee == "paper"
    # decision.cost_aware: on by default, and a config's key (--set) reaches Python.
    assert cfg.decision.cost_aware is True
    assert ploss.load_config(str(repo / "configs" / "beacons_decide.toml"),
                             sets + ["decision.cost_aware=false"]).decision.cost_aware is False
    with pytest.raises(ValueError):
        p.guarantee = "fastest"
