#!/usr/bin/python3
"""Planning in the loop: your own simulator, the library's planner and particle filter.

A robot in scenario 1's beacon world (its true state is ours: a simulator written here) starts
in the unit square. At each step ploss.Planner chooses among three candidate policies from the
current belief, with the guarantee of ploss.decide; the robot takes the chosen candidate's first
action, the simulator moves it and returns a beacon observation, ploss.filter_step updates the
belief, and the planner decides again from it. Open-loop candidates are read receding-horizon
(open_loop="shift": at step t their actions t .. t + L - 1).

    PYTHONPATH=build/ci/python /usr/bin/python3 examples/python/plan_in_the_loop.py
    ... --steps 6 --particles 300 --histories 40
"""
import argparse
import sys

import numpy as np

import ploss

GOAL = np.array([6.5, 6.5])


def goal_seeking(belief, depth):
    """Closed loop: one step of length <= 1 from the belief's mean towards the goal."""
    d = GOAL - belief.mean
    norm = float(np.hypot(d[0], d[1]))
    return d / norm if norm > 1.0 else d


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4, help="steps of the loop (default 4)")
    ap.add_argument("--particles", type=int, default=150, help="N, the belief's particles (default 150)")
    ap.add_argument("--histories", type=int, default=30, help="histories per candidate tree (default 30)")
    ap.add_argument("--horizon", type=int, default=4, help="the planning horizon L (default 4)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the planner, the filter and the simulator")
    a = ap.parse_args(argv)
    if a.steps < 1:
        ap.error("--steps must be >= 1")

    s = ploss.beacon_scenario1()
    problem = s.problem
    try:
        p = ploss.decision_params(s.params, particles=a.particles, levels=[25, 50], repetitions=4, delta=2.0,
                                  risk=0.2, seed=a.seed)
        p.tree.root_observations = a.histories
        p.tree.horizon = a.horizon
        right_then_up = np.array([[1.0, 0.0]] * 6 + [[0.0, 1.0]] * 6)
        up_then_right = np.array([[0.0, 1.0]] * 6 + [[1.0, 0.0]] * 6)
        planner = ploss.Planner(problem, [right_then_up, up_then_right, goal_seeking], p,
                                names=["right-then-up", "up-then-right", "goal-seeking"], open_loop="shift")
    except ValueError as e:
        print(f"plan_in_the_loop: {e}", file=sys.stderr)
        return 2

    # The simulator's own randomness: streams of the user's purpose, apart from the library's.
    sim = ploss.Stream(a.seed, ploss.Purpose.USER, [0])
    x = np.array([0.5, 0.5])                                               # the true state
    belief = ploss.ParticleBelief.sample(problem.prior, a.particles, a.seed)  # b_0 from the prior
    print(f"plan in the loop: N = {a.particles}, {a.histories} histories, L = {a.horizon}, {a.steps} steps")
    for t in range(a.steps):
        plan = planner.plan(belief, key=t, step=t)                          # decide
        action = plan.action
        x = problem.transition.sample(x, action, sim)                      # act (the simulator)
        z = problem.observation.sample(x, sim)                             # observe
        belief = ploss.filter_step(belief, action, z, problem, problem, seed=a.seed, ids=[t]).posterior  # update
        print(f"step {t}: '{plan.name}' a = ({action[0]:.2f}, {action[1]:.2f}), certified = {plan.certified}, "
              f"{plan.time_s:.3f} s; true x = ({x[0]:.2f}, {x[1]:.2f}), belief mean = "
              f"({belief.mean[0]:.2f}, {belief.mean[1]:.2f})")
    print(f"last statement: {plan.statement}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
