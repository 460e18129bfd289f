#!/usr/bin/python3
"""Figures from a finished `ploss run` output directory (the script behind `ploss plot DIR`).

Usage:
    ploss_plot.py DIR [--out FIGDIR] [--dpi N]

Reads DIR/samples.csv, DIR/characterization.csv, DIR/summary.json and, when DIR/beliefs/ exists,
beliefs/nodes.csv and beliefs/particles.csv (docs/CONFIG.md, "Outputs"), and writes PNG files into
FIGDIR (default DIR/figures):

    loss_histograms.png     per n: histograms of the PLoss samples L and the PbLoss samples Lbar
    characterization.png    per n: P(L > Delta), P(Lbar > Delta) and beta(Delta) over Delta,
                            with Delta* and 0.5 Delta* marked (the paper's empirical
                            characterization)
    action_consistency.png  per n: g - g' against g_simpl - g_simpl', inconsistent quadrants
                            (II and IV) shaded, the fraction of consistent pairs in the title
    run_times.png           run times per n (log scale) and measured against predicted
                            speedup N^2 / (n^2 m)
    realisation.png         only with beliefs/: one realisation of the future for the first
                            dumped pair, both policies (the paper's Fig. "SimScen"); for 1-D
                            states, depth on x and state on y

For a `ploss decide` directory (DIR/decision.json, no samples.csv):

    decision_beta.png       per stage: beta of its best plan against each alternative, the
                            union, the risk
    decision_intervals.png  per stage: every candidate's objective and interval [lower, upper]
                            (where the stage has one), the stage's best ringed, the choice starred

Prints the written files, one per line. Exit status: 0 success; 2 bad input (missing directory
or file, malformed file, missing column or key: the message names the file), or numpy/matplotlib
not installed (Debian packages python3-numpy, python3-matplotlib); 1 any other failure.
Only Debian's /usr/bin/python3 sees those packages.
"""
import argparse
import csv
import json
import math
import os
import sys
import textwrap
import warnings

SAMPLE_COLS = ["n", "pair", "g", "g_prime", "g_simpl", "g_simpl_prime", "se", "se_prime", "l", "u",
               "l_prime", "u_prime", "loss", "loss_bound"]
CHAR_COLS = ["n", "delta", "ploss_tdf", "pbloss_tdf", "beta"]
ROW_KEYS = ["n", "delta_star", "ploss_tdf_half", "beta_half", "ploss_tdf_star", "beta_star",
            "ploss_tdf_zero", "beta_zero", "coverage", "coverage_prime", "time_original_s",
            "time_simplified_s", "time_bounds_s", "speedup_predicted", "speedup_measured"]
NODE_COLS = ["policy", "pair", "depth", "node", "parent", "reward"]
PARTICLE_COLS = ["policy", "pair", "depth", "node", "set", "index", "weight", "x0"]
POLICY_COLOURS = ("tab:blue", "tab:orange")
POLICY_NAMES = (r"$\pi$", r"$\pi'$")
TOP_PARTICLES = 100

np = plt = None  # set by load_libraries()


class InputError(Exception):
    """Bad input: reported with exit status 2."""


def load_libraries():
    """Import numpy and matplotlib (Agg backend), or explain which Debian package is missing."""
    global np, plt
    try:
        import numpy
    except ImportError:
        raise InputError("numpy is not installed for this interpreter: "
                         "apt-get install python3-numpy (and run with /usr/bin/python3)")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot
    except ImportError:
        raise InputError("matplotlib is not installed for this interpreter: "
                         "apt-get install python3-matplotlib (and run with /usr/bin/python3)")
    np, plt = numpy, pyplot


