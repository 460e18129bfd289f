#!/usr/bin/env bash
# A/B of two builds' Google Benchmarks in one call: alternates A's and B's ploss_bench ROUNDS
# times (pinned to one CPU: the two vCPUs of a shared machine can differ by a third) and prints
# each benchmark's minimum real time per build.
#   bench/ab.sh A_BUILD_DIR B_BUILD_DIR FILTER [ROUNDS]
# Environment: MT (--benchmark_min_time, default 0.2), CPU (default 1).
# FILTER must not mix benchmarks with and without user counters (BM_SimplifiedHistoryBatched's
# evals/s beside BM_Step*): Google Benchmark's CSV reporter aborts on it; run them separately.
set -euo pipefail
[[ $# -ge 3 ]] || { sed -n 2,8p "$0" >&2; exit 2; }
A=$1 B=$2 F=$3 R=${4:-4}
for dir in "$A" "$B"; do
  [[ -x $dir/bench/ploss_bench ]] || { echo "ab.sh: no $dir/bench/ploss_bench" >&2; exit 2; }
done
out=$(mktemp) err=$(mktemp)
trap 'rm -f "$out" "$err"' EXIT
for _ in $(seq "$R"); do
  for side in A B; do
    dir=$A; [[ $side == B ]] && dir=$B
    if ! taskset -c "${CPU:-1}" "$dir/bench/ploss_bench" --benchmark_filter="$F" --benchmark_min_time="${MT:-0.2}" \
        --benchmark_format=csv >"$out" 2>"$err"; then
      echo "ab.sh: $dir/bench/ploss_bench failed (side $side); its last words:" >&2
      tail -3 "$err" >&2
      exit 1
    fi
    grep '^"BM' "$out" | awk -F, -v s="$side" '{print s, $1, $3}'
  done
done | awk '{k=$1" "$2; if(!(k in m) || $3<m[k]) m[k]=$3} END {for (k in m) print k, m[k]}' | sort -k2,2 -k1,1
