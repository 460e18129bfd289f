#!/usr/bin/env bash
# ploss over MPI (docs/CLUSTER.md): `mpirun -np K ploss run|decide` against the single process.
#   - samples.csv and characterization.csv byte-identical for K = 1 (no mpirun), 2 and 3 ranks
#     and 1 or 2 threads per rank, for (a) with clt bounds, (b) with entropy_analytic bounds and
#     the toy with minmax bounds (every distributed stage);
#   - decide: the same decision.json (timings aside) on 1 and 3 ranks;
#   - summary.json reports every rank's share of the work;
#   - SIGINT to mpirun and SIGTERM to one rank stop every rank and keep the checkpoint; --resume
#     with another K gives the uninterrupted run's bytes;
#   - kill -9 of one rank ends the job within seconds, leaves no rank behind, and --resume gives
#     the same bytes;
#   - bad input: exit 2, said once;
#   - scripts/slurm/scenario1.sbatch (with mpirun for srun) gives the same bytes;
#   - configs/beacons_scenario1.toml at the paper's settings: mpirun -np 2 = one process
#     (PLOSS_MPI_SKIP_FULL=1 skips this one, a few minutes).
# Usage: test_mpi.sh PLOSS_BINARY SOURCE_DIR MPIEXEC
set -u
PLOSS=$1
SRC=$2
MPIEXEC=$3
MPIRUN=("$MPIEXEC" --allow-run-as-root --oversubscribe)
WORK=$(mktemp -d)
trap 'pkill -KILL -f "$WORK" 2>/dev/null; rm -rf "$WORK"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok: $*"; }
same() {  # same DIR_A DIR_B WHAT
  if cmp -s "$1/samples.csv" "$2/samples.csv" && cmp -s "$1/characterization.csv" "$2/characterization.csv"; then
    ok "$3"
  else
    fail "$3: $1 and $2 differ"
  fi
}
S1="$SRC/configs/beacons_scenario1.toml"
SMALL=(--set belief.particles=200 --set tree.root_observations=24 --set "simplification.n=[60,30,15]"
       --set simplification.repetitions=6 -q)

# 1. The same bytes for K = 1, 2, 3 and 1 or 2 threads.
timeout 120 "$PLOSS" run "$S1" --out "$WORK/k1" "${SMALL[@]}" --threads 1 || fail "single process run"
timeout 120 "${MPIRUN[@]}" -np 2 "$PLOSS" run "$S1" --out "$WORK/k2" "${SMALL[@]}" --threads 1 || fail "mpirun -np 2"
timeout 120 "${MPIRUN[@]}" -np 3 "$PLOSS" run "$S1" --out "$WORK/k3" "${SMALL[@]}" --threads 2 || fail "mpirun -np 3"
same "$WORK/k1" "$WORK/k2" "scenario 1 (a), clt: 2 ranks x 1 thread = 1 process"
same "$WORK/k1" "$WORK/k3" "scenario 1 (a), clt: 3 ranks x 2 threads = 1 process"
/usr/bin/python3 - "$WORK/k3/summary.json" <<'EOF' && ok "summary.json: 3 ranks, their shares add up" || fail "summary.json parallel"
import json, sys
p = json.load(open(sys.argv[1]))["parallel"]
ranks = p["per_rank"]
assert p["ranks"] == 3 and len(ranks) == 3, p
assert sorted(r["rank"] for r in ranks) == [0, 1, 2]
# Every item once: 12 tree levels x 2 x 24 beliefs (rewards) + 3 levels of n x 2 x 24 histories.
items = [r["items"] for r in ranks]
assert min(items) > 0 and sum(items) == 12 * 48 + 3 * 48, items
assert abs(sum(r["share"] for r in ranks) - 1) < 1e-9, ranks
assert all(r["busy_s"] > 0 and r["threads"] == 2 for r in ranks), ranks
assert p["load_imbalance"] >= 1.0
EOF
# --dump-beliefs under MPI: rank 0 writes the same beliefs (rewards gathered before they are written).
timeout 120 "$PLOSS" run "$S1" --out "$WORK/dump1" "${SMALL[@]}" --dump-beliefs 2 || fail "dump single"
timeout 120 "${MPIRUN[@]}" -np 2 "$PLOSS" run "$S1" --out "$WORK/dump2" "${SMALL[@]}" --dump-beliefs 2 --threads 1 || fail "dump -np 2"
cmp -s "$WORK/dump1/beliefs/nodes.csv" "$WORK/dump2/beliefs/nodes.csv" &&
  cmp -s "$WORK/dump1/beliefs/particles.csv" "$WORK/dump2/beliefs/particles.csv" &&
  ok "--dump-beliefs: 2 ranks = 1 process" || fail "--dump-beliefs differs under MPI"
