#!/bin/bash
# A hybrid Firn run on a Slurm cluster: MPI ranks across the nodes, OpenMP threads within each
# rank (docs/cluster.md). Submit with: sbatch scripts/cluster/firn.sbatch scenes/SCENE.lua [--set k=v ...]
#SBATCH --job-name=firn
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=8        # ranks per node: one per socket or NUMA domain is a good start
#SBATCH --cpus-per-task=4          # OpenMP threads per rank
#SBATCH --time=24:00:00
#SBATCH --output=firn-%j.log
set -euo pipefail
scene=${1:?usage: sbatch firn.sbatch SCENE.lua [firn run options]}
shift
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
export OMP_PROC_BIND=close OMP_PLACES=cores
export OMP_WAIT_POLICY=passive
out=${FIRN_OUT:-out/$(basename "$scene" .lua)-$SLURM_JOB_ID}
# srun starts one firn per task; each knows its rank from Slurm's PMI. --cpu-bind gives each rank
# its own cores for its threads (without it a rank's threads can share one core).
srun --cpu-bind=cores firn run "$scene" --threads "$OMP_NUM_THREADS" --out "$out" "$@"