def read_table(path, required, text_cols=None, blank_cols=()):
    """Read a CSV file with a header into {column: array}.

    required: columns that must be present. text_cols: {column: {text: code}} for columns holding
    words (stored as float codes). blank_cols: numeric columns that may hold empty cells (NaN);
    a one-letter entry such as "a" stands for the numbered columns a0, a1, ...
    """
    text_cols = text_cols or {}
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    with open(path, newline="") as f:
        header = next(csv.reader(f), None)
    if not header:
        raise InputError(f"{path}: empty file (expected a header line)")
    header = [h.strip() for h in header]
    for col in required:
        if col not in header:
            raise InputError(f"{path}: missing column '{col}' in the header")
    conv = {}
    for i, name in enumerate(header):
        if name in text_cols:
            conv[i] = lambda s, m=text_cols[name]: m.get(s.strip(), -1.0)
        elif name in blank_cols or (name[:1] in blank_cols and name[1:].isdigit()):
            conv[i] = lambda s: float(s) if s.strip() else math.nan
    try:
        with warnings.catch_warnings():   # a header-only file is reported below, not warned
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, converters=conv or None,
                              encoding="utf-8")
    except ValueError as e:
        raise InputError(f"{path}: malformed data: {e}") from None
    if data.size == 0:
        raise InputError(f"{path}: no data rows")
    if data.shape[1] != len(header):
        raise InputError(f"{path}: {data.shape[1]} fields per row but {len(header)} columns")
    return {name: data[:, i] for i, name in enumerate(header)}


def load_run(run_dir):
    """Read and check the run directory; returns a dict of tables and the summary."""
    if not os.path.isdir(run_dir):
        raise InputError(f"{run_dir}: no such directory")
    run = {"samples": read_table(os.path.join(run_dir, "samples.csv"), SAMPLE_COLS),
           "char": read_table(os.path.join(run_dir, "characterization.csv"), CHAR_COLS)}
    path = os.path.join(run_dir, "summary.json")
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    try:
        with open(path) as f:
            summary = json.load(f)
    except ValueError as e:
        raise InputError(f"{path}: not valid JSON: {e}") from None
    if not isinstance(summary, dict) or not isinstance(summary.get("rows"), list):
        raise InputError(f"{path}: missing key 'rows' (a list, one object per n)")
    for i, row in enumerate(summary["rows"]):
        for key in ROW_KEYS:
            if not isinstance(row, dict) or key not in row:
                raise InputError(f"{path}: rows[{i}]: missing key '{key}'")
    run["summary"] = summary
    run["rows"] = {int(r["n"]): r for r in summary["rows"]}
    run["ns"] = sorted({int(v) for v in run["samples"]["n"]}, reverse=True)  # paper's order
    bdir = os.path.join(run_dir, "beliefs")
    if os.path.isdir(bdir):
        run["nodes"] = read_table(os.path.join(bdir, "nodes.csv"), NODE_COLS,
                                  blank_cols=("a", "z", "parent", "reward"))
        run["particles"] = read_table(os.path.join(bdir, "particles.csv"), PARTICLE_COLS,
                                      text_cols={"set": {"input": 0.0, "posterior": 1.0}})
    return run


def config_value(summary, dotted, default=None):
    """summary['config'][a][b]... for dotted = 'a.b...', or default."""
    node = summary.get("config", {})
    for key in dotted.split("."):
        if not isinstance(node, dict) or key not in node:
            return default
        node = node[key]
    return node


def describe(summary):
    """Short run description for figure titles."""
    parts = [f"N = {config_value(summary, 'belief.particles', '?')}",
             f"m = {config_value(summary, 'simplification.repetitions', '?')}",
             f"{summary.get('pairs', '?')} pairs", f"alpha = {summary.get('alpha', '?')}"]
    kind = config_value(summary, "scenario.kind")
    op = config_value(summary, "simplification.operator")
    return (f"{kind}, " if kind else "") + (f"simplification ({op}), " if op else "") + \
        ", ".join(parts)


def panel_grid(count, width=4.4, height=3.5, **kw):
    """A figure with one subplot per n (up to 4 per row); returns (fig, list of axes)."""
    ncols = min(count, 4)
    nrows = math.ceil(count / ncols)
    size = (max(width * ncols + 0.4, 8.0), height * nrows + 0.9)   # >= 8 in: room for titles
    fig, axes = plt.subplots(nrows, ncols, figsize=size,
                             squeeze=False, constrained_layout=True, **kw)
    flat = list(axes.ravel())
    for ax in flat[count:]:
        ax.set_visible(False)
    return fig, flat[:count]


def by_n(table, n):
    """Rows of table whose n column equals n."""
    mask = table["n"] == n
    return {k: v[mask] for k, v in table.items()}


