#!/usr/bin/env bash
# `mppi-server --cuda-no-split` on the GPU box: the GPU tests, the iteration with and without
# split rollouts, then the same flights against a server with split rollouts (the default) and
# one without. Split and one-rollout-a-thread kernels give the same bits
# (SplitAndOneRolloutAThreadGiveTheSameBits), so lockstep flights must come out the same, run by
# run. Expects .gpu/ (scripts/gpu_bundle.sh with mppi-server and mppi-experiment).
#   usage: [RUNS=10] bench/gpu_no_split_run.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
runs=${RUNS:-10}
source "$(dirname "$0")/gpu_stages.sh"
gpu_call_setup "$out"
gpu_tests_stage "$out"
echo "== K=512 N=20 primitive terms, split vs --no-split, interleaved (median us)"
iteration_ab_stage "$out" 3 split "--primitive-terms" no-split "--primitive-terms --no-split"
tracks=(--track data/tracks/eval-1.json data/tracks/eval-2.json data/tracks/eval-3.json data/tracks/eval-4.json)
for variant in split no-split; do
  echo "== flights, server $variant, $runs runs per track and variant"
  flags=(); [[ $variant == no-split ]] && flags=(--cuda-no-split)
  experiment_server_start "$out" "server-$variant" "${flags[@]}"
  experiment_stage "$out" "$variant" 200 "$runs" --variants linear,primitive "${tracks[@]}" --no-plots --no-time-optimal
  server_stop
  grep -m3 -iE "split|backend" "$out/server-$variant.log"
done
echo "== run by run: split against no-split (runs.csv, every column but the solve times)"
python3 - "$out" <<'PY'
import csv, sys
out = sys.argv[1]
def rows(name):
    return {(r['track'], r['variant'], r['run']): r for r in csv.DictReader(open(f"{out}/{name}/runs.csv"))}
a, b = rows('split'), rows('no-split')
skip = {'solve_p50_us', 'solve_p99_us'}
differ = [k for k in a if k not in b or any(a[k][c] != b[k][c] for c in a[k] if c not in skip)]
print(f"{len(a)} runs with split rollouts, {len(b)} without; {len(differ)} differ", *differ[:5])
PY
