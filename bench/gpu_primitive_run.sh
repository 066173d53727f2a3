#!/usr/bin/env bash
# The primitive reference's GPU checks in one go, for the device machine (issue 11): GPU tests
# (parity of the c^pi and Eq. 4.9 terms on every kernel configuration, mixed batches, the
# primitive-guided flight), K=512 N=20 with and without the primitive terms interleaved, and
# primitive-guided flights of the evaluation tracks through mppi-server on the cuda backend with
# per-step CSV logs (the steps that queried the database are the rows whose primitive_id changed).
#   usage: [RUNS=100] bench/gpu_primitive_run.sh [OUT_DIR]   (expects .gpu/ from scripts/gpu_bundle.sh;
#          RUNS also runs mppi-experiment with that many runs per track and variant)
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
mkdir -p "$out"
export LD_LIBRARY_PATH=$PWD/.gpu/lib
bin=.gpu/bin
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv 2>&1 | tee "$out/device.txt"
echo "== gpu_tests"
timeout 300 $bin/gpu_tests 2>&1 | grep -vE "^20[0-9-]+T" | tee "$out/gpu_tests.txt" |
  grep -E "OK \]|FAILED|PASSED|SKIPPED|Failure|error" | head -60
echo "== K=512 N=20, linear vs primitive terms, interleaved"
for round in 1 2 3; do
  for variant in linear primitive; do
    flag=""; [[ $variant == primitive ]] && flag="--primitive-terms"
    timeout 120 $bin/cuda_iteration_bench --iterations 3000 --rollouts 512 --horizons 20 $flag 2>&1 |
      tee "$out/iteration-$variant-$round.txt" | grep -E "^\| 512" | sed "s/^/$variant $round /"
  done
done
echo "== primitive-guided flights on the cuda backend"
$bin/mppi-server --backend cuda --primitive-db data/primitives.db --listen 127.0.0.1:50061 \
  >"$out/server.log" 2>&1 &
server=$!
sleep 3
for reference in linear primitive; do
  mkdir -p "$out/flights-$reference"
  timeout 200 $bin/mppi-sim --server 127.0.0.1:50061 --backend cuda --reference $reference \
    --track data/tracks/eval-1.json data/tracks/eval-2.json data/tracks/eval-3.json data/tracks/eval-4.json \
    --runs 3 --csv-dir "$out/flights-$reference" 2>&1 | tee "$out/sim-$reference.txt" | tail -12
done
if [[ -n ${RUNS:-} ]]; then
  echo "== mppi-experiment, $RUNS runs per track and variant, cuda backend"
  timeout ${EXPERIMENT_TIMEOUT:-300} $bin/mppi-experiment --server 127.0.0.1:50061 --backend cuda --runs "$RUNS" \
    --parallel ${PARALLEL:-16} --out "$out/experiment" 2>&1 | tail -40
fi
kill $server; wait $server 2>/dev/null
echo "== steps that queried the database (primitive_id changed) vs all steps, solve_us"
python3 - "$out" <<'PY'
import csv, glob, sys
def pct(xs, q):
    xs = sorted(xs); return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float('nan')
every, queried = [], []
for path in sorted(glob.glob(sys.argv[1] + "/flights-primitive/*.csv")):
    last = None
    for row in csv.DictReader(open(path)):
        solve = float(row["solve_us"]); every.append(solve)
        if row["primitive_id"] != last and last is not None: queried.append(solve)
        last = row["primitive_id"]
print(f"all steps {len(every)}: p50 {pct(every,.5):.0f} us p99 {pct(every,.99):.0f} us")
print(f"query steps {len(queried)}: p50 {pct(queried,.5):.0f} us p99 {pct(queried,.99):.0f} us max {max(queried) if queried else 0:.0f} us")
PY