def plot_histograms(run):
    """Figure 1: per n, histograms of L and Lbar on common bins (log counts)."""
    s = run["samples"]
    top = max(float(np.nanmax(s["loss"])), float(np.nanmax(s["loss_bound"])), 1e-9)
    bins = np.linspace(0.0, top * 1.0001, 41)
    fig, axes = panel_grid(len(run["ns"]), sharex=True)
    for ax, n in zip(axes, run["ns"]):
        t = by_n(s, n)
        for key, colour, label in (
                ("loss_bound", "tab:red", r"$\bar{\mathcal{L}}$ (PbLoss, online)"),
                ("loss", "tab:blue", r"$\mathcal{L}$ (PLoss, offline)")):
            ax.hist(t[key], bins, histtype="stepfilled", color=colour, alpha=0.3)
            ax.hist(t[key], bins, histtype="step", color=colour, lw=1.6, label=label)
        ax.set_yscale("log")
        ax.set_title(f"n = {n}")
        ax.set_xlabel(r"loss $\Delta$")
        ax.set_ylabel("pairs (log scale)")
        ax.text(0.97, 0.72, r"$P(\mathcal{L}>0)$ = %.3f" % np.mean(t["loss"] > 0) + "\n" +
                r"$P(\bar{\mathcal{L}}>0)$ = %.3f" % np.mean(t["loss_bound"] > 0),
                transform=ax.transAxes, ha="right", va="top", fontsize=8)
        ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("Histograms of PLoss and PbLoss samples\n" + describe(run["summary"]))
    return fig


def step_points(x, *ys):
    """Indices that keep every change of the step functions ys (exact, far fewer points)."""
    keep = np.zeros(len(x), bool)
    keep[[0, -1]] = True
    for y in ys:
        change = np.flatnonzero(np.diff(y) != 0)
        keep[change] = keep[change + 1] = True
    return np.flatnonzero(keep)


def plot_characterization(run):
    """Figure 2: per n, P(L > Delta), P(Lbar > Delta) and beta(Delta); Delta*, 0.5 Delta*."""
    fig, axes = panel_grid(len(run["ns"]))
    for i, (ax, n) in enumerate(zip(axes, run["ns"])):
        c = by_n(run["char"], n)
        order = np.argsort(c["delta"], kind="stable")
        d, pl, pb, beta = (c[k][order] for k in ("delta", "ploss_tdf", "pbloss_tdf", "beta"))
        row = run["rows"].get(n)
        ax.set_title(f"n = {n}")
        if len(d) == 0:
            ax.text(0.5, 0.5, "no characterization rows", ha="center", transform=ax.transAxes)
            continue
        k = step_points(d, pl, pb, beta)
        ax.plot(d[k], beta[k], color="tab:green", lw=2, label=r"$\beta(\Delta)$ (online bound)")
        ax.plot(d[k], pb[k], color="tab:red", lw=1.5, label=r"$P(\bar{\mathcal{L}} > \Delta)$")
        ax.plot(d[k], pl[k], color="tab:blue", lw=1.5, label=r"$P(\mathcal{L} > \Delta)$ (actual)")
        right = float(d[-1])
        if row is not None:
            ds = float(row["delta_star"])
            ax.axvline(ds, color="k", ls="--", lw=1, label=r"$\breve{\Delta}^*$")
            ax.axvline(0.5 * ds, color="k", ls=":", lw=1, label=r"$0.5\,\breve{\Delta}^*$")
            positive = d[pb > 0]
            right = min(right, max(1.6 * ds, float(positive[-1]) * 1.05 if len(positive) else 0))
            ax.set_title(f"n = {n}: " + r"$\breve{\Delta}^*$" + f" = {ds:.2f}, "
                         + r"$\beta(\breve{\Delta}^*)$" + f" = {row['beta_star']:.2f}, "
                         + r"$P(\mathcal{L}>\breve{\Delta}^*)$" + f" = {row['ploss_tdf_star']:.2f}",
                         fontsize=9)
        ax.set_xlim(0, right if right > 0 else 1)
        ax.set_ylim(-0.02, 1.04)
        ax.set_xlabel(r"$\Delta$")
        ax.set_ylabel("probability")
        ax.grid(alpha=0.3)
        if i == 0:
            ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("Empirical characterization: PLoss TDF, PbLoss TDF and beta\n"
                 + describe(run["summary"]))
    return fig


