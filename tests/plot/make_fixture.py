#!/usr/bin/python3
"""Write a small synthetic `ploss run` output directory, for testing scripts/ploss_plot.py.

Usage:
    make_fixture.py DIR [--toy] [--n 175,75,25] [--pairs 200] [--step 0.01] [--no-beliefs]
                    [--seed 7]
    make_fixture.py DIR --decision objective|paper

With --decision, DIR gets a synthetic `ploss decide` decision.json instead (K = 4 candidates):
objective-like stages with an interval [lower, upper] per candidate, or paper-like levels with
objectives only; both with a skipped stage.

The directory follows the run directory of docs/CONFIG.md ("Outputs"): samples.csv,
characterization.csv, summary.json and (unless --no-beliefs) beliefs/nodes.csv and
beliefs/particles.csv. The numbers are synthetic but shaped like the paper's scenario 1:
original returns g ~ normal with Delta* about 4, simplified returns g + noise whose standard
error grows as n shrinks, CLT bounds l, u = g_simpl -/+ sqrt(2) * 2.56 * se, L and Lbar by the
formulas of docs/METHOD.md, and the characterization on a Delta grid (step 0.01 by default).
Beliefs are those of a tiny bootstrap particle filter along one sampled history per policy and
pair, from one shared root belief (2-D beacons, or 1-D toy with --toy). Deterministic for a
given seed; needs numpy only.
"""
import argparse
import json
import os
import sys

import numpy as np

BEACONS = [[2, 0.5], [4, 0.5], [6.5, 1], [6.5, 3.5], [6.5, 6], [0.5, 3.5], [4, 6.5]]
ALPHA, Z = 0.01, 2.56


def losses(g, gp, gs, gsp, l, u, lp, up):
    """L and Lbar (docs/METHOD.md, eq:plossExpr and eq:pblossExpr)."""
    loss = np.where(gs > gsp, np.maximum(gp - g, 0), np.where(gs < gsp, np.maximum(g - gp, 0), 0))
    bound = np.where(gs > gsp, np.maximum(up - l, 0), np.where(gs < gsp, np.maximum(u - lp, 0), 0))
    return loss, bound


def tdf(values, grid):
    """Empirical P(values > delta) for every delta of grid."""
    s = np.sort(values)
    return 1.0 - np.searchsorted(s, grid, side="right") / len(s)


def returns(rng, ns, pairs, N, m, toy, step):
    """Synthetic samples.csv rows and characterization, per n."""
    mu, mu_p, sd, c = (1.0, 1.3, 0.4, 1.5) if toy else (-30.0, -26.0, 1.5, 8.0)
    g = mu + sd * rng.standard_normal(pairs)            # original returns: independent of n
    gp = mu_p + sd * rng.standard_normal(pairs)
    samples, chars, rows = [], [], []
    for n in ns:
        se_true = c / np.sqrt(n)
        # m-replicate sample standard deviation: se_true * sqrt(chi2_{m-1} / (m-1))
        se = se_true * np.sqrt(rng.chisquare(m - 1, pairs) / (m - 1))
        sep = se_true * np.sqrt(rng.chisquare(m - 1, pairs) / (m - 1))
        gs = g + np.sqrt(2) * se_true * rng.standard_normal(pairs)
        gsp = gp + np.sqrt(2) * se_true * rng.standard_normal(pairs)
        k = np.sqrt(2) * Z
        l, u, lp, up = gs - k * se, gs + k * se, gsp - k * sep, gsp + k * sep
        loss, bound = losses(g, gp, gs, gsp, l, u, lp, up)
        cols = [np.full(pairs, n), np.arange(pairs), g, gp, gs, gsp, se, sep, l, u, lp, up,
                loss, bound]
        samples.append(np.column_stack(cols))
        grid = np.round(np.arange(0, bound.max() + 2 * step, step), 10)
        pl, pb = tdf(loss, grid), tdf(bound, grid)
        beta = np.minimum(1.0, pb / (1 - ALPHA) ** 2 + 2 * ALPHA - ALPHA ** 2)
        chars.append(np.column_stack([np.full(len(grid), n), grid, pl, pb, beta]))
        ds = abs(gs.mean() - gsp.mean())
        at = lambda v, d: float(tdf(v, np.array([d]))[0])
        b = lambda d: min(1.0, at(bound, d) / (1 - ALPHA) ** 2 + 2 * ALPHA - ALPHA ** 2)
        t_orig = 5400.0 * (N / 1500.0) ** 2
        pred = N ** 2 / (n ** 2 * m)
        t_simpl = t_orig / pred * (1.0 + 0.15 * rng.random()) + 0.5
        t_bounds = 0.002 * t_simpl
        rows.append({
            "n": int(n), "delta_star": ds,
            "ploss_tdf_half": at(loss, 0.5 * ds), "beta_half": b(0.5 * ds),
            "ploss_tdf_star": at(loss, ds), "beta_star": b(ds),
            "ploss_tdf_zero": at(loss, 0.0), "beta_zero": b(0.0),
            "coverage": float(np.mean((l <= g) & (g <= u))),
            "coverage_prime": float(np.mean((lp <= gp) & (gp <= up))),
            "time_original_s": t_orig, "time_simplified_s": t_simpl, "time_bounds_s": t_bounds,
            "speedup_predicted": pred, "speedup_measured": t_orig / t_simpl})
    return np.vstack(samples), np.vstack(chars), rows


