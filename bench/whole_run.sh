#!/usr/bin/env bash
# Times the whole of scenario 1 at the paper's settings (configs/beacons_scenario1.toml: N = 1500,
# n in {175, ..., 25}, m = 50, 500 pairs, L = 12) with 1 and 2 threads: wall time and peak memory
# from /usr/bin/time -v, the run's own stage times from summary.json, and the 1 -> 2 speedup.
# Figures: docs/PERFORMANCE.md. A run takes minutes.
#
#   bench/whole_run.sh                          build/default/bin/ploss, threads "1 2"
#   bench/whole_run.sh build/ci/bin/ploss 2     another binary, only 2 threads
#   PLOSS_WHOLE_RUN_SET="tree.root_observations=50" bench/whole_run.sh   a tenth of the pairs
#
# Prints a Markdown table; keeps each run's outputs under $PLOSS_WHOLE_RUN_DIR (default: a new
# directory under /tmp) and checks that the runs' samples.csv are byte-identical.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ploss=${1:-$here/build/default/bin/ploss}
shift || true
threads=("$@")
[[ ${#threads[@]} -gt 0 ]] || threads=(1 2)
config=$here/configs/beacons_scenario1.toml
out_root=${PLOSS_WHOLE_RUN_DIR:-$(mktemp -d /tmp/ploss_whole_run.XXXXXX)}
mkdir -p "$out_root"
[[ -x $ploss ]] || { echo "whole_run: no executable $ploss (cmake --build --preset default)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "whole_run: needs GNU time (/usr/bin/time, Debian package 'time')" >&2; exit 2; }

sets=()
for kv in ${PLOSS_WHOLE_RUN_SET:-}; do sets+=(--set "$kv"); done

echo "whole_run: $ploss on $(nproc) CPUs ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')), outputs in $out_root" >&2
declare -A wall rss total
for t in "${threads[@]}"; do
  dir=$out_root/threads$t
  rm -rf "$dir"
  log=$out_root/time_threads$t.txt
  echo "whole_run: ploss run $config --threads $t ${sets[*]:-} ..." >&2
  /usr/bin/time -v "$ploss" run "$config" --out "$dir" --threads "$t" --quiet "${sets[@]}" 2>"$log"
  # "Elapsed (wall clock) time (h:mm:ss or m:ss): 1:23.45"
  w=$(sed -n 's/.*Elapsed (wall clock) time.*: //p' "$log")
  wall[$t]=$(awk -v w="$w" 'BEGIN { n = split(w, p, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + p[i]; printf "%.1f", s }')
  rss[$t]=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$log")
  total[$t]=$(/usr/bin/python3 -c "import json,sys; print(f\"{json.load(open(sys.argv[1]))['time_total_s']:.1f}\")" "$dir/summary.json")
  echo "whole_run: threads $t: ${wall[$t]} s wall, peak RSS ${rss[$t]} KB" >&2
done

echo
echo "| threads | wall time (s) | time_total_s in summary.json | peak memory (MiB) |"
echo "|---:|---:|---:|---:|"
for t in "${threads[@]}"; do
  printf '| %s | %s | %s | %.0f |\n' "$t" "${wall[$t]}" "${total[$t]}" "$(awk -v k="${rss[$t]}" 'BEGIN { print k / 1024 }')"
done
first=${threads[0]}
for t in "${threads[@]:1}"; do
  awk -v a="${wall[$first]}" -v b="${wall[$t]}" -v t="$t" -v f="$first" \
    'BEGIN { printf "\nspeedup %s -> %s threads (wall): %.2fx\n", f, t, a / b }'
  if cmp -s "$out_root/threads$first/samples.csv" "$out_root/threads$t/samples.csv"; then
    echo "samples.csv byte-identical for $first and $t threads"
  else
    echo "samples.csv DIFFERS between $first and $t threads" >&2
    exit 1
  fi
done
echo
echo "per n (last run): time_original_s, time_simplified_s, speedup predicted / measured"
/usr/bin/python3 - "$out_root/threads${threads[-1]}/summary.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
print("| n | original (s) | simplified (s) | speedup predicted | speedup measured |")
print("|---:|---:|---:|---:|---:|")
for r in d["rows"]:
    print(f"| {r['n']} | {r['time_original_s']:.1f} | {r['time_simplified_s']:.1f} | {r['speedup_predicted']:.1f} | {r['speedup_measured']:.1f} |")
EOF
