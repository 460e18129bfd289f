#!/usr/bin/python3
"""Candidate policies written in Python, and a decision among them with a chosen guarantee.

In scenario 1's beacon world, from the unit square towards (6.5, 6.5): two open-loop routes
given as action arrays, one built by a Python function, and one closed-loop policy written as a
Python callable policy(belief, depth) -> action that heads for the goal from its belief's mean.
ploss.decide picks the best with the cheapest simplification level n whose online bound says
"the chosen plan loses more than Delta against any alternative with probability at most risk",
and (--validate, on by default) checks the claim with all N particles.

    PYTHONPATH=build/ci/python /usr/bin/python3 examples/python/decide_python_policies.py
    ... --particles 600 --histories 200 --delta 2 --risk 0.1
    ... --measure        # also: the cost of Python callbacks (docs/PYTHON.md)
"""
import argparse
import sys
import time

import numpy as np

import ploss

GOAL = np.array([6.5, 6.5])
L = 12


def staircase(steps=L):
    """An open-loop route built in Python: right, up, right, up, ..."""
    return np.array([[1.0, 0.0] if k % 2 == 0 else [0.0, 1.0] for k in range(steps)])


def goal_seeking(belief, depth):
    """Closed loop: one step of length <= 1 from the belief's mean towards the goal."""
    d = GOAL - belief.mean
    norm = float(np.hypot(d[0], d[1]))
    return d / norm if norm > 1.0 else d


def candidates():
    right_then_up = np.array([[1.0, 0.0]] * 6 + [[0.0, 1.0]] * 6)
    up_then_right = np.array([[0.0, 1.0]] * 6 + [[1.0, 0.0]] * 6)
    return ([right_then_up, up_then_right, staircase(), goal_seeking],
            ["right-then-up", "up-then-right", "staircase", "goal-seeking (Python closed loop)"])


def params(particles, histories, repetitions, levels, delta, risk, validate, seed=1):
    s = ploss.beacon_scenario1()
    p = ploss.decision_params(s.params, particles=particles, levels=levels, repetitions=repetitions, delta=delta,
                              risk=risk, validate=validate, seed=seed)
    p.tree.root_observations = histories
    return s.problem, p


def decide_once(args):
    problem, p = params(args.particles, args.histories, args.repetitions, args.levels, args.delta, args.risk,
                        not args.no_validate, args.seed)
    cands, names = candidates()
    t0 = time.perf_counter()
    d = ploss.decide(problem, cands, p, names=names)
    wall = time.perf_counter() - t0
    print(f"decide among {len(names)} candidates: N = {p.particles}, {histories_of(p)} histories, "
          f"m = {p.repetitions}, Delta = {p.delta}, risk = {p.risk}: {wall:.2f} s")
    for lv in d.levels:
        print(f"  level n = {lv.n:4d}: best {d.names[lv.chosen]:<34s} union of beta = {lv.beta_union:.3f} "
              f"{'<= risk: accepted' if lv.accepted else '> risk'}")
    print(f"decision: {d.statement}")
    if d.validated:
        print(f"validation: best with N particles '{d.names[d.original_best]}'; actual P(loss > Delta against "
              f"some alternative) = {d.actual_loss_tdf_union:.3f}; speedup {d.speedup:.1f}x")
    return d


def histories_of(p):
    return p.tree.root_observations


