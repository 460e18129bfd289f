#!/usr/bin/python3
"""Summarises a Google Benchmark JSON file of ploss_bench into the tables of docs/PERFORMANCE.md,
and plots time per entropy against N.

    ./build/default/bench/ploss_bench --benchmark_repetitions=5 \\
        --benchmark_out=/tmp/bench.json --benchmark_out_format=json
    /usr/bin/python3 bench/report.py /tmp/bench.json [docs/figures/perf_entropy_vs_n.png]

The machine is shared, so each figure is the *minimum* real time over the repetitions (the run
least disturbed by other processes); ratios are taken between benchmarks of the same run.
"""
import json
import re
import sys
from collections import defaultdict


def load(path):
    data = json.load(open(path))
    best = {}
    counters = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        name = b.get("run_name", b["name"])
        unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
        t = b["real_time"] * unit
        if name not in best or t < best[name]:
            best[name] = t
            counters[name] = b
    return data.get("context", {}), best, counters


def get(best, pattern):
    out = {}
    for name, t in best.items():
        m = re.fullmatch(pattern, name)
        if m:
            out[tuple(int(g) for g in m.groups())] = t
    return out


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    ctx, best, counters = load(sys.argv[1])
    print(f"host: {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz, {ctx.get('date')}, "
          f"SIMD target {next(iter(c.get('label', '') for c in counters.values() if c.get('label')), '?')}")
    probe = get(best, r"BM_KernelProbe/(\d+)/(\d+)/real_time")
    ent = get(best, r"BM_ParticleEntropy/(\d+)/(\d+)/real_time")
    f32 = get(best, r"BM_ParticleEntropyF32/(\d+)/(\d+)/real_time")
    ref = get(best, r"BM_KernelReference/(\d+)/(\d+)/real_time")
    print("\nN = 1500, kernel evaluations per second (G/s), min over repetitions:")
    print("| threads | kernel probe | entropy (double) | entropy / probe | entropy (float) | scalar std::exp kernel (before) |")
    print("|---:|---:|---:|---:|---:|---:|")
    for t in (1, 2):
        k = (1500, t)
        if k in probe and k in ent:
            g = lambda d: f"{1500 * 1500 / d[k] / 1e9:.3f}" if k in d else "-"
            print(f"| {t} | {g(probe)} | {g(ent)} | {probe[k] / ent[k]:.2f} | {g(f32)} | {g(ref)} |")
    print("\nTime per entropy against N (double), min over repetitions:")
    print("| N | threads | time per entropy | time / N^2 (ns) | G evaluations/s |")
    print("|---:|---:|---:|---:|---:|")
    for (n, t) in sorted(ent, key=lambda k: (k[1], k[0])):
        s = ent[(n, t)]
        print(f"| {n} | {t} | {s * 1e6:.1f} us | {s / n / n * 1e9:.3f} | {n * n / s / 1e9:.2f} |")
    fs = get(best, r"BM_FilterStep/(\d+)")
    sh = get(best, r"BM_SimplifiedHistory/(\d+)")
    if fs:
        print("\n| filter step, particles | time |\n|---:|---:|")
        for (n,), s in sorted(fs.items()):
            print(f"| {n} | {s * 1e6:.1f} us |")
    if sh:
        print("\n| one history's m = 50 simplified returns (12 steps), n | time | of which kernel at the entropy's rate |")
        print("|---:|---:|---:|")
        for (n,), s in sorted(sh.items()):
            k = ent.get((n, 1))
            share = f"{50 * 12 * k / s * 100:.0f} %" if k else ""
            print(f"| {n} | {s * 1e3:.2f} ms | {share} |")
    if len(sys.argv) < 3:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for t in sorted({k[1] for k in ent}):
        ns = sorted(n for (n, tt) in ent if tt == t and n >= 250)
        ax.loglog(ns, [ent[(n, t)] * 1e3 for n in ns], "o-", label=f"ploss, {t} thread{'s' if t > 1 else ''}")
        if (1500, t) in ent:
            r = ent[(1500, t)]
            ax.loglog(ns, [r * (n / 1500) ** 2 * 1e3 for n in ns], "--", color="gray", linewidth=0.8,
                      label="N^2 through N = 1500" if t == 1 else None)
    ax.set_xlabel("particles N")
    ax.set_ylabel("time per entropy (ms)")
    ax.set_title("Particle entropy (double, Highway SIMD) against N")
    ax.grid(True, which="both", linewidth=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)
    print(f"\nwrote {sys.argv[2]}")


if __name__ == "__main__":
    main()
