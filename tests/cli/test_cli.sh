#!/usr/bin/env bash
# End-to-end tests of the ploss command line against the interface of docs/CONFIG.md (keys, command line, outputs):
#   tests/cli/test_cli.sh PLOSS_BINARY REPO_DIR
# Small runs of each shipped config (file names, CSV headers, JSON keys), --set parsing and
# unknown-key refusal, non-empty DIR refused without --force, interrupt + resume equal to an
# uninterrupted run (bytes), thread count not changing the bytes, ploss plot making every figure.
set -uo pipefail
PLOSS=${1:?usage: test_cli.sh PLOSS_BINARY REPO_DIR}
REPO=${2:?usage: test_cli.sh PLOSS_BINARY REPO_DIR}
CONFIGS="$REPO/configs"
source "$(dirname "$0")/common.sh"

SMALL_S=(--set belief.particles=200 --set tree.root_observations=24 --set simplification.n=[60,30]
         --set simplification.repetitions=6)
SAMPLES_HEADER="n,pair,g,g_prime,g_simpl,g_simpl_prime,se,se_prime,l,u,l_prime,u_prime,loss,loss_bound"
CHAR_HEADER="n,delta,ploss_tdf,pbloss_tdf,beta"

contract() {  # contract DIR N_LEVELS PAIRS
  local d=$1 levels=$2 pairs=$3
  [[ -f $d/samples.csv && -f $d/characterization.csv && -f $d/summary.json && -f $d/tables.md ]] || return 1
  [[ $(head -1 "$d/samples.csv") == "$SAMPLES_HEADER" ]] || return 1
  [[ $(head -1 "$d/characterization.csv") == "$CHAR_HEADER" ]] || return 1
  [[ $(($(wc -l <"$d/samples.csv") - 1)) -eq $((levels * pairs)) ]] || return 1
  [[ ! -e $d/.ploss ]] || return 1
  /usr/bin/python3 - "$d/summary.json" "$levels" <<'PY' || return 1
import json, sys
s = json.load(open(sys.argv[1]))
for k in ["config", "seed", "threads", "ploss_version", "host", "rows", "time_total_s", "git_revision",
          "stream_contract_version"]:
    assert k in s, k
assert s["stream_contract_version"] >= 1
assert len(s["rows"]) == int(sys.argv[2])
row_keys = ["n", "delta_star", "ploss_tdf_half", "beta_half", "ploss_tdf_star", "beta_star", "ploss_tdf_zero",
            "beta_zero", "coverage", "coverage_prime", "time_original_s", "time_simplified_s", "time_bounds_s",
            "speedup_predicted", "speedup_measured"]
for r in s["rows"]:
    for k in row_keys:
        assert k in r, k
for sec in ["scenario", "belief", "tree", "simplification", "bounds", "characterization", "run", "policy"]:
    assert sec in s["config"], sec
PY
}

# 1. Each shipped config, at a small size.
expect_exit 0 "toy config runs" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/toy" -q --set simplification.n=[50,25] --set tree.root_observations=100 --set belief.particles=200
check "toy outputs follow the contract" contract "$WORK/toy" 2 100
# The order of simplification.n does not matter (docs/CONFIG.md): each level's rows are the same.
expect_exit 0 "toy with the levels reversed" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/toy_rev" -q --set simplification.n=[25,50] --set tree.root_observations=100 --set belief.particles=200
same_rows() { cmp -s <(grep "^$2," "$WORK/toy/$1" | sort) <(grep "^$2," "$WORK/toy_rev/$1" | sort) && [[ -n $(grep "^$2," "$WORK/toy/$1") ]]; }
check "reversed levels: the same samples per n" bash -c "$(declare -f same_rows); WORK='$WORK'; same_rows samples.csv 50 && same_rows samples.csv 25"
check "reversed levels: the same characterization per n" bash -c "$(declare -f same_rows); WORK='$WORK'; same_rows characterization.csv 50 && same_rows characterization.csv 25"
expect_exit 0 "scenario 1 config runs" -- "$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/s1" -q "${SMALL_S[@]}" --dump-beliefs 2
check "scenario 1 outputs follow the contract" contract "$WORK/s1" 2 24
check "beliefs dump has the contract's headers" bash -c "[[ \$(head -1 '$WORK/s1/beliefs/nodes.csv') == policy,pair,depth,node,parent,reward,a0,a1,z0,z1 && \$(head -1 '$WORK/s1/beliefs/particles.csv') == policy,pair,depth,node,set,index,weight,x0,x1 ]]"
expect_exit 0 "scenario 2 config runs" -- "$PLOSS" run "$CONFIGS/beacons_scenario2.toml" --out "$WORK/s2" -q "${SMALL_S[@]}"
check "scenario 2 outputs follow the contract" contract "$WORK/s2" 2 24
check "tables.md has the paper's tables" bash -c "grep -q 'tbl:suboptimality' '$WORK/s1/tables.md' && grep -q 'tbl:run_times' '$WORK/s1/tables.md'"

