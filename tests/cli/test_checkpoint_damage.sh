#!/usr/bin/env bash
# A damaged checkpoint never gives a result: an interrupted run's state
# (DIR/.ploss: checkpoint.bin, beliefs/ and beliefs.sum) is damaged in each way below, and
# `--resume` must refuse with exit 2, name the file and what is wrong, leave every file in DIR as
# it was, and print the command that starts afresh (--force). The undamaged state still resumes
# to the bytes of an uninterrupted run, and the printed --force command works.
#   tests/cli/test_checkpoint_damage.sh PLOSS_BINARY REPO_DIR
set -uo pipefail
PLOSS=${1:?usage: test_checkpoint_damage.sh PLOSS_BINARY REPO_DIR}
REPO=${2:?usage: test_checkpoint_damage.sh PLOSS_BINARY REPO_DIR}
CONFIG="$REPO/configs/beacons_scenario1.toml"
source "$(dirname "$0")/common.sh"
snapshot() { (cd "$1" && find . -type f -print0 | sort -z | xargs -0 md5sum); }

ARGS=(--set belief.particles=400 --set tree.root_observations=80 --set simplification.n=[150,100,50]
      --set simplification.repetitions=20 --dump-beliefs 2 -q)
"$PLOSS" run "$CONFIG" --out "$WORK/full" "${ARGS[@]}" --threads 2 || fail "uninterrupted run"

# The interrupted run: SIGTERM once the first checkpoint (the trees) is on disk.
"$PLOSS" run "$CONFIG" --out "$WORK/int" "${ARGS[@]}" --threads 2 2>/dev/null &
pid=$!
for _ in $(seq 1 1200); do [[ -f $WORK/int/.ploss/checkpoint.bin ]] && break; sleep 0.05; done
kill -TERM $pid
wait $pid
check "the interrupted run keeps its state" test -f "$WORK/int/.ploss/checkpoint.bin" -a -f "$WORK/int/.ploss/beliefs.sum"
cp -a "$WORK/int" "$WORK/pristine"
# Another configuration's checkpoint (another seed), for the "foreign configuration" case.
"$PLOSS" run "$CONFIG" --out "$WORK/other" "${ARGS[@]}" --seed 99 --threads 2 2>/dev/null &
pid=$!
for _ in $(seq 1 1200); do [[ -f $WORK/other/.ploss/checkpoint.bin ]] && break; sleep 0.05; done
kill -TERM $pid
wait $pid

# damaged NAME WHAT-THE-MESSAGE-SAYS -- DAMAGE-COMMAND...: fresh copy, damage, resume, check.
damaged() {
  local name=$1 says=$2; shift 3
  rm -rf "$WORK/int" && cp -a "$WORK/pristine" "$WORK/int"
  "$@" || { fail "$name: could not damage"; return; }
  local before
  before=$(snapshot "$WORK/int")
  "$PLOSS" run "$CONFIG" --out "$WORK/int" "${ARGS[@]}" --threads 2 --resume >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  if [[ $rc -eq 2 ]] && err_has "$says" && err_has "--force" && err_has "nothing in $WORK/int was changed" &&
     [[ "$(snapshot "$WORK/int")" == "$before" ]]; then
    pass "$name: refused (exit 2, '$says', DIR unchanged, --force shown)"
  else
    fail "$name: exit $rc, DIR $([[ "$(snapshot "$WORK/int")" == "$before" ]] && echo unchanged || echo CHANGED): $(head -c 400 "$WORK/err")"
  fi
}
truncate_to() { local f=$1 frac=$2; truncate -s $(( $(stat -c %s "$f") * frac / 16 )) "$f"; }
CK="$WORK/int/.ploss/checkpoint.bin"
for seed in 1 2 3 4 5; do
  damaged "8 random bit flips (seed $seed)" "checkpoint.bin: damaged" -- flip "$CK" "$seed" 8
done
damaged "1 bit flip in the header" "checkpoint.bin: damaged" -- bash -c "printf '\x04' | dd of='$CK' bs=1 seek=9 conv=notrunc status=none"
for frac in 1 8 15; do
  damaged "truncated to $frac/16" "checkpoint.bin: truncated" -- truncate_to "$CK" "$frac"
done
damaged "an empty file" "checkpoint.bin: the file is empty" -- truncate -s 0 "$CK"
damaged "a foreign file" "not a ploss checkpoint" -- cp "$WORK/int/.ploss/config.toml" "$CK"
damaged "another configuration's checkpoint" "another configuration" -- cp "$WORK/other/.ploss/checkpoint.bin" "$CK"
damaged "a damaged beliefs dump" "beliefs: damaged" -- flip "$WORK/int/.ploss/beliefs/particles.csv" 7 1
damaged "a missing beliefs.sum" "beliefs.sum: missing" -- rm "$WORK/int/.ploss/beliefs.sum"

# The printed --force command starts afresh and gives the uninterrupted bytes.
rm -rf "$WORK/int" && cp -a "$WORK/pristine" "$WORK/int" && flip "$CK" 11 8
"$PLOSS" run "$CONFIG" --out "$WORK/int" "${ARGS[@]}" --threads 2 --resume >"$WORK/out" 2>"$WORK/err"
again=$(grep -A1 "afresh instead:" "$WORK/err" | tail -1 | sed 's/^ *//')
check "the --force command is printed" bash -c "[[ '$again' == *' --force'* && '$again' != *'--resume'* ]]"
# (the command names the program "ploss"; run this build's binary in its place)
(eval "\"$PLOSS\" ${again#ploss }") >"$WORK/out" 2>"$WORK/err" || cat "$WORK/err"
check "the printed --force command gives the uninterrupted bytes" cmp -s "$WORK/full/samples.csv" "$WORK/int/samples.csv"

# The undamaged state resumes to the same bytes, with another thread count.
rm -rf "$WORK/int" && cp -a "$WORK/pristine" "$WORK/int"
"$PLOSS" run "$CONFIG" --out "$WORK/int" "${ARGS[@]}" --threads 1 --resume 2>"$WORK/err"
check "a good checkpoint resumes (exit 0)" test $? -eq 0
for f in samples.csv characterization.csv beliefs/nodes.csv beliefs/particles.csv; do
  check "resumed $f equals the uninterrupted run's" cmp -s "$WORK/full/$f" "$WORK/int/$f"
done

finish
