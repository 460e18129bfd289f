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

ARGS=(--set belief.particles=400 --set tree.root_observations=80 --set simplification.n=[150,100,50]
      --set simplification.repetitions=20 --dump-beliefs 2 -q)
"$PLOSS" run "$CONFIG" --out "$WORK/full" "${ARGS[@]}" --threads 2 || fail "uninterrupted run"

# The interrupted run: SIGTERM once the first checkpoint (the trees) is on disk.
interrupt_at_checkpoint "$WORK/int" 0.05 -- "$PLOSS" run "$CONFIG" --out "$WORK/int" "${ARGS[@]}" --threads 2
check "the interrupted run keeps its state" test -f "$WORK/int/.ploss/checkpoint.bin" -a -f "$WORK/int/.ploss/beliefs.sum"
cp -a "$WORK/int" "$WORK/pristine"
# Another configuration's checkpoint (another seed), for the "foreign configuration" case.
interrupt_at_checkpoint "$WORK/other" 0.05 -- "$PLOSS" run "$CONFIG" --out "$WORK/other" "${ARGS[@]}" --seed 99 --threads 2

# The damage cases (common.sh's damaged): a fresh copy of the interrupted state each.
PRISTINE="$WORK/pristine" DAMAGED="$WORK/int"
RESUME=("$PLOSS" run "$CONFIG" --out "$WORK/int" "${ARGS[@]}" --threads 2 --resume)
truncate_to() { local f=$1 frac=$2; truncate -s $(( $(stat -c %s "$f") * frac / 16 )) "$f"; }
CK="$WORK/int/.ploss/checkpoint.bin"
damaged_by_flips "$CK" "checkpoint.bin: damaged" 1 2 3 4 5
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
run_printed_force
check "the printed --force command gives the uninterrupted bytes" cmp -s "$WORK/full/samples.csv" "$WORK/int/samples.csv"

# The undamaged state resumes to the same bytes, with another thread count.
rm -rf "$WORK/int" && cp -a "$WORK/pristine" "$WORK/int"
"$PLOSS" run "$CONFIG" --out "$WORK/int" "${ARGS[@]}" --threads 1 --resume 2>"$WORK/err"
check "a good checkpoint resumes (exit 0)" test $? -eq 0
for f in samples.csv characterization.csv beliefs/nodes.csv beliefs/particles.csv; do
  check "resumed $f equals the uninterrupted run's" cmp -s "$WORK/full/$f" "$WORK/int/$f"
done

finish
