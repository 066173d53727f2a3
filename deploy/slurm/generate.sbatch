#!/usr/bin/env bash
#SBATCH --job-name=mppi-generate
#SBATCH --cpus-per-task=1
#SBATCH --output=mppi-generate-%A_%a.out
# Alg. 3 as a Slurm job array: task i of n solves the seeds whose offset from the first seed is
# i mod n into its own file, $MPPI_OUT/shard-i.db (a shard per task: no two tasks write one
# SQLite file, and a failed task is rerun alone; generate resumes, skipping finished seeds).
# Submit with deploy/slurm/submit.sh, which also queues merge.sbatch after the array.
#   environment: MPPI_OUT (shared folder), MPPI_COUNT, MPPI_FIRST_SEED, MPPI_MODEL,
#                MPPI_DB_TOOL (mppi-db on every node), MPPI_GENERATE_ARGS (more generate flags)
set -euo pipefail
: "${MPPI_OUT:?MPPI_OUT: the shared output folder}"
tool=${MPPI_DB_TOOL:-mppi-db}
i=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=0-N)}
n=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX - SLURM_ARRAY_TASK_MIN + 1))}
shard=$MPPI_OUT/shard-$i.db
read -r -a extra <<< "${MPPI_GENERATE_ARGS:-}"
"$tool" --db "$shard" init --model "${MPPI_MODEL:-thesis-sim}"
"$tool" --db "$shard" generate --model "${MPPI_MODEL:-thesis-sim}" --count "${MPPI_COUNT:-1000}" \
  --first-seed "${MPPI_FIRST_SEED:-1}" --shard "$i/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" "${extra[@]}"