B=(--set simplification.operator=b --set bounds.kind=entropy_analytic)
timeout 120 "$PLOSS" run "$S1" --out "$WORK/b1" "${SMALL[@]}" "${B[@]}" || fail "(b) single process"
timeout 120 "${MPIRUN[@]}" -np 3 "$PLOSS" run "$S1" --out "$WORK/b3" "${SMALL[@]}" "${B[@]}" --threads 1 || fail "(b) -np 3"
same "$WORK/b1" "$WORK/b3" "scenario 1 (b), entropy_analytic: 3 ranks = 1 process"
TOY=(--set simplification.operator=b --set bounds.kind=minmax --set tree.root_observations=60 -q --threads 1)
timeout 120 "$PLOSS" run "$SRC/configs/toy.toml" --out "$WORK/t1" "${TOY[@]}" || fail "toy single process"
timeout 120 "${MPIRUN[@]}" -np 2 "$PLOSS" run "$SRC/configs/toy.toml" --out "$WORK/t2" "${TOY[@]}" || fail "toy -np 2"
same "$WORK/t1" "$WORK/t2" "toy (b), minmax: 2 ranks = 1 process"

# 2. decide: the same decision on 1 and 3 ranks.
DEC=(--set belief.particles=200 --set tree.root_observations=24 --set simplification.repetitions=6 -q --validate --threads 1)
timeout 120 "$PLOSS" decide "$SRC/configs/beacons_decide.toml" --out "$WORK/d1" "${DEC[@]}" || fail "decide single"
timeout 120 "${MPIRUN[@]}" -np 3 "$PLOSS" decide "$SRC/configs/beacons_decide.toml" --out "$WORK/d3" "${DEC[@]}" || fail "decide -np 3"
/usr/bin/python3 - "$WORK/d1/decision.json" "$WORK/d3/decision.json" <<'EOF' && ok "decide: 3 ranks = 1 process" || fail "decide differs"
import json, sys
def strip(path):
    j = json.load(open(path))
    for k in ("timings", "parallel", "command", "time_full_evaluation_s"):
        j.pop(k, None)
    for lv in j["levels"]:  # a stage's timings (spent, predicted, saved against N)
        for k in ("time_s", "predicted_time_s", "saved_s"):
            lv.pop(k, None)
    j.get("validation", {}).pop("speedup", None)
    return j
a, b = strip(sys.argv[1]), strip(sys.argv[2])
assert a == b, (a, b)
assert json.load(open(sys.argv[2]))["parallel"]["ranks"] == 3
EOF

# 3. Interrupts, a dead rank and --resume with another K. A run of about 8 s of work on one core,
# in 5 stages; the signal goes in once the first checkpoint is on disk.
LONG=(--set belief.particles=600 --set tree.root_observations=60 --set "simplification.n=[300,250,200,150]"
      --set simplification.repetitions=16 --threads 1)
timeout 300 "$PLOSS" run "$S1" --out "$WORK/ref" "${LONG[@]}" -q || fail "reference run"
wait_for_checkpoint() {  # wait_for_checkpoint DIR PID
  for _ in $(seq 1 600); do
    [ -f "$1/.ploss/checkpoint.bin" ] && return 0
    kill -0 "$2" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}