def plot_consistency(run):
    """Figure 3: per n, (g - g', g_simpl - g_simpl') with the inconsistent quadrants shaded."""
    s = run["samples"]
    x_all = s["g"] - s["g_prime"]
    y_all = s["g_simpl"] - s["g_simpl_prime"]

    def limits(v):
        lo, hi = min(float(np.nanmin(v)), 0.0), max(float(np.nanmax(v)), 0.0)
        pad = 0.08 * (hi - lo or 1.0)
        return lo - pad, hi + pad

    (x0, x1), (y0, y1) = limits(x_all), limits(y_all)
    fig, axes = panel_grid(len(run["ns"]), height=3.9, sharex=True, sharey=True)
    for ax, n in zip(axes, run["ns"]):
        t = by_n(s, n)
        x, y = t["g"] - t["g_prime"], t["g_simpl"] - t["g_simpl_prime"]
        ok = np.sign(x) == np.sign(y)
        ax.fill_between([x0, 0], 0, y1, color="tab:red", alpha=0.08, lw=0)
        ax.fill_between([0, x1], y0, 0, color="tab:red", alpha=0.08, lw=0)
        ax.axhline(0, color="k", lw=0.8)
        ax.axvline(0, color="k", lw=0.8)
        ax.scatter(x[ok], y[ok], s=9, color="tab:blue", alpha=0.6, label="consistent")
        ax.scatter(x[~ok], y[~ok], s=14, color="tab:red", marker="x", label="inconsistent")
        for qx, qy, name in ((0.98, 0.98, "I"), (0.02, 0.98, "II"), (0.02, 0.02, "III"),
                             (0.98, 0.02, "IV")):
            label = name + (" (consistent)" if name in ("I", "III") else " (inconsistent)")
            ax.text(qx, qy, label, transform=ax.transAxes, fontsize=8, color="0.3",
                    ha="right" if qx > 0.5 else "left", va="top" if qy > 0.5 else "bottom")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_title(f"n = {n}: {ok.mean():.1%} consistent ({int((~ok).sum())} of {len(ok)} not)",
                     fontsize=10)
        ax.set_xlabel(r"$g - g'$ (original)")
        ax.set_ylabel(r"$\breve{g} - \breve{g}'$ (simplified)")
    axes[0].legend(fontsize=8, loc="center left")
    frac = np.mean(np.sign(x_all) == np.sign(y_all))
    fig.suptitle(f"Action consistency of the return samples: {frac:.1%} of all pairs consistent\n"
                 + describe(run["summary"]))
    return fig


def plot_run_times(run):
    """Figure 4: run times per n, and measured against predicted speedup."""
    ns = sorted(run["rows"])
    rows = [run["rows"][n] for n in ns]
    get = lambda key: np.array([float(r[key]) for r in rows])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    t_orig = get("time_original_s")
    big_n = config_value(run["summary"], "belief.particles", "?")
    ax.axhline(float(np.nanmax(t_orig)), color="k", lw=1.5,
               label=f"original returns, N = {big_n} ({np.nanmax(t_orig):.3g} s)")
    series = (("time_simplified_s", "tab:blue", "simplified returns (m replicates)"),
              ("time_bounds_s", "tab:green", "bounds"))
    for key, colour, label in series:
        v = get(key)
        ok = v > 0
        ax.plot(np.array(ns)[ok], v[ok], "o-", color=colour, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("n (simplified sample count)")
    ax.set_ylabel("time [s] (log scale)")
    ax.set_title("Run times per n")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    bx.plot(ns, get("speedup_predicted"), "s--", color="tab:gray",
            label=r"predicted $N^2 / (n^2 m)$")
    bx.plot(ns, get("speedup_measured"), "o-", color="tab:red", label="measured")
    bx.axhline(1.0, color="k", lw=0.8, ls=":")
    bx.set_yscale("log")
    bx.set_xlabel("n (simplified sample count)")
    bx.set_ylabel("speedup (log scale)")
    bx.set_title("Speedup of the simplified path")
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3, which="both")
    for a in (ax, bx):
        a.set_xticks(ns)
        a.tick_params(axis="x", labelrotation=45 if len(ns) > 6 else 0)
    fig.suptitle("Run times\n" + describe(run["summary"]))
    return fig


