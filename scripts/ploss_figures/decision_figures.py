"""The figures of a `ploss decide` directory (decision.json): per stage, beta of the stage's best
plan against each alternative, and every candidate's objective and interval."""
import textwrap

import matplotlib.pyplot as plt
import numpy as np

from .common import InputError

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