def obs_var(x, toy):
    """Observation variance: 0.1 * min(1, squared distance to the nearest beacon), floored."""
    if toy:
        return np.full(len(x), 0.2)
    d2 = ((x[:, None, :] - np.array(BEACONS)[None, :, :]) ** 2).sum(-1).min(1)
    return np.maximum(0.1 * np.minimum(1.0, d2), 1e-4)


def prior(rng, n_part, toy):
    """Root belief b_k: a two-component mixture (toy) or uniform in the unit square (beacons)."""
    if toy:
        x = np.where(rng.random((n_part, 1)) < 0.7, rng.normal(0, 0.3, (n_part, 1)),
                     rng.normal(1.5, 0.2, (n_part, 1)))
    else:
        x = rng.random((n_part, 2))
    return x, np.full(n_part, 1.0 / n_part)


def history(rng, actions, root, toy):
    """Bootstrap particle filter along one sampled history; yields (a, z, input, posterior)."""
    x, w = root
    n_part, d = x.shape
    truth = x[rng.integers(n_part)].copy()
    yield None, None, (x, w), (x, w)
    for a in actions:
        a = np.asarray(a, float)
        truth = truth + a + rng.normal(0, np.sqrt(0.1), d)
        z = truth + rng.normal(0, np.sqrt(obs_var(truth[None], toy)[0]), d)
        # low-variance resampling of the previous posterior gives the set that is propagated
        pos = (rng.random() + np.arange(n_part)) / n_part
        idx = np.minimum(np.searchsorted(np.cumsum(w), pos), n_part - 1)
        xin, win = x[idx], np.full(n_part, 1.0 / n_part)
        x = xin + a + rng.normal(0, np.sqrt(0.1), (n_part, d))
        v = obs_var(x, toy)
        logw = -0.5 * ((x - z) ** 2).sum(1) / v - 0.5 * d * np.log(v)
        w = np.exp(logw - logw.max())
        w /= w.sum()
        yield a, z, (xin, win), (x, w)


def beliefs(rng, out, pi, pi_p, pairs, n_part, toy):
    """Write beliefs/nodes.csv and beliefs/particles.csv for the first `pairs` pairs."""
    d = 1 if toy else 2
    os.makedirs(os.path.join(out, "beliefs"), exist_ok=True)
    node_rows, part_rows, node = [], [], 0
    root = prior(rng, n_part, toy)       # the same b_k for every history and both policies
    for pair in range(pairs):
        for policy, acts in enumerate((pi, pi_p)):
            parent = -1
            for depth, (a, z, inp, post) in enumerate(history(rng, acts, root, toy)):
                x, w = post
                mean = (w[:, None] * x).sum(0)
                cov = np.atleast_2d(np.cov(x.T, aweights=w)) + 1e-9 * np.eye(d)
                reward = -0.5 * np.log(np.linalg.det(2 * np.pi * np.e * cov)) if not toy \
                    else float(mean[0])
                az = [""] * (2 * d) if a is None else [f"{v:.17g}" for v in (*a, *z)]
                node_rows.append(f"{policy},{pair},{depth},{node},{parent},{reward:.17g},"
                                 + ",".join(az))
                for name, (xs, ws) in (("input", inp), ("posterior", post)):
                    for i in range(n_part):
                        coords = ",".join(f"{v:.17g}" for v in xs[i])
                        part_rows.append(f"{policy},{pair},{depth},{node},{name},{i},"
                                         f"{ws[i]:.17g},{coords}")
                parent, node = node, node + 1
    dims = range(d)
    with open(os.path.join(out, "beliefs", "nodes.csv"), "w") as f:
        f.write("policy,pair,depth,node,parent,reward," + ",".join(
            [f"a{i}" for i in dims] + [f"z{i}" for i in dims]) + "\n")
        f.write("\n".join(node_rows) + "\n")
    with open(os.path.join(out, "beliefs", "particles.csv"), "w") as f:
        f.write("policy,pair,depth,node,set,index,weight," + ",".join(f"x{i}" for i in dims) + "\n")
        f.write("\n".join(part_rows) + "\n")