def measure(args):
    """The cost of Python callbacks, two ways.

    1. Per call: policy(belief, depth) called 20000 times from the library's OpenMP threads with
       nothing else to do (ploss._ploss._time_policy_calls), for a trivial callable, one that
       reads belief.mean, and the same route as an open-loop array. This is the overhead itself:
       the GIL taken from a worker thread, a copy of the belief into a ParticleBelief, the call,
       the action converted back.
    2. End to end: decide with the same routes as arrays and as callables (the same decision,
       bit for bit), process CPU time (all threads; less disturbed by other load on the machine
       than wall time), best of --measure-repeats.
    """
    threads = args.threads if args.threads > 0 else ploss.max_threads()
    route = staircase()
    policies = {
        "array": ploss.Policy.open_loop(route),
        "callable": ploss.Policy.closed_loop(lambda belief, depth: route[depth], 2, horizon=L),
        "reads mean": ploss.Policy.closed_loop(lambda belief, depth: route[depth] + 0.0 * belief.mean, 2, horizon=L),
    }
    print("\nCost of one Python callback policy(belief, depth), microseconds per call:")
    print(f"{'N':>6} {'threads':>7} " + " ".join(f"{k:>11}" for k in policies))
    calls = 20000
    for n in args.measure_particles:
        b = ploss.ParticleBelief.sample(ploss.UniformBoxPrior([0, 0], [1, 1]), n, seed=1)
        for t in sorted({1, threads}):
            per = [min(ploss._ploss._time_policy_calls(p, b, calls, t) for _ in range(args.measure_repeats)) / calls * 1e6
                   for p in policies.values()]
            print(f"{n:>6} {t:>7} " + " ".join(f"{x:>11.2f}" for x in per))

    right_then_up = np.array([[1.0, 0.0]] * 6 + [[0.0, 1.0]] * 6)
    up_then_right = np.array([[0.0, 1.0]] * 6 + [[1.0, 0.0]] * 6)
    routes = [right_then_up, up_then_right, staircase()]
    names = ["right-then-up", "up-then-right", "staircase"]
    print(f"\nEnd to end ({threads} threads): decide with the routes as arrays and as callables")
    print(f"{'N':>6} {'calls':>7} {'arrays cpu s':>13} {'callables cpu s':>16} {'us/call':>8} {'share':>7}")
    for n in args.measure_particles:
        problem, p = params(n, args.histories, args.repetitions, [min(25, n)], 1e9, 0.5, False, args.seed)
        count = [0]

        def as_callable(r):
            def policy(belief, depth):
                count[0] += 1
                return r[depth]
            return policy

        cpu = {"a": float("inf"), "c": float("inf")}
        results = {}
        for _ in range(args.measure_repeats):
            for kind in ("a", "c"):
                cands = routes if kind == "a" else [as_callable(r) for r in routes]
                count[0] = 0
                c0 = time.process_time()
                results[kind] = ploss.decide(problem, cands, p, names=names, threads=args.threads)
                cpu[kind] = min(cpu[kind], time.process_time() - c0)
        da, dc = results["a"], results["c"]
        if da.objectives != dc.objectives or [lv.beta for lv in da.levels] != [lv.beta for lv in dc.levels]:
            print("error: the callables gave another decision than the arrays", file=sys.stderr)
            return 1
        extra = cpu["c"] - cpu["a"]
        print(f"{n:>6} {count[0]:>7} {cpu['a']:>13.3f} {cpu['c']:>16.3f} {extra / count[0] * 1e6:>8.1f} "
              f"{max(0.0, extra) / cpu['c']:>7.1%}")
    print("(the same decisions bit for bit; share = the callables' extra CPU time in their run's)")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--particles", type=int, default=300, help="N")
    ap.add_argument("--histories", type=int, default=100, help="histories per candidate")
    ap.add_argument("--repetitions", type=int, default=10, help="m")
    ap.add_argument("--levels", type=int, nargs="+", default=[25, 50, 100], help="simplification ladder")
    ap.add_argument("--delta", type=float, default=2.0)
    ap.add_argument("--risk", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--no-validate", action="store_true", help="skip the offline check with N particles")
    ap.add_argument("--measure", action="store_true", help="also measure the cost of Python callbacks")
    ap.add_argument("--measure-particles", type=int, nargs="+", default=[100, 400, 1500])
    ap.add_argument("--measure-repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0, help="threads of the measurement (0: OpenMP's default)")
    args = ap.parse_args(argv)
    decide_once(args)
    if args.measure:
        return measure(args)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ValueError as e:  # bad input: the library's message
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
