#!/bin/bash
# A dfstab study as a Slurm job array: each array task runs one shard of the cases.
#
#   sbatch --array=0-63 examples/slurm/study.sbatch STUDY.toml OUT_DIR
#   # when every task has finished (or: sbatch --dependency=afterok:JOBID ...):
#   dfstab merge OUT_DIR
#
# dfstab reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT and runs shard
# K = ID - MIN + 1 of N = COUNT into OUT_DIR/shards/ (use --array=MIN-MAX without a step). OUT_DIR
# must be on a file system every node sees. A shard whose output is complete is skipped, so a
# failed array can simply be resubmitted with the same command; `dfstab merge` names any shard
# still missing. Set DFSTAB to the binary if it is not on PATH; each task uses the CPUs it is
# given (RAYON_NUM_THREADS follows SLURM_CPUS_PER_TASK).
#SBATCH --job-name=dfstab-study
#SBATCH --cpus-per-task=1
#SBATCH --output=dfstab-study-%A_%a.out
set -euo pipefail
study=${1:?usage: sbatch --array=0-N study.sbatch STUDY.toml OUT_DIR}
out=${2:?usage: sbatch --array=0-N study.sbatch STUDY.toml OUT_DIR}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
exec "${DFSTAB:-dfstab}" study "$study" --out "$out" --quiet
