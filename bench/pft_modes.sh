#!/usr/bin/env bash
# The tree search's reward modes on one config over seeds: for each seed, `ploss plan` with
# full, bounds and simplified (one after the other, one thread); prints per mode whether bounds
# and simplified chose full's action and gave full's root visit counts, the exact rewards, the
# intervals (bounds) or subset rewards (simplified), bounds' refinements and rewards exact at once
# (planner.bounds = "local": windows too wide), the search seconds, and bounds' search time over
# full's, with the load average before and after (docs/RESULTS.md, docs/PERFORMANCE.md).
#   bench/pft_modes.sh PLOSS CONFIG SEEDS [--set k=v]...     e.g.
#   bench/pft_modes.sh build/ci/bin/ploss configs/light_dark_pft.toml 20 --set planner.particles=1000
#   bench/pft_modes.sh build/ci/bin/ploss configs/beacons_pft.toml 20 --set planner.bounds=subset
set -euo pipefail
PLOSS=${1:?usage: pft_modes.sh PLOSS CONFIG SEEDS [--set k=v]...}
CONFIG=${2:?}
SEEDS=${3:?}
shift 3
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
LOAD_BEFORE=$(cut -d' ' -f1-3 /proc/loadavg)
for s in $(seq 1 "$SEEDS"); do
  for m in full bounds simplified; do
    "$PLOSS" plan "$CONFIG" --out "$WORK/$m-$s" --quiet --seed "$s" --threads 1 --set planner.reward_mode=$m "$@"
  done
done
LOAD_AFTER=$(cut -d' ' -f1-3 /proc/loadavg)
/usr/bin/python3 - "$WORK" "$SEEDS" "$LOAD_BEFORE" "$LOAD_AFTER" <<'PY'
import json, sys
work, seeds, before, after = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
load = lambda m, s: json.load(open(f"{work}/{m}-{s}/plan.json"))
print("| mode | same action as full | same root visits | exact rewards | intervals or subset rewards "
      "| refined | exact at once | search s (sum) | reward s (sum) |")
print("|---|---|---|---|---|---|---|---|---|")
total = {}
for m in ("full", "bounds", "simplified"):
    same = visits = exact = subset = refined = at_once = 0
    t = r = 0.0
    for s in range(1, seeds + 1):
        f, p = load("full", s), load(m, s)
        same += p["chosen_index"] == f["chosen_index"]
        visits += [c["visits"] for c in p["children"]] == [c["visits"] for c in f["children"]]
        exact += p["search"]["exact_rewards"]
        subset += p["search"]["subset_rewards"]
        refined += p["search"]["refinements"]
        at_once += p["search"].get("local_exact", 0)
        t += p["search"]["search_s"]
        r += p["search"]["reward_s"]
    total[m] = (t, exact, subset, refined)
    print(f"| {m} | {same}/{seeds} | {visits}/{seeds} | {exact} | {subset} | {refined} | {at_once} | {t:.3f} | {r:.3f} |")
(tb, _, intervals, refined), (tf, exact_full, _, _) = total["bounds"], total["full"]
frac = f"{refined / intervals:.3f}" if intervals else "-"
print(f"\nbounds / full search time: {tb:.3f} / {tf:.3f} = {tb / tf:.3f}; intervals refined to exact: "
      f"{refined} / {intervals} = {frac}; exact rewards: {total['bounds'][1]} of full's {exact_full}; "
      f"load average before {before}, after {after}")
PY