interrupt_case() {  # interrupt_case NAME K HOW ; HOW = int-mpirun | term-rank | kill-rank
  local name=$1 k=$2 how=$3 dir="$WORK/$1"
  "${MPIRUN[@]}" -np "$k" "$PLOSS" run "$S1" --out "$dir" "${LONG[@]}" > "$WORK/$name.log" 2>&1 &
  local mp=$!
  if ! wait_for_checkpoint "$dir" "$mp"; then
    fail "$name: no checkpoint appeared"
    kill -KILL "$mp" 2>/dev/null
    return
  fi
  local ranks=()
  mapfile -t ranks < <(pgrep -P "$mp" -f "$WORK/$name")
  [ "${#ranks[@]}" -eq "$k" ] || fail "$name: found ${#ranks[@]} ranks, wanted $k"
  case $how in
    int-mpirun) kill -INT "$mp" ;;
    term-rank) kill -TERM "${ranks[0]}" ;;
    kill-rank) kill -KILL "${ranks[-1]}" ;;
  esac
  local t0=$SECONDS rc
  for _ in $(seq 1 300); do kill -0 "$mp" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$mp" 2>/dev/null; then
    fail "$name: the job did not end within 30 s"
    kill -KILL "$mp"
  fi
  wait "$mp"
  rc=$?
  sleep 1
  local left
  left=$(pgrep -f "$WORK/$name" | tr '\n' ' ')
  [ -z "$left" ] && ok "$name: no rank left behind" || fail "$name: ranks left running: $left"
  [ "$rc" -ne 0 ] && ok "$name: the job failed (exit $rc) within $((SECONDS - t0)) s" || fail "$name: exit 0 after $how"
  [ -f "$dir/.ploss/checkpoint.bin" ] && [ ! -f "$dir/summary.json" ] && ok "$name: checkpoint kept, no summary" ||
    fail "$name: expected a checkpoint and no summary.json"
  if [ "$how" != kill-rank ]; then
    grep -q "interrupted" "$WORK/$name.log" && grep -q -- "--resume" "$WORK/$name.log" && ok "$name: says how to resume" ||
      fail "$name: no 'interrupted ... --resume' message: $(cat "$WORK/$name.log")"
  fi
  [ "$how" = term-rank ] && { [ "$rc" -eq 143 ] && ok "$name: exit 143" || fail "$name: exit $rc, wanted 143"; }
}
interrupt_case int2 2 int-mpirun
timeout 300 "${MPIRUN[@]}" -np 3 "$PLOSS" run "$S1" --out "$WORK/int2" "${LONG[@]}" -q --resume || fail "resume -np 3"
same "$WORK/ref" "$WORK/int2" "SIGINT to mpirun -np 2, --resume on 3 ranks = uninterrupted"
interrupt_case term3 3 term-rank
timeout 300 "$PLOSS" run "$S1" --out "$WORK/term3" "${LONG[@]}" -q --resume || fail "resume without mpirun"
same "$WORK/ref" "$WORK/term3" "SIGTERM to one of 3 ranks, --resume in one process = uninterrupted"
interrupt_case kill2 2 kill-rank
timeout 300 "${MPIRUN[@]}" -np 2 "$PLOSS" run "$S1" --out "$WORK/kill2" "${LONG[@]}" -q --resume || fail "resume after kill"
same "$WORK/ref" "$WORK/kill2" "kill -9 of one of 2 ranks, --resume on 2 ranks = uninterrupted"

# 4. Bad input under mpirun: exit 2, the message once.
timeout 60 "${MPIRUN[@]}" -np 2 "$PLOSS" run "$S1" --out "$WORK/bad" --set belief.particles=-3 > "$WORK/bad.log" 2>&1
rc=$?
n=$(grep -c "ploss: error:" "$WORK/bad.log")
[ "$rc" -eq 2 ] && [ "$n" -eq 1 ] && [ ! -e "$WORK/bad" ] && ok "bad input: exit 2, said once, no directory" ||
  fail "bad input under mpirun: exit $rc, $n messages: $(cat "$WORK/bad.log")"

# 5. The Slurm batch script of docs/CLUSTER.md, run here with Open MPI's launcher in place of
# srun, twice (the second run finds the finished run and does nothing): the single process's bytes.
for _ in 1 2; do
  SLURM_JOB_NUM_NODES=2 SLURM_CPUS_PER_TASK=1 PLOSS="$PLOSS" PLOSS_CONFIG="$S1" PLOSS_OUT="$WORK/slurm" \
    PLOSS_LAUNCH="${MPIRUN[*]} -np 2" timeout 120 bash "$SRC/scripts/slurm/scenario1.sbatch" "${SMALL[@]}" \
    > "$WORK/slurm.log" 2>&1 || fail "scripts/slurm/scenario1.sbatch: $(cat "$WORK/slurm.log")"
done
same "$WORK/k1" "$WORK/slurm" "scripts/slurm/scenario1.sbatch on 2 ranks = 1 process"

# 6. The full-size check: scenario 1 at the paper's settings (N = 1500, 500 pairs, seven n, m = 50),
# mpirun -np 2 against one process (about 3 minutes of work on 2 cores).
if [ "${PLOSS_MPI_SKIP_FULL:-0}" != 1 ]; then
  timeout 900 "$PLOSS" run "$S1" --out "$WORK/full1" -q || fail "scenario 1, one process"
  timeout 900 "${MPIRUN[@]}" --bind-to none -np 2 "$PLOSS" run "$S1" --out "$WORK/full2" --threads 1 \
    2> "$WORK/full2.log" || fail "scenario 1, mpirun -np 2: $(tail -5 "$WORK/full2.log")"
  same "$WORK/full1" "$WORK/full2" "configs/beacons_scenario1.toml: mpirun -np 2 = ploss run"
  # Progress from rank 0 only: each phase's last line once, and the final lines once.
  n_tree=$(grep -c "^tree .* 12/12" "$WORK/full2.log")
  n_done=$(grep -c "levels of n, .* on 2 ranks" "$WORK/full2.log")
  [ "$n_tree" -eq 1 ] && [ "$n_done" -eq 1 ] && ok "progress and final lines from rank 0 only" ||
    fail "progress under MPI: $n_tree tree lines, $n_done final lines: $(cat "$WORK/full2.log")"
fi

if [ "$fails" -ne 0 ]; then
  echo "$fails check(s) failed"
  exit 1
fi
echo "all MPI checks passed"