def numbered(table, prefix):
    """Columns prefix0, prefix1, ... of table, in order."""
    cols = [k for k in table if k.startswith(prefix) and k[len(prefix):].isdigit()]
    return sorted(cols, key=lambda k: int(k[len(prefix):]))


def history(run, policy, pair):
    """Nodes (root first) of one history, with posterior mean, top particles and observation."""
    nd, pa = run["nodes"], run["particles"]
    mask = (nd["policy"] == policy) & (nd["pair"] == pair)
    if not mask.any():
        return []
    rows = {int(v): i for i, v in zip(np.flatnonzero(mask), nd["node"][mask])}
    leaf = max(rows, key=lambda k: (nd["depth"][rows[k]], -k))
    path, node = [], leaf
    while node in rows and len(path) <= len(rows):
        path.append(rows[node])
        parent = nd["parent"][rows[node]]
        node = int(parent) if np.isfinite(parent) else None
    if nd["depth"][path[-1]] != nd["depth"][mask].min():   # parent links unusable: one per depth
        depth = nd["depth"][mask]
        path = [np.flatnonzero(mask)[np.flatnonzero(depth == d)[0]] for d in np.unique(depth)]
    else:
        path.reverse()
    xcols, zcols = numbered(pa, "x"), numbered(nd, "z")
    sel = (pa["policy"] == policy) & (pa["pair"] == pair)
    out = []
    for r in path:
        m = sel & (pa["node"] == nd["node"][r])
        post = m & (pa["set"] == 1.0)
        m = post if post.any() else m
        xs = np.column_stack([pa[k][m] for k in xcols])
        w = pa["weight"][m]
        if len(w) == 0:
            continue
        mean = (w[:, None] * xs).sum(0) / w.sum() if w.sum() > 0 else xs.mean(0)
        top = np.argsort(-w, kind="stable")[:TOP_PARTICLES]
        z = np.array([nd[k][r] for k in zcols]) if zcols else np.array([])
        out.append({"depth": float(nd["depth"][r]), "mean": mean, "top": xs[top], "z": z})
    return out


def plot_realisation(run):
    """Figure 5: one realisation of the future for the first dumped pair, both policies."""
    pairs = np.unique(run["nodes"]["pair"])
    pair = 0 if 0 in pairs else int(pairs.min())
    hist = [history(run, p, pair) for p in (0, 1)]
    dim = max((len(h[0]["mean"]) for h in hist if h), default=0)
    if dim == 0:
        raise InputError("beliefs/particles.csv: no particles for the histories of pair %d" % pair)
    plot = realisation_1d if dim == 1 else realisation_2d
    return plot(hist, pair, dim, run["summary"])


def realisation_1d(hist, pair, dim, summary):
    """1-D states: depth on x, state on y."""
    fig, ax = plt.subplots(figsize=(9, 5), constrained_layout=True)
    for p, h in enumerate(hist):
        if not h:
            continue
        c, off = POLICY_COLOURS[p], (p - 0.5) * 0.2
        dep = np.array([b["depth"] for b in h])
        for b in h:
            ax.scatter(np.full(len(b["top"]), b["depth"] + off), b["top"][:, 0], s=4,
                       color=c, alpha=0.25, lw=0)
        ax.scatter([], [], s=20, color=c, alpha=0.5, lw=0,   # legend proxy: visible marker
                   label=POLICY_NAMES[p] + f": {TOP_PARTICLES} most probable particles")
        ax.plot(dep, [b["mean"][0] for b in h], "o-", color=c,
                label=POLICY_NAMES[p] + ": posterior mean")
        zs = [(b["depth"], b["z"][0]) for b in h if len(b["z"]) and np.isfinite(b["z"][0])]
        if zs:
            ax.scatter(*zip(*zs), marker="x", s=50, color=c, zorder=3,
                       label=POLICY_NAMES[p] + ": observation z")
    ax.set_xlabel("depth")
    ax.set_ylabel("state x")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle(f"One realisation of the future (pair {pair}): posterior means, observations"
                 f" and the {TOP_PARTICLES} most probable particles per belief\n"
                 + describe(summary), fontsize=10)
    return fig


