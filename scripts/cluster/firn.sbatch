#!/bin/bash
# A hybrid Firn run on a Slurm cluster: MPI ranks across the nodes, OpenMP threads within each
# rank (docs/cluster.md). Submit with: sbatch scripts/cluster/firn.sbatch scenes/SCENE.lua [--set k=v ...]
#SBATCH --job-name=firn
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=8        # ranks per node: one per socket or NUMA domain is a good start
#SBATCH --cpus-per-task=4          # OpenMP threads per rank
#SBATCH --time=24:00:00
#SBATCH --output=firn-%j.log
#SBATCH --signal=B:USR1@300        # 5 minutes before the limit: checkpoint and stop (docs/cluster.md)
set -euo pipefail
scene=${1:?usage: sbatch firn.sbatch SCENE.lua [firn run options]}
shift
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
export OMP_PROC_BIND=close OMP_PLACES=cores
export OMP_WAIT_POLICY=passive
out=${FIRN_OUT:-out/$(basename "$scene" .lua)-$SLURM_JOB_ID}
# srun starts one firn per task; each knows its rank from Slurm's PMI. --cpu-bind gives each rank
# its own cores for its threads (without it a rank's threads can share one core).
# SIGUSR1 to this script (the --signal above) goes on to every rank: they checkpoint at one step
# and exit with 138. Resubmit with FIRN_OUT set to the same folder and --resume "$FIRN_OUT".
srun --cpu-bind=cores firn run "$scene" --threads "$OMP_NUM_THREADS" --out "$out" "$@" &
run=$!
trap 'kill -USR1 "$run"' USR1
while ! wait "$run"; do
  status=$?
  # wait returns early (status > 128) when the trap ran; the run is still writing its checkpoint.
  kill -0 "$run" 2>/dev/null || exit "$status"
done
