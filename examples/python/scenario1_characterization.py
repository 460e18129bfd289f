#!/usr/bin/python3
"""The paper's scenario 1 from Python, at a small size, and its characterization figure.

Runs the beacon world's scenario 1 (capped noise, simplification (a), CLT bounds) with fewer
particles and histories than the paper, prints the online characterization per n (the paper's
`tbl:suboptimality`) and plots, over Delta and per n, the actual PLoss TDF P(L > Delta), the PbLoss
TDF P(Lbar > Delta) and the online bound beta(Delta) into a PNG.

    PYTHONPATH=build/ci/python /usr/bin/python3 examples/python/scenario1_characterization.py
    ... out.png --particles 600 --histories 200 --n 150 100 50 25

The figure goes to scenario1_characterization.png in the current directory unless a path is given.

About 2 s at the defaults on 2 cores; the paper's settings (--particles 1500 --histories 500
--repetitions 50 --n 175 150 125 100 75 50 25) take about 5 minutes.
"""
import argparse
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ploss  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?", default="scenario1_characterization.png",
                    help="the PNG to write (default: scenario1_characterization.png)")
    ap.add_argument("--particles", type=int, default=300, help="N (paper: 1500)")
    ap.add_argument("--histories", type=int, default=100, help="pairs of histories (paper: 500)")
    ap.add_argument("--repetitions", type=int, default=10, help="m (paper: 50)")
    ap.add_argument("--n", type=int, nargs="+", default=[100, 50, 25], help="simplification levels")
    ap.add_argument("--horizon", type=int, default=12, help="L (paper: 12)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0, help="0: OpenMP's default")
    ap.add_argument("--dpi", type=int, default=110)
    args = ap.parse_args(argv)

    s = ploss.beacon_scenario1()  # the paper's settings, made smaller here
    s.params.particles = args.particles
    s.params.tree.root_observations = args.histories
    s.params.simplification.repetitions = args.repetitions
    s.params.simplification.n = args.n
    s.params.seed = args.seed
    if args.horizon != 12:  # the scenario's routes have 12 steps: keep the first L of each
        s.params.tree.horizon = args.horizon
        s.pi = ploss.Policy.open_loop(s.pi.actions[:args.horizon], s.pi.name)
        s.pi_prime = ploss.Policy.open_loop(s.pi_prime.actions[:args.horizon], s.pi_prime.name)

    t0 = time.perf_counter()
    c = ploss.characterize(s, threads=args.threads)  # the threads of this call; no global setting
    wall = time.perf_counter() - t0

    print(f"scenario 1: N = {args.particles}, {c.pairs} pairs, L = {s.params.tree.horizon}, "
          f"m = {args.repetitions}, seed {args.seed}: {wall:.2f} s")
    print(f"{'n':>5} {'P(L>0.5D*)':>11} {'beta(0.5D*)':>12} {'D*':>7} {'P(L>D*)':>8} {'beta(D*)':>9} "
          f"{'coverage':>9}")
    for lv in c.levels:
        print(f"{lv.n:>5} {lv.ploss_tdf_half:>11.2f} {lv.beta_half:>12.2f} {lv.delta_star:>7.2f} "
              f"{lv.ploss_tdf_star:>8.2f} {lv.beta_star:>9.2f} {lv.coverage:>9.3f}")

    # The figure: TDF of L, TDF of Lbar and beta over Delta, one curve per n.
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), sharey=True)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(c.levels)))
    right = 0.0
    for lv, colour in zip(c.levels, colours):
        t = lv.tdf
        label = f"n = {lv.n}"
        axes[0].step(t["delta"], t["ploss_tdf"], where="post", color=colour, label=label)
        axes[1].step(t["delta"], t["pbloss_tdf"], where="post", color=colour, label=label)
        axes[2].step(t["delta"], t["beta"], where="post", color=colour, label=label)
        for ax in axes:
            ax.axvline(lv.delta_star, color=colour, ls="--", lw=0.8)
        positive = t["delta"][t["pbloss_tdf"] > 0]
        right = max(right, 1.6 * lv.delta_star, float(positive[-1]) * 1.05 if len(positive) else 0.0)
    titles = (r"actual PLoss TDF $P(\mathcal{L} > \Delta)$ (offline)",
              r"PbLoss TDF $P(\bar{\mathcal{L}} > \Delta)$ (online)",
              r"online bound $\beta(\Delta) \geq P(\mathcal{L} > \Delta)$")
    for ax, title in zip(axes, titles):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(r"$\Delta$  (dashed: $\breve{\Delta}^*$ per n)")
        ax.set_xlim(0, right if right > 0 else 1)
        ax.set_ylim(-0.02, 1.04)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("probability")
    axes[2].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"Scenario 1 from Python: N = {args.particles}, {c.pairs} pairs, m = {args.repetitions}, "
                 f"simplification (a), CLT bounds (z = {c.z:.2f})")
    fig.tight_layout()
    fig.savefig(args.out, dpi=args.dpi)
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ValueError as e:  # bad input: the library's message
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
