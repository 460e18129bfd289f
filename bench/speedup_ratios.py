#!/usr/bin/python3
"""Per-n speedup_measured / speedup_predicted and the run against its kernel-bound estimate.

  bench/speedup_ratios.py RUN_DIR [RUN_DIR ...]

From each run's summary.json: the estimate is time_tree_s + time_original_s (1 + sum_n m n^2 / N^2),
what the run would take if every simplified level cost only its share of the N-particle kernel.
"""
import json
import os
import sys

if len(sys.argv) < 2:
    print(__doc__, file=sys.stderr)
    sys.exit(2)
for d in sys.argv[1:]:
    s = json.load(open(os.path.join(d, "summary.json")))
    cfg = s["config"]
    N = cfg["belief"]["particles"]
    m = cfg["simplification"]["repetitions"]
    ns = cfg["simplification"]["n"]
    est = s["time_tree_s"] + s["time_original_s"] * (1 + sum(m * n * n / N / N for n in ns))
    tot = s["time_total_s"]
    print(f"{d}: total {tot:.1f} s, tree {s['time_tree_s']:.2f} s, original {s['time_original_s']:.2f} s, "
          f"estimate {est:.1f} s, total / estimate {tot / est:.3f}, peak {s.get('peak_rss_mib', 0):.1f} MiB")
    rows = [r for r in s["rows"] if "speedup_measured" in r]
    print("  n:      " + " ".join(f"{r['n']:>5}" for r in rows))
    print("  ratio:  " + " ".join(f"{r['speedup_measured'] / r['speedup_predicted']:5.2f}" for r in rows))
    print("  simpl s:" + " ".join(f"{r['time_simplified_s']:5.1f}" for r in rows))