# 2. Threads do not change the bytes.
expect_exit 0 "scenario 1 with 1 thread" -- "$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/s1_t1" -q "${SMALL_S[@]}" --threads 1
check "1 and 2 threads: same samples.csv" cmp -s "$WORK/s1/samples.csv" "$WORK/s1_t1/samples.csv"
check "1 and 2 threads: same characterization.csv" cmp -s "$WORK/s1/characterization.csv" "$WORK/s1_t1/characterization.csv"
expect_exit 0 "another seed" -- "$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/s1_seed" -q "${SMALL_S[@]}" --seed 2
check "another seed gives other samples" bash -c "! cmp -s '$WORK/s1/samples.csv' '$WORK/s1_seed/samples.csv'"

# 3. --set parsing and refusals.
expect_exit 2 "unknown --set key refused" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/bad1" --set tree.hieght=3
check "unknown key message names it" err_has "unknown key 'tree.hieght'"
check "no directory left behind on bad input" test ! -e "$WORK/bad1"
expect_exit 2 "--set without = refused" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/bad2" --set belief.particles
expect_exit 2 "--set wrong type refused" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/bad3" --set belief.particles=many
check "type error says what is allowed" err_has "expected an integer"
printf '[tree]\nhorizon = 3\nbogus = 1\n' >"$WORK/bad.toml"
expect_exit 2 "unknown key in a file refused" -- "$PLOSS" run "$WORK/bad.toml" --out "$WORK/bad4"
check "message names file, line and key" err_has "bad.toml:3:[0-9]*: unknown key 'tree.bogus'"
printf '[tree\nhorizon = 3\n' >"$WORK/broken.toml"
expect_exit 2 "TOML syntax error refused" -- "$PLOSS" run "$WORK/broken.toml" --out "$WORK/bad5"
check "syntax error names the line" err_has "broken.toml:1:"
expect_exit 2 "missing config refused" -- "$PLOSS" run "$WORK/none.toml" --out "$WORK/bad6"
expect_exit 2 "bad --threads refused" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/bad7" --threads 0
expect_exit 2 "unknown flag refused" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/bad8" --frobnicate
expect_exit 0 "--set list value accepted" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/set_ok" -q --set 'simplification.n=[40]' --set belief.particles=100 --set tree.root_observations=50 --set simplification.operator=b
check "--set values reach the resolved config" bash -c "grep -q '\"operator\": \"b\"' '$WORK/set_ok/summary.json'"

# 4. Existing DIR.
expect_exit 2 "non-empty DIR refused without --force" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/toy" -q
check "refusal says how to proceed" err_has "--force"
touch "$WORK/toy/keep-me.txt"
expect_exit 0 "--force replaces the outputs" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/toy" -q --force --set simplification.n=[50] --set tree.root_observations=100 --set belief.particles=200
check "--force keeps files that are not ploss's" test -f "$WORK/toy/keep-me.txt"
expect_exit 2 "--resume on a directory of another config refused" -- "$PLOSS" run "$CONFIGS/toy.toml" --out "$WORK/s1" --resume