def realisation_2d(hist, pair, dim, summary):
    """2-D (or first two of more) state dimensions: beacons, routes, observations, particles."""
    from matplotlib.lines import Line2D
    fig, axes = plt.subplots(1, 2, figsize=(12, 6.6))
    fig.subplots_adjust(left=0.06, right=0.98, top=0.86, bottom=0.22, wspace=0.15)
    beacons = config_value(summary, "scenario.beacons")
    handles = []   # legend columns: pi (then the beacons), pi'
    for i, ax in enumerate(axes):
        if isinstance(beacons, list) and beacons:
            bc = np.array(beacons, float)[:, :2]
            ax.scatter(bc[:, 0], bc[:, 1], marker="*", s=220, color="gold", edgecolor="k",
                       zorder=4)
            for bx_, by_ in bc:
                ax.add_patch(plt.Circle((bx_, by_), 1.0, fill=False, ls="--", lw=0.6, color="0.6"))
        for p, h in enumerate(hist):
            if not h:
                continue
            c, name = POLICY_COLOURS[p], POLICY_NAMES[p]
            route = np.array([b["mean"][:2] for b in h])
            zs = np.array([b["z"][:2] for b in h if len(b["z"]) >= 2 and np.isfinite(b["z"]).all()])
            if i == 1:
                pts = np.vstack([b["top"][:, :2] for b in h])
                ax.scatter(pts[:, 0], pts[:, 1], s=4, color=c, alpha=0.4, lw=0)
            elif len(zs):
                ax.scatter(zs[:, 0], zs[:, 1], marker="x", s=40, color=c, zorder=5)
            ax.plot(route[:, 0], route[:, 1], "o-", color=c, ms=4, zorder=3)
            if i == 0:
                handles += [Line2D([], [], marker="o", ms=4, color=c,
                                   label=name + ": route (posterior means from the root)"),
                            Line2D([], [], ls="", marker="x", ms=7, color=c,
                                   label=name + ": observations z"),
                            Line2D([], [], ls="", marker="o", ms=5, alpha=0.5, color=c,
                                   label=name + f": {TOP_PARTICLES} most probable particles")]
            if i == 0 and p == 0 and isinstance(beacons, list) and beacons:
                handles.append(Line2D([], [], ls="", marker="*", ms=13, color="gold", mec="k",
                                      label="beacons (dashed: unit circle)"))
        ax.set_xlabel("x0")
        ax.set_ylabel("x1")
        ax.grid(alpha=0.3)
    lim = [ax.get_xlim() + ax.get_ylim() for ax in axes]   # one common, equal-aspect frame
    x0, x1 = min(v[0] for v in lim), max(v[1] for v in lim)
    y0, y1 = min(v[2] for v in lim), max(v[3] for v in lim)
    for ax in axes:
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
    axes[0].set_title("Routes and observations")
    axes[1].set_title(f"Beliefs: the {TOP_PARTICLES} most probable posterior particles")
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=9, frameon=False)
    fig.suptitle(f"One realisation of the future (pair {pair})" +
                 (f", first 2 of {dim} state dimensions" if dim > 2 else "") + "\n"
                 + describe(summary))
    return fig


