#!/usr/bin/env bash
#SBATCH --job-name=mppi-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=mppi-merge-%j.out
# Joins the shards of a generate array into $MPPI_OUT/primitives.db (mppi-db merge: no
# duplicates, provenance and the generation log kept, integrity checked). Queued by submit.sh
# with --dependency=afterok on the array, so it runs once every shard is complete.
set -euo pipefail
: "${MPPI_OUT:?MPPI_OUT: the shared output folder}"
tool=${MPPI_DB_TOOL:-mppi-db}
shopt -s nullglob
shards=("$MPPI_OUT"/shard-*.db)
((${#shards[@]})) || { echo "merge.sbatch: no shard-*.db in $MPPI_OUT" >&2; exit 1; }
"$tool" --db "${MPPI_MERGED:-$MPPI_OUT/primitives.db}" merge "${shards[@]}"
