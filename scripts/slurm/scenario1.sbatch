#!/bin/bash
# ploss on a Slurm cluster (docs/CLUSTER.md): scenario 1 at the paper's settings on 4 nodes, one
# MPI rank per node, every core of a node one OpenMP thread of its rank.
#
#   sbatch scripts/slurm/scenario1.sbatch                       configs/beacons_scenario1.toml
#   PLOSS_CONFIG=configs/beacons_scenario2.toml sbatch scripts/slurm/scenario1.sbatch
#   sbatch --nodes=2 --cpus-per-task=40 scripts/slurm/scenario1.sbatch --set belief.particles=3000
#
# Safe to requeue and to hit the time limit: Slurm's SIGTERM stops every rank within seconds with
# the finished stages checkpointed in $PLOSS_OUT/.ploss, and the script always passes --resume,
# so the next submission continues (with any number of nodes) and writes the same bytes.
#SBATCH --job-name=ploss-scenario1
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=00:30:00
#SBATCH --output=ploss-%x-%j.log
#SBATCH --requeue
set -euo pipefail

PLOSS=${PLOSS:-ploss}                                   # the ploss binary (built with PLOSS_WITH_MPI)
PLOSS_CONFIG=${PLOSS_CONFIG:-configs/beacons_scenario1.toml}
PLOSS_OUT=${PLOSS_OUT:-results/scenario1}
# srun starts the ranks through the cluster's PMI; where Slurm has no PMIx/PMI2 plugin for Open
# MPI, use Open MPI's launcher inside the allocation instead:
#   PLOSS_LAUNCH="mpirun --map-by ppr:1:node --bind-to none"
PLOSS_LAUNCH=${PLOSS_LAUNCH:-srun --mpi=pmix --cpu-bind=none}
THREADS=${SLURM_CPUS_PER_TASK:-1}

export OMP_PROC_BIND=close OMP_PLACES=cores             # the rank's threads on its node's cores
echo "ploss: $SLURM_JOB_NUM_NODES nodes x $THREADS threads, config $PLOSS_CONFIG, out $PLOSS_OUT"
# shellcheck disable=SC2086  # PLOSS_LAUNCH is a command with its options
exec $PLOSS_LAUNCH "$PLOSS" run "$PLOSS_CONFIG" --out "$PLOSS_OUT" --threads "$THREADS" --resume "$@"