# 5. Interrupt and resume: SIGTERM once the trees are checkpointed, then --resume (other thread
# count): the same bytes as the uninterrupted run.
LONG=(--set belief.particles=400 --set tree.root_observations=80 --set simplification.n=[150,100]
      --set simplification.repetitions=20)
"$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/full" -q "${LONG[@]}" --threads 2 || fail "uninterrupted run"
"$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/int" -q "${LONG[@]}" --threads 1 &
pid=$!
for _ in $(seq 1 600); do [[ -f $WORK/int/.ploss/checkpoint.bin ]] && break; sleep 0.05; done
kill -TERM $pid
wait $pid
rc=$?
check "SIGTERM exits 143" test $rc -eq 143
check "interrupted run keeps a checkpoint and no final files" bash -c "[[ -f '$WORK/int/.ploss/checkpoint.bin' && ! -e '$WORK/int/samples.csv' ]]"
expect_exit 0 "--resume continues" -- "$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/int" -q "${LONG[@]}" --threads 2 --resume
check "resumed samples.csv equals uninterrupted" cmp -s "$WORK/full/samples.csv" "$WORK/int/samples.csv"
check "resumed characterization.csv equals uninterrupted" cmp -s "$WORK/full/characterization.csv" "$WORK/int/characterization.csv"

# kill -9 at any moment: checkpoints are written to a temporary name and renamed, so --resume
# still works and gives the same bytes.
"$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/k9" -q "${LONG[@]}" --threads 2 &
pid=$!
for _ in $(seq 1 600); do [[ -f $WORK/k9/.ploss/checkpoint.bin ]] && break; sleep 0.05; done
sleep 0.3
kill -9 $pid
wait $pid 2>/dev/null
expect_exit 0 "--resume after kill -9" -- "$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/k9" -q "${LONG[@]}" --threads 1 --resume
check "after kill -9, resumed samples.csv equals uninterrupted" cmp -s "$WORK/full/samples.csv" "$WORK/k9/samples.csv"

# Stopped before the first checkpoint (only .ploss/config.toml on disk): --resume starts again,
# so that a batch script may always pass --resume; a directory with other files is still refused.
mkdir -p "$WORK/early/.ploss" && cp "$WORK/int/.ploss/config.toml" "$WORK/early/.ploss/" 2>/dev/null ||
  echo 'x' > "$WORK/early/.ploss/config.toml"
expect_exit 0 "--resume before any checkpoint starts from the beginning" -- "$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/early" "${LONG[@]}" --threads 2 --resume
check "it says so" err_has "starting from the beginning"
check "and gives the uninterrupted bytes" cmp -s "$WORK/full/samples.csv" "$WORK/early/samples.csv"
mkdir -p "$WORK/early2/.ploss" && touch "$WORK/early2/notes.txt"
expect_exit 2 "--resume on a directory with other files and no checkpoint is refused" -- "$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/early2" "${LONG[@]}" --resume
check "the refusal names the checkpoint" err_has "holds no ploss checkpoint"

# Size: a config whose memory need exceeds the machine is refused before it starts.
expect_exit 2 "a run too large for memory is refused" -- "$PLOSS" run "$CONFIGS/beacons_scenario1.toml" --out "$WORK/huge" --set belief.particles=200000000
check "the refusal gives the estimate and the limit" err_has "GiB of memory"
check "no directory left behind by the refusal" test ! -e "$WORK/huge"

# 6. Figures.
expect_exit 0 "ploss plot" -- "$PLOSS" plot "$WORK/s1"
for f in loss_histograms characterization action_consistency run_times realisation; do
  check "figure $f.png" test -s "$WORK/s1/figures/$f.png"
done
expect_exit 2 "ploss plot on a non-run directory" -- "$PLOSS" plot "$WORK/bad.toml"

# 7. Help and version.
for cmd in "--help" "run --help" "plot --help" "--version"; do
  expect_exit 0 "ploss $cmd" -- $PLOSS $cmd
done

finish
