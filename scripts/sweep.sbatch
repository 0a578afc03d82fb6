#!/bin/bash
#SBATCH --job-name=paddysim-sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=4
#SBATCH --output=paddysim-sweep-%A_%a.log
# One shard of a sweep per array task: `sbatch sweep.sbatch`, then
# `paddysim merge runs/shard-* --out runs/merged`. Settings, from the environment that
# sbatch passes on: SWEEP (the sweep file, default tuning.json), RUNS (default runs),
# SHARDS (N of --shard K/N, default 16: the size of the whole array, so that a task
# resubmitted alone with `sbatch --array=K` still runs shard K/N; set it when --array
# changes). paddysim must be on PATH. A task that failed or was cancelled is resubmitted
# with `sbatch --array=K sweep.sbatch`: its directory resumes and skips what is done.
set -euo pipefail
task="${SLURM_ARRAY_TASK_ID:?run me with sbatch, as an array job}"
shards="${SHARDS:-16}"
paddysim sweep "${SWEEP:-tuning.json}" --out "${RUNS:-runs}/shard-${task}" \
  --shard "${task}/${shards}" --threads "${SLURM_CPUS_PER_TASK:-1}"
