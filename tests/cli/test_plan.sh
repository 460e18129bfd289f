#!/usr/bin/env bash
# `ploss plan` end to end (docs/CONFIG.md, "[planner]"; plan.json): plan.json holds the
# contract's keys; the same config and seed give the same plan on 1 and 2 threads; an existing
# plan.json is refused without --force and replaced with it; a bad planner.kind or open_loop
# exits 2 naming the key and the allowed values, with nothing written; the tree search's
# plan.json (planner.kind = "pft") on 1 and 2 threads (the subset and the local bounds), and bounds
# against full.
#   tests/cli/test_plan.sh PLOSS_BINARY REPO_DIR
set -uo pipefail
PLOSS=${1:?usage: test_plan.sh PLOSS_BINARY REPO_DIR}
REPO=${2:?usage: test_plan.sh PLOSS_BINARY REPO_DIR}
CONFIG="$REPO/configs/beacons_decide.toml"
source "$(dirname "$0")/common.sh"

# N = 400, 40 histories: the objective rule's base level pays and the plan takes a second or so.
SMALL=(--set belief.particles=400 --set tree.root_observations=40 --set simplification.repetitions=6
       --set decision.levels=[25,50] --set decision.objective_histories=10)

expect_exit 0 "plan on 1 thread" -- "$PLOSS" plan "$CONFIG" --out "$WORK/p1" "${SMALL[@]}" --threads 1 --quiet
expect_exit 0 "plan on 2 threads" -- "$PLOSS" plan "$CONFIG" --out "$WORK/p2" "${SMALL[@]}" --threads 2 --quiet
check "plan.json holds the contract's keys, the same plan on 1 and 2 threads" /usr/bin/python3 - "$WORK/p1/plan.json" "$WORK/p2/plan.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for k in ["chosen", "chosen_index", "action", "certified", "statement", "time_s", "work", "config", "seed", "threads",
          "ploss_version", "git_revision", "planner", "step", "step_key", "decision_seed", "candidates"]:
    assert k in a, k
assert a["planner"] == {"kind": "candidates", "open_loop": "shift"}
assert a["candidates"][a["chosen_index"]]["name"] == a["chosen"]
assert len(a["action"]) == 2 and all(isinstance(x, float) for x in a["action"])
assert isinstance(a["certified"], bool) and a["statement"]
assert a["threads"] == 1 and b["threads"] == 2
assert a["work"]["items"] > 0
for j in (a, b):
    for k in ("time_s", "work", "threads", "command", "total_s"):
        j.pop(k)
    j["config"]["run"].pop("threads", None)
assert a == b, (a, b)
PY
check "no temporary file left" test -z "$(find "$WORK/p1" -name '.tmp-*')"

expect_exit 2 "an existing plan.json without --force" -- "$PLOSS" plan "$CONFIG" --out "$WORK/p1" "${SMALL[@]}" --quiet
check "  says to use --force" err_has "use --force"
before=$(md5sum <"$WORK/p1/plan.json")
expect_exit 0 "--force replaces it" -- "$PLOSS" plan "$CONFIG" --out "$WORK/p1" "${SMALL[@]}" --seed 3 --force --quiet
check "  with the new seed's plan" /usr/bin/python3 -c "import json,sys; assert json.load(open(sys.argv[1]))['seed'] == 3" "$WORK/p1/plan.json"
check "  (the file changed)" test "$before" != "$(md5sum <"$WORK/p1/plan.json")"

expect_exit 2 "planner.kind = mcts refused" -- "$PLOSS" plan "$CONFIG" --out "$WORK/bad" --set planner.kind=mcts
check "  names the key and the allowed values" err_has "planner.kind.*'mcts' is not one of: candidates, pft"
check "  nothing written" test ! -e "$WORK/bad"

