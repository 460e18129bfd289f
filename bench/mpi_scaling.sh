#!/usr/bin/env bash
# Strong scaling over MPI ranks x OpenMP threads of one run (default: scenario 1 at the paper's
# settings, configs/beacons_scenario1.toml), and the check that every layout writes the same
# samples.csv and characterization.csv as the single process. Figures: docs/CLUSTER.md.
#
#   bench/mpi_scaling.sh                          build/default/bin/ploss; layouts "1x1 1x2 2x1"
#   bench/mpi_scaling.sh build/ci/bin/ploss 1x2 2x1 3x1
#   PLOSS_SCALING_SET="tree.root_observations=50" bench/mpi_scaling.sh   a tenth of the pairs
#
# A layout RxT is R ranks (no mpirun when R = 1) with T threads each. Ranks run unbound
# (--bind-to none) so that each can use its T threads. Prints a Markdown table: wall time, the
# run's stage times from summary.json, each rank's busy time and the load imbalance
# max(busy) / mean(busy).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ploss=${1:-$here/build/default/bin/ploss}
shift || true
layouts=("$@")
[[ ${#layouts[@]} -gt 0 ]] || layouts=(1x1 1x2 2x1)
config=${PLOSS_SCALING_CONFIG:-$here/configs/beacons_scenario1.toml}
out_root=${PLOSS_SCALING_DIR:-$(mktemp -d /tmp/ploss_mpi_scaling.XXXXXX)}
mkdir -p "$out_root"
[[ -x $ploss ]] || { echo "mpi_scaling: no executable $ploss" >&2; exit 2; }
command -v mpirun > /dev/null || { echo "mpi_scaling: needs mpirun (scripts/install-deps installs Open MPI)" >&2; exit 2; }
sets=()
for kv in ${PLOSS_SCALING_SET:-}; do sets+=(--set "$kv"); done

echo "mpi_scaling: $ploss on $(nproc) CPUs ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')), outputs in $out_root" >&2
rows=()
ref=""
for lay in "${layouts[@]}"; do
  r=${lay%x*}
  t=${lay#*x}
  dir=$out_root/$lay
  rm -rf "$dir"
  cmd=("$ploss" run "$config" --out "$dir" --threads "$t" --quiet "${sets[@]}")
  [[ $r -gt 1 ]] && cmd=(mpirun --allow-run-as-root --oversubscribe --bind-to none -np "$r" "${cmd[@]}")
  echo "mpi_scaling: ${cmd[*]}" >&2
  start=$(date +%s.%N)
  "${cmd[@]}"
  wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  same=yes
  if [[ -z $ref ]]; then
    ref=$dir
  elif ! cmp -s "$ref/samples.csv" "$dir/samples.csv" || ! cmp -s "$ref/characterization.csv" "$dir/characterization.csv"; then
    same=NO
  fi
  rows+=("$(/usr/bin/python3 - "$dir/summary.json" "$lay" "$wall" "$same" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
p = s.get("parallel", {"per_rank": [], "load_imbalance": 1.0})
simpl = sum(r["time_simplified_s"] for r in s["rows"])
busy = " / ".join(f"{r['busy_s']:.1f}" for r in p["per_rank"])
print(f"| {sys.argv[2]} | {sys.argv[3]} | {s['time_tree_s']:.1f} | {s['time_original_s']:.1f} | {simpl:.1f} | "
      f"{busy} | {p['load_imbalance']:.3f} | {sys.argv[4]} |")
EOF
)")
  echo "mpi_scaling: $lay: $wall s" >&2
done

echo
echo "| ranks x threads | wall (s) | trees (s) | original returns (s) | simplified, all n (s) | busy per rank (s) | imbalance | same bytes as ${layouts[0]} |"
echo "|---|---:|---:|---:|---:|---|---:|---|"
printf '%s\n' "${rows[@]}"