def decision_levels(decision, path):
    """The stages of a decision.json (levels[]), checked: the candidates' names and the stages."""
    cands = decision.get("candidates") if isinstance(decision, dict) else None
    levels = decision.get("levels") if isinstance(decision, dict) else None
    if not isinstance(cands, list) or not cands or not all(isinstance(c, dict) and "name" in c for c in cands):
        raise InputError(f"{path}: missing key 'candidates' (a list of objects with 'name')")
    if not isinstance(levels, list) or not levels:
        raise InputError(f"{path}: missing key 'levels' (a list, one object per stage)")
    K = len(cands)
    for i, lv in enumerate(levels):
        if not isinstance(lv, dict) or "n" not in lv:
            raise InputError(f"{path}: levels[{i}]: missing key 'n'")
        if lv.get("skipped"):
            continue
        for key in ("objective", "chosen_index"):
            if key not in lv:
                raise InputError(f"{path}: levels[{i}]: missing key '{key}'")
        for key in ("objective", "lower", "upper", "beta", "pbloss_tdf"):
            if key in lv and isinstance(lv[key], list) and not lv[key] and key != "objective":
                del lv[key]   # a stage without them (objective's base level has no beta)
            elif key in lv and (not isinstance(lv[key], list) or len(lv[key]) != K):
                raise InputError(f"{path}: levels[{i}]: '{key}' needs one value per candidate ({K})")
        if ("lower" in lv) != ("upper" in lv):
            raise InputError(f"{path}: levels[{i}]: 'lower' and 'upper' go together")
    return [c["name"] for c in cands], levels


def stage_ticks(ax, levels):
    """One x-position per stage, labelled with its words (or n), skipped stages greyed."""
    labels = []
    for lv in levels:
        text = str(lv.get("stage") or f"n = {lv['n']}")
        lines = textwrap.wrap(text, 26)
        labels.append("\n".join(lines[:3]) + (" ..." if len(lines) > 3 else "")
                      + ("\n(skipped)" if lv.get("skipped") else ""))
    ax.set_xticks(range(len(levels)))
    ax.set_xticklabels(labels, fontsize=7)
    for x, lv in enumerate(levels):
        if lv.get("skipped"):
            ax.axvspan(x - 0.45, x + 0.45, color="0.9", zorder=0)


def verdict(decision):
    if decision.get("guaranteed"):
        return f"chosen: {decision.get('chosen')} (guarantee: {decision.get('guarantee', '?')})"
    return f"no stage certified the risk: decided with N = {decision.get('n')} ({decision.get('chosen')})"


def plot_decision(decision, path="decision.json"):
    """`ploss decide` directory: beta of each stage's chosen plan against each alternative, the
    union bound, and the risk, one x-position per stage; the accepted stage marked."""
    names, levels = decision_levels(decision, path)
    run_levels = [(x, lv) for x, lv in enumerate(levels) if not lv.get("skipped") and "beta" in lv]
    fig, ax = plt.subplots(figsize=(max(7.5, 1.4 * len(levels) + 2), 4.8))
    for k, name in enumerate(names):
        pts = [(x, lv["beta"][k]) for x, lv in run_levels if lv["chosen_index"] != k]
        if pts:
            ax.plot(*zip(*pts), marker="o", label=f"beta: chosen vs {name}")
    if run_levels:
        ax.plot([x for x, _ in run_levels], [lv.get("beta_union", np.nan) for _, lv in run_levels],
                marker="s", color="black", linewidth=2.2, label="union bound (sum of beta)")
    ax.axhline(decision.get("risk", np.nan), color="tab:red", linestyle="--",
               label=f"risk = {decision.get('risk')}")
    for x, lv in run_levels:
        if lv.get("accepted"):
            ax.axvline(x, color="tab:green", linestyle=":", label="accepted")
    stage_ticks(ax, levels)
    ax.set_xlim(-0.6, len(levels) - 0.4)
    ax.set_ylabel(r"$\beta(\Delta)$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"ploss decide: Delta = {decision.get('delta')}, risk = {decision.get('risk')}\n"
                 f"{verdict(decision)}", fontsize=10)
    fig.tight_layout()
    return fig


