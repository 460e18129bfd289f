#!/usr/bin/env bash
# `ploss decide` is checkpointable: interrupted after its k-th checkpoint (the trees,
# then each stage of the rule), `--resume` gives the decision.json of an uninterrupted run, timings
# aside; a damaged, foreign or other-configuration checkpoint is refused with exit 2, naming the
# file and what is wrong, printing the --force command, and leaving every file in DIR as it was.
#   tests/cli/test_decide_resume.sh PLOSS_BINARY REPO_DIR
# The interrupt comes from PLOSS_TEST_INTERRUPT_AFTER_CHECKPOINTS=k (the command raises SIGTERM
# itself once k checkpoints are on disk), so the stage it stops after does not depend on the
# machine's speed.
set -uo pipefail
PLOSS=${1:?usage: test_decide_resume.sh PLOSS_BINARY REPO_DIR}
REPO=${2:?usage: test_decide_resume.sh PLOSS_BINARY REPO_DIR}
CONFIG="$REPO/configs/beacons_decide.toml"
source "$(dirname "$0")/common.sh"

# decision.json without what measures time or names the command (the fields a resume changes:
# the timings, the per-rank work, the command line, the thread count and whether it was resumed).
# N = 400: enough for the objective rule's base level to pay (at N = 200 it is predicted to cost
# more than the N rewards it saves, and the rule goes straight to N).
same_decision() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, re, sys
def strip(path):
    j = json.load(open(path))
    for k in ("timings", "parallel", "command", "resumed", "time_full_evaluation_s", "threads"):
        j.pop(k, None)
    j["config"]["run"].pop("threads", None)
    for lv in j["levels"]:
        for k in ("time_s", "saved_s", "predicted_time_s"):
            lv.pop(k, None)
        # A skipped stage's words carry its predicted seconds ("predicted 0.45 s >= 0.2 s").
        lv["stage"] = re.sub(r"[0-9.]+(e[-+]?[0-9]+)? s\b", "T s", lv["stage"])
    j.get("validation", {}).pop("speedup", None)
    return j
a, b = strip(sys.argv[1]), strip(sys.argv[2])
def diff(x, y, at=""):
    if isinstance(x, dict) and isinstance(y, dict):
        for k in sorted(set(x) | set(y)):
            diff(x.get(k), y.get(k), f"{at}.{k}")
    elif isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
        for i, (u, v) in enumerate(zip(x, y)):
            diff(u, v, f"{at}[{i}]")
    elif x != y:
        print(f"differs at {at}: {x!r} != {y!r}", file=sys.stderr)
if a != b:
    diff(a, b)
    sys.exit(1)
PY
}

SMALL=(--set belief.particles=400 --set tree.root_observations=64 --set simplification.repetitions=6 -q --validate)
for mode in objective paper; do
  ARGS=("${SMALL[@]}" --set "decision.guarantee=\"$mode\"")
  "$PLOSS" decide "$CONFIG" --out "$WORK/$mode-full" "${ARGS[@]}" --threads 2 || fail "$mode: uninterrupted decide"
  check "$mode: a finished decision leaves no state" test ! -e "$WORK/$mode-full/.ploss"
  for k in 1 2 3; do
    d="$WORK/$mode-int$k"
    PLOSS_TEST_INTERRUPT_AFTER_CHECKPOINTS=$k "$PLOSS" decide "$CONFIG" --out "$d" "${ARGS[@]}" --threads 2 \
      >"$WORK/out" 2>"$WORK/err"
    rc=$?
    if [[ $rc -eq 0 ]]; then continue; fi  # it finished before stage k: nothing to interrupt
    check "$mode: interrupted after checkpoint $k (exit 143)" test $rc -eq 143
    check "$mode: interrupted after checkpoint $k keeps its checkpoint, no decision.json" \
      test -f "$d/.ploss/checkpoint.bin" -a ! -e "$d/decision.json"
    expect_exit 2 "$mode: without --resume or --force, an interrupted DIR is refused" -- \
      "$PLOSS" decide "$CONFIG" --out "$d" "${ARGS[@]}"
    err_has "use --resume" || fail "$mode: the refusal names --resume: $(cat "$WORK/err")"
    cp -a "$d" "$WORK/$mode-pristine$k"
    # Another thread count on resume: the same bits.
    "$PLOSS" decide "$CONFIG" --out "$d" "${ARGS[@]}" --threads 1 --resume 2>"$WORK/err"
    check "$mode: resumed after checkpoint $k (exit 0)" test $? -eq 0
    check "$mode: resumed after checkpoint $k: decision.json equals the uninterrupted one, timings aside" \
      same_decision "$WORK/$mode-full/decision.json" "$d/decision.json"
    check "$mode: resumed after checkpoint $k says so and leaves no state" \
      bash -c "grep -q '\"resumed\": true' '$d/decision.json' && test ! -e '$d/.ploss'"
  done
