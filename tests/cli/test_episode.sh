#!/usr/bin/env bash
# `ploss episode` end to end (docs/CONFIG.md, "[episode]"): steps.csv, summary.json and tables.md
# with the contract's headers and keys; the same results on 1 and 2 threads (the timings aside);
# an existing summary.json is refused without --force; an unknown planner or key exits 2 naming
# it, with nothing written.
#   tests/cli/test_episode.sh PLOSS_BINARY REPO_DIR
set -uo pipefail
PLOSS=${1:?usage: test_episode.sh PLOSS_BINARY REPO_DIR}
REPO=${2:?usage: test_episode.sh PLOSS_BINARY REPO_DIR}
CONFIG="$REPO/configs/beacons_episode.toml"
source "$(dirname "$0")/common.sh"

# Two episodes of at most 4 steps with N = 100: a few seconds.
SMALL=(--set episode.count=2 --set episode.steps=4 --set belief.particles=100 --set tree.root_observations=12
       --set decision.objective_histories=4)

expect_exit 0 "episode on 1 thread" -- "$PLOSS" episode "$CONFIG" --out "$WORK/e1" "${SMALL[@]}" --threads 1 --quiet
expect_exit 0 "episode on 2 threads" -- "$PLOSS" episode "$CONFIG" --out "$WORK/e2" "${SMALL[@]}" --threads 2 --quiet
check "the three files" test -f "$WORK/e1/steps.csv" -a -f "$WORK/e1/summary.json" -a -f "$WORK/e1/tables.md"
check "steps.csv's header" test "$(head -1 "$WORK/e1/steps.csv")" = \
  "episode,planner,step,chosen,certified,level,decision_s,reward,error,a0,a1,x0,x1,m0,m1,cov_trace"
check "summary.json holds the contract's keys, the same results on 1 and 2 threads" /usr/bin/python3 - \
  "$WORK/e1" "$WORK/e2" <<'PY'
import csv, json, sys
a, b = (json.load(open(d + "/summary.json")) for d in sys.argv[1:3])
for k in ["config", "seed", "threads", "ploss_version", "planners"]:
    assert k in a, k
assert [p["name"] for p in a["planners"]] == ["rule", "full", "simplified", "first"]
for p in a["planners"]:
    for k in ["episodes", "mean_return", "se_return", "planning_time_s", "step_time_median_s", "step_time_p95_s",
              "certified_fraction"]:
        assert k in p, k
    assert p["episodes"] == 2
    assert ("paired_diff_vs_full" in p) == (p["name"] != "full"), p
    if p["name"] != "full":
        d = p["paired_diff_vs_full"]
        assert d["lo"] <= d["mean"] <= d["hi"], d
timing = {"planning_time_s", "step_time_median_s", "step_time_p95_s"}
for x, y in zip(a["planners"], b["planners"]):
    assert {k: v for k, v in x.items() if k not in timing} == {k: v for k, v in y.items() if k not in timing}
ra, rb = (list(csv.DictReader(open(d + "/steps.csv"))) for d in sys.argv[1:3])
assert len(ra) == len(rb) > 0
for x, y in zip(ra, rb):
    x.pop("decision_s"); y.pop("decision_s")
    assert x == y, (x, y)
# Returns are the sums of the rewards.
for p in a["planners"]:
    rets = {}
    for r in ra:
        if r["planner"] == p["name"]:
            rets[r["episode"]] = rets.get(r["episode"], 0.0) + float(r["reward"])
    assert abs(sum(rets.values()) / len(rets) - p["mean_return"]) < 1e-9 * (1 + abs(p["mean_return"]))
PY
check "tables.md has one row per planner" test "$(grep -cE '^\| (rule|full|simplified|first) \|' "$WORK/e1/tables.md")" = 4
check "no temporary file left" test -z "$(find "$WORK/e1" -name '.tmp-*')"

expect_exit 2 "an existing summary.json without --force" -- "$PLOSS" episode "$CONFIG" --out "$WORK/e1" "${SMALL[@]}" --quiet
check "  says to use --force" err_has "use --force"

expect_exit 2 "an unknown planner refused" -- "$PLOSS" episode "$CONFIG" --out "$WORK/bad" --set 'episode.planners=["rule","oracle"]'
check "  names the key, the value and the allowed names" err_has "episode.planners.*'oracle' is not one of: rule, full, simplified, first"
check "  nothing written" test ! -e "$WORK/bad"
expect_exit 2 "an unknown [episode] key refused" -- "$PLOSS" episode "$CONFIG" --out "$WORK/bad" --set episode.horizont=3
check "  names the key" err_has "episode.horizont"
check "  nothing written" test ! -e "$WORK/bad"
expect_exit 2 "episode.count = 0 refused" -- "$PLOSS" episode "$CONFIG" --out "$WORK/bad" --set episode.count=0
check "  names the key" err_has "episode.count"
check "  nothing written" test ! -e "$WORK/bad"
expect_exit 0 "episode --help" -- "$PLOSS" episode --help
check "  names episode.planners" grep -q "episode.planners" "$WORK/out"

echo "$passes passed, $fails failed"
[[ $fails -eq 0 ]]