def plot_decision_intervals(decision, path="decision.json"):
    """`ploss decide` directory: per stage (one x-position each), every candidate's objective and
    its interval [lower, upper] where the stage has one (objective's CLT intervals on J^N; the
    per-history rules give the objective alone); each stage's chosen plan ringed, the final
    choice starred, candidates out of play drawn hollow."""
    names, levels = decision_levels(decision, path)
    K = len(names)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, ax = plt.subplots(figsize=(max(9.0, 1.5 * len(levels) + 4.5), 5.0))
    width = 0.7 / K
    for k, name in enumerate(names):
        c = colours[k % len(colours)]
        ax.plot([], [], "o", color=c, label=name)
        for x, lv in enumerate(levels):
            if lv.get("skipped"):
                continue
            xk = x - 0.35 + width * (k + 0.5)
            y = lv["objective"][k]
            in_play = lv.get("in_play")
            hollow = isinstance(in_play, list) and len(in_play) > 0 and k not in in_play
            if "lower" in lv and "upper" in lv:
                ax.vlines(xk, lv["lower"][k], lv["upper"][k], color=c, lw=2.2, alpha=0.5 if hollow else 1)
            ax.plot(xk, y, "o", color=c, mfc="white" if hollow else c, ms=6)
            if lv["chosen_index"] == k:
                ax.plot(xk, y, "o", ms=13, mfc="none", mec="black", mew=1.5)
    final = decision.get("chosen_index")
    last = [(x, lv) for x, lv in enumerate(levels) if not lv.get("skipped")]
    if isinstance(final, int) and 0 <= final < K and last:
        x, lv = last[-1]
        ax.plot(x - 0.35 + width * (final + 0.5), lv["objective"][final], "*", ms=18, color="gold",
                mec="black", zorder=5, label=f"chosen: {names[final]}")
    ax.plot([], [], "o", ms=13, mfc="none", mec="black", mew=1.5, label="the stage's best")
    ax.plot([], [], "o", color="0.4", mfc="white", label="out of play")
    stage_ticks(ax, levels)
    ax.set_xlim(-0.6, len(levels) - 0.4)
    ax.set_ylabel("objective (bars: interval [lower, upper])")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(f"ploss decide: each stage's objectives and intervals per candidate, "
                 f"Delta = {decision.get('delta')}, risk = {decision.get('risk')}\n{verdict(decision)}",
                 fontsize=10)
    fig.tight_layout()
    return fig


def save(fig, path, dpi):
    """Write fig to path through a temporary name, so no half-written PNG is left behind."""
    tmp = path + ".tmp"
    fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    os.replace(tmp, path)
    print(path, flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="ploss_plot.py", description="Figures (PNG) from a finished `ploss run` directory.",
        epilog="Writes loss_histograms.png, characterization.png, action_consistency.png, "
               "run_times.png and, when DIR/beliefs/ exists, realisation.png; for a `ploss decide` "
               "directory (decision.json), decision_beta.png and decision_intervals.png.")
    ap.add_argument("dir", metavar="DIR", help="output directory of `ploss run`")
    ap.add_argument("--out", metavar="FIGDIR", help="where to write the figures (DIR/figures)")
    ap.add_argument("--dpi", metavar="N", type=int, default=120, help="resolution (default 120)")
    args = ap.parse_args(argv)
    try:
        if not 20 <= args.dpi <= 1200:
            raise InputError(f"--dpi {args.dpi}: expected 20 to 1200")
        load_libraries()
        decision_path = os.path.join(args.dir, "decision.json")
        if os.path.isfile(decision_path) and not os.path.isfile(os.path.join(args.dir, "samples.csv")):
            try:
                with open(decision_path) as f:
                    decision = json.load(f)
            except (OSError, ValueError) as e:
                raise InputError(f"{decision_path}: cannot read: {e}") from None
            out = args.out or os.path.join(args.dir, "figures")
            os.makedirs(out, exist_ok=True)
            save(plot_decision(decision, decision_path), os.path.join(out, "decision_beta.png"), args.dpi)
            save(plot_decision_intervals(decision, decision_path), os.path.join(out, "decision_intervals.png"),
                 args.dpi)
            return 0
        run = load_run(args.dir)
        out = args.out or os.path.join(args.dir, "figures")
        try:
            os.makedirs(out, exist_ok=True)
        except OSError as e:
            raise InputError(f"{out}: cannot create the figure directory: {e.strerror}") from None
        plots = [("loss_histograms.png", plot_histograms),
                 ("characterization.png", plot_characterization),
                 ("action_consistency.png", plot_consistency),
                 ("run_times.png", plot_run_times)]
        if "nodes" in run:
            plots.append(("realisation.png", plot_realisation))
        for name, plot in plots:
            save(plot(run), os.path.join(out, name), args.dpi)
    except InputError as e:
        print(f"ploss_plot: error: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 -- any other failure: exit 1 with a message
        print(f"ploss_plot: error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