# The tree search: plan.json's children and search; the same bytes on 1 and 2 threads
# (C = 300: the entropy kernel runs in parallel); bounds gives full's action and visit counts.
PFT="$REPO/configs/beacons_pft.toml"
# same_plan A B: two tree-search plan.json files are the same plan, their timings and thread
# counts aside.
same_plan() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for j in (a, b):
    for k in ("time_s", "work", "threads", "command", "total_s"):
        j.pop(k)
    for k in ("reward_s", "search_s"):
        j["search"].pop(k)
    j["config"]["run"].pop("threads", None)
assert a == b, (a, b)
PY
}
PSMALL=(--set planner.iterations=40 --set planner.particles=300 --set planner.subset=30)
expect_exit 0 "pft bounds on 1 thread" -- "$PLOSS" plan "$PFT" --out "$WORK/t1" "${PSMALL[@]}" --threads 1 --quiet
expect_exit 0 "pft bounds on 2 threads" -- "$PLOSS" plan "$PFT" --out "$WORK/t2" "${PSMALL[@]}" --threads 2 --quiet
expect_exit 0 "pft full" -- "$PLOSS" plan "$PFT" --out "$WORK/tf" "${PSMALL[@]}" --set planner.reward_mode=full --quiet
check "pft plan.json: children, full's visits" /usr/bin/python3 - "$WORK/t1/plan.json" "$WORK/t2/plan.json" "$WORK/tf/plan.json" <<'PY'
import json, sys
a, b, f = (json.load(open(p)) for p in sys.argv[1:4])
assert a["planner"]["kind"] == "pft" and a["planner"]["reward_mode"] == "bounds"
assert a["children"] and all(set(c) >= {"action", "visits", "value", "lower", "upper"} for c in a["children"])
assert sum(c["visits"] for c in a["children"]) == a["search"]["iterations"] == 40
assert a["action"] == a["children"][a["chosen_index"]]["action"] and a["certified"] is True
assert [c["visits"] for c in a["children"]] == [c["visits"] for c in f["children"]]
assert a["chosen_index"] == f["chosen_index"]
for c, d in zip(a["children"], f["children"]):
    assert c["lower"] <= d["value"] <= c["upper"]
PY
check "pft plan.json: the same plan on 1 and 2 threads" same_plan "$WORK/t1/plan.json" "$WORK/t2/plan.json"
PLD="$REPO/configs/light_dark_pft.toml"  # the local bounds, their blocks in parallel on 2 threads
expect_exit 0 "pft local bounds on 1 thread" -- "$PLOSS" plan "$PLD" --out "$WORK/l1" --set planner.iterations=30 --threads 1 --quiet
expect_exit 0 "pft local bounds on 2 threads" -- "$PLOSS" plan "$PLD" --out "$WORK/l2" --set planner.iterations=30 --threads 2 --quiet
check "light-dark plan.json: intervals made" /usr/bin/python3 - "$WORK/l1/plan.json" "$WORK/l2/plan.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert a["search"]["subset_rewards"] > 0 and a["config"]["planner"]["bounds"] == "local"
PY
check "light-dark plan.json: the same plan on 1 and 2 threads" same_plan "$WORK/l1/plan.json" "$WORK/l2/plan.json"
expect_exit 2 "planner.open_loop = rewind refused" -- "$PLOSS" plan "$CONFIG" --out "$WORK/bad" --set planner.open_loop=rewind
check "  names the key and the allowed values" err_has "planner.open_loop.*'rewind' is not one of: shift, restart"
check "  nothing written" test ! -e "$WORK/bad"
expect_exit 2 "--out a file refused" -- "$PLOSS" plan "$CONFIG" --out "$WORK/p1/plan.json" "${SMALL[@]}"
expect_exit 0 "plan --help" -- "$PLOSS" plan --help
check "  names planner.kind and plan.json" grep -q "planner.kind.*" "$WORK/out"

echo "$passes passed, $fails failed"
[[ $fails -eq 0 ]]