done
check "objective: at least the trees' checkpoint was interrupted" test -d "$WORK/objective-pristine1"

# The damage cases (common.sh's damaged): a fresh copy of the state interrupted after the trees
# each; every refusal names checkpoint.bin.
ARGS=("${SMALL[@]}" --set 'decision.guarantee="objective"')
PRISTINE="$WORK/objective-pristine1" DAMAGED="$WORK/int" ALSO_SAYS="checkpoint.bin: "
RESUME=("$PLOSS" decide "$CONFIG" --out "$WORK/int" "${ARGS[@]}" --resume)
CK="$WORK/int/.ploss/checkpoint.bin"
damaged_by_flips "$CK" "damaged" 1 2 3
damaged "truncated to half" "truncated" -- bash -c "truncate -s \$(( \$(stat -c %s '$CK') / 2 )) '$CK'"
damaged "an empty file" "the file is empty" -- truncate -s 0 "$CK"
damaged "a foreign file" "not a ploss checkpoint" -- cp "$WORK/int/.ploss/config.toml" "$CK"
# Another configuration's checkpoint (another seed), and the other decision rule's (paper).
PLOSS_TEST_INTERRUPT_AFTER_CHECKPOINTS=1 "$PLOSS" decide "$CONFIG" --out "$WORK/other" "${ARGS[@]}" --seed 99 2>/dev/null
damaged "another configuration's checkpoint" "another configuration" -- cp "$WORK/other/.ploss/checkpoint.bin" "$CK"
if [[ -d "$WORK/paper-pristine1" ]]; then
  damaged "another rule's checkpoint" "another configuration" -- cp "$WORK/paper-pristine1/.ploss/checkpoint.bin" "$CK"
fi
# A `ploss run` checkpoint of the same configuration (the same fingerprint, so the frame passes):
# refused by its payload's kind, and `ploss run --resume` refuses a decision's the same way.
RUNARGS=(--set belief.particles=400 --set tree.root_observations=64 --set simplification.repetitions=6 -q
         --set 'decision.guarantee="objective"')
interrupt_at_checkpoint "$WORK/run" 0.02 -- "$PLOSS" run "$CONFIG" --out "$WORK/run" "${RUNARGS[@]}" --threads 1
if [[ -f $WORK/run/.ploss/checkpoint.bin ]]; then
  damaged "a ploss run checkpoint" "a \`ploss run\` checkpoint" -- cp "$WORK/run/.ploss/checkpoint.bin" "$CK"
else
  echo "note: the run finished before its checkpoint could be taken; the run-checkpoint case is not tested"
fi
rm -rf "$WORK/int" && cp -a "$WORK/objective-pristine1" "$WORK/int"
before=$(snapshot "$WORK/int")
expect_exit 2 "ploss run --resume refuses a decision's checkpoint" -- \
  "$PLOSS" run "$CONFIG" --out "$WORK/int" "${RUNARGS[@]}" --resume
err_has "ploss decide\` checkpoint" || fail "run's refusal names the decide checkpoint: $(head -c 400 "$WORK/err")"
check "ploss run --resume on a decision's checkpoint leaves DIR as it was" test "$(snapshot "$WORK/int")" == "$before"

# The printed --force command starts afresh and gives the uninterrupted decision.
run_printed_force
check "the printed --force command gives the uninterrupted decision" \
  same_decision "$WORK/objective-full/decision.json" "$WORK/int/decision.json"
# --resume on a finished decision: nothing to do, exit 0, decision.json untouched.
before=$(snapshot "$WORK/objective-full")
expect_exit 0 "--resume on a finished decision does nothing" -- \
  "$PLOSS" decide "$CONFIG" --out "$WORK/objective-full" "${ARGS[@]}" --resume
check "--resume on a finished decision leaves it as it was" test "$(snapshot "$WORK/objective-full")" == "$before"
expect_exit 2 "--force and --resume together are refused" -- \
  "$PLOSS" decide "$CONFIG" --out "$WORK/x" "${ARGS[@]}" --resume --force

finish
