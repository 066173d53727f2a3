#!/usr/bin/env bash
# Generates primitives on a Slurm cluster: a job array of generate.sbatch tasks (one shard of
# seeds each) and merge.sbatch after it, into OUT/primitives.db.
#   usage: deploy/slurm/submit.sh --out DIR [--tasks N] [--count C] [--first-seed S] [--model M]
#            [--cpus-per-task J] [--mppi-db PATH] [--wait] [-- more mppi-db generate flags]
#   e.g.   deploy/slurm/submit.sh --out /shared/gen --tasks 64 --count 16000 --cpus-per-task 4
# OUT must be visible to every node (and mppi-db installed on each, or given by --mppi-db).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out="" tasks=4 count=1000 first=1 model=thesis-sim cpus=1 tool=mppi-db wait=() extra=()
while (($#)); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --tasks) tasks=$2; shift 2 ;;
    --count) count=$2; shift 2 ;;
    --first-seed) first=$2; shift 2 ;;
    --model) model=$2; shift 2 ;;
    --cpus-per-task) cpus=$2; shift 2 ;;
    --mppi-db) tool=$2; shift 2 ;;
    --wait) wait=(--wait); shift ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n 2,8p "$0"; exit 0 ;;
    *) echo "submit.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ -n $out ]] || { echo "submit.sh: --out DIR is required (see --help)" >&2; exit 2; }
[[ $tasks =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: --tasks must be a positive integer" >&2; exit 2; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
export MPPI_OUT=$out MPPI_COUNT=$count MPPI_FIRST_SEED=$first MPPI_MODEL=$model MPPI_DB_TOOL=$tool
export MPPI_GENERATE_ARGS="${extra[*]}"
array=$(sbatch --parsable --array="0-$((tasks - 1))" --cpus-per-task="$cpus" --chdir="$out" --export=ALL \
  "$here/generate.sbatch")
array=${array%%;*}
echo "submit.sh: generate array $array: $tasks tasks over seeds $first..$((first + count - 1)) into $out/shard-*.db"
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes --chdir="$out" --export=ALL \
  "${wait[@]}" "$here/merge.sbatch")
echo "submit.sh: merge job ${merge%%;*} after it: $out/primitives.db"
