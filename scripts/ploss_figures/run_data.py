"""Reading a `ploss run` output directory: samples.csv, characterization.csv, summary.json and
beliefs/ (docs/CONFIG.md, "Outputs (the run directory)") into numpy tables, checked, and the small accessors the run
figures use."""
import csv
import json
import math
import os
import warnings

import numpy as np

from .common import InputError

SAMPLE_COLS = ["n", "pair", "g", "g_prime", "g_simpl", "g_simpl_prime", "se", "se_prime", "l", "u",
               "l_prime", "u_prime", "loss", "loss_bound"]
CHAR_COLS = ["n", "delta", "ploss_tdf", "pbloss_tdf", "beta"]
ROW_KEYS = ["n", "delta_star", "ploss_tdf_half", "beta_half", "ploss_tdf_star", "beta_star",
            "ploss_tdf_zero", "beta_zero", "coverage", "coverage_prime", "time_original_s",
            "time_simplified_s", "time_bounds_s", "speedup_predicted", "speedup_measured"]
NODE_COLS = ["policy", "pair", "depth", "node", "parent", "reward"]
PARTICLE_COLS = ["policy", "pair", "depth", "node", "set", "index", "weight", "x0"]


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


def by_n(table, n):
    """Rows of table whose n column equals n."""
    mask = table["n"] == n
    return {k: v[mask] for k, v in table.items()}


def numbered(table, prefix):
    """Columns prefix0, prefix1, ... of table, in order."""
    cols = [k for k in table if k.startswith(prefix) and k[len(prefix):].isdigit()]
    return sorted(cols, key=lambda k: int(k[len(prefix):]))