def decision(out, mode, rng):
    """A decision.json shaped like `ploss decide`'s (apps/ploss/decide.cpp): levels[] per stage."""
    names = ["right-then-up", "up-then-right", "staircase", "goal-seeking"]
    truth = np.array([5.5, 2.3, 3.7, 4.5])
    levels = []
    spans = [1.6, 0.9, 0.5] if mode == "objective" else [None, None, None]
    for s, span in enumerate(spans):
        obj = truth - 0.8 / (s + 1) + 0.1 * rng.standard_normal(4)
        c = int(np.argmax(obj))
        lv = {"stage": f"stage {s}", "n": 25 * 2 ** s, "skipped": False, "chosen": names[c],
              "chosen_index": c, "objective": obj.tolist(), "pbloss_tdf": [0.0] * 4,
              "beta": [0.02 if k != c else 0.0 for k in range(4)], "beta_union": 0.06,
              "accepted": s == 2, "in_play": [k for k in range(4) if obj[k] > obj[c] - 2],
              "time_s": 0.5 * (s + 1), "saved_s": 5.0 - s}
        if span is not None:
            lv["lower"] = (obj - span).tolist()
            lv["upper"] = (obj + span).tolist()
        levels.append(lv)
        if s == 0:
            levels.append({"stage": "stage skipped", "n": 50, "skipped": True, "time_s": 0.0,
                           "saved_s": 5.0})
    d = {"guarantee": mode, "statement": "synthetic", "delta": 2.0, "risk": 0.1,
         "chosen": names[0], "chosen_index": 0, "n": 100, "guaranteed": True, "beta_union": 0.06,
         "candidates": [{"name": nm, "objective": float(v), "beta": 0.0}
                        for nm, v in zip(names, levels[-1]["objective"])],
         "levels": levels}
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "decision.json"), "w") as f:
        json.dump(d, f, indent=2)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--toy", action="store_true", help="1-D toy scenario without beacons")
    ap.add_argument("--n", help="comma-separated simplified sample counts")
    ap.add_argument("--pairs", type=int, default=200)
    ap.add_argument("--step", type=float, default=0.01, help="Delta grid step")
    ap.add_argument("--no-beliefs", action="store_true")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--decision", choices=["objective", "paper"],
                    help="write a synthetic decision.json instead of a run directory")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    if args.decision:
        return decision(args.dir, args.decision, rng)
    toy = args.toy
    N, m = (1000, 30) if toy else (1500, 50)
    default_ns = [100, 40, 10] if toy else [175, 75, 25]
    ns = [int(v) for v in args.n.split(",")] if args.n else default_ns
    if toy:
        pi, pi_p = [[0.5]] * 5, [[0.4]] * 5
    else:
        pi, pi_p = [[1, 0]] * 6 + [[0, 1]] * 6, [[0, 1]] * 6 + [[1, 0]] * 6
    os.makedirs(args.dir, exist_ok=True)
    samples, chars, rows = returns(rng, ns, args.pairs, N, m, toy, args.step)
    fmt = ["%d", "%d"] + ["%.17g"] * 12
    np.savetxt(os.path.join(args.dir, "samples.csv"), samples, delimiter=",", fmt=fmt,
               comments="", header="n,pair,g,g_prime,g_simpl,g_simpl_prime,se,se_prime,"
               "l,u,l_prime,u_prime,loss,loss_bound")
    np.savetxt(os.path.join(args.dir, "characterization.csv"), chars, delimiter=",",
               fmt=["%d", "%.10g", "%.17g", "%.17g", "%.17g"], comments="",
               header="n,delta,ploss_tdf,pbloss_tdf,beta")
    scenario = {"kind": "toy"} if toy else {"kind": "beacons", "variant": "capped",
                                             "beacons": BEACONS, "motion_var": 0.1, "w": 0.1}
    config = {"scenario": scenario, "belief": {"particles": N},
              "tree": {"horizon": len(pi)},
              "simplification": {"operator": "b" if toy else "a", "n": ns, "repetitions": m},
              "bounds": {"kind": "clt", "alpha": ALPHA, "z": Z},
              "characterization": {"delta_step": args.step},
              "policy": {"pi": pi, "pi_prime": pi_p},
              "run": {"seed": args.seed, "threads": 4}}
    summary = {"ploss_version": "0.0.0-fixture", "host": "fixture", "seed": args.seed,
               "threads": 4, "pairs": args.pairs, "alpha": ALPHA,
               "time_total_s": sum(r["time_simplified_s"] + r["time_bounds_s"] for r in rows)
               + rows[0]["time_original_s"], "time_tree_s": 12.5,
               "time_original_s": rows[0]["time_original_s"], "config": config, "rows": rows}
    with open(os.path.join(args.dir, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    if not args.no_beliefs:
        beliefs(rng, args.dir, pi, pi_p, 2, 300, toy)
    return 0


if __name__ == "__main__":
    sys.exit(main())
