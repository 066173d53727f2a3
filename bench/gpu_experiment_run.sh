#!/usr/bin/env bash
# One device call for issue 11's GPU figures: GPU tests (parity of the primitive terms and of
# every obstacle shape on every kernel configuration, mixed batches, primitive-guided flight),
# K=512 N=20 with and without the primitive terms interleaved, and mppi-experiment on the cuda
# backend: A = the defaults (all four variants), B = the tuned primitive weights (linear vs
# primitive). Expects .gpu/ (scripts/gpu_bundle.sh).   usage: [RUNS=100] bench/gpu_experiment_run.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
runs=${RUNS:-100}
mkdir -p "$out"
export LD_LIBRARY_PATH=$PWD/.gpu/lib
bin=.gpu/bin
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv 2>&1 | tee "$out/device.txt"
source "$(dirname "$0")/gpu_stages.sh"
gpu_tests_stage "$out"
iteration_pair_stage "$out"
$bin/mppi-server --backend cuda --primitive-db data/primitives.db --listen 127.0.0.1:50061 --metrics "" \
  --executor-threads 64 >"$out/server.log" 2>&1 &
server=$!
sleep 3
[[ -z ${SKIP_A:-} ]] && echo "== experiment A: defaults, $runs runs" && timeout ${TIMEOUT_A:-200} $bin/mppi-experiment --server 127.0.0.1:50061 --backend cuda --runs "$runs" --parallel 32 \
  --out "$out/experiment-defaults" > "$out/experiment-defaults.txt" 2>"$out/experiment-defaults.err"
tail -30 "$out/experiment-defaults.txt"; tail -2 "$out/experiment-defaults.err"
# TUNED: settings sets separated by ';', each flown linear vs primitive as experiment B1, B2, ...
IFS=';' read -ra tuned_sets <<< "${TUNED:-}"
[[ ${#tuned_sets[@]} -eq 0 ]] && tuned_sets=("")
i=0
for tuned in "${tuned_sets[@]}"; do
  i=$((i + 1))
  echo "== experiment B$i: $tuned, $runs runs"
  timeout ${TIMEOUT_B:-150} $bin/mppi-experiment --server 127.0.0.1:50061 --backend cuda --runs "$runs" --parallel 32 \
    --variants linear,primitive $tuned --out "$out/experiment-tuned-$i" > "$out/experiment-tuned-$i.txt" 2>"$out/experiment-tuned-$i.err"
  tail -20 "$out/experiment-tuned-$i.txt"; tail -2 "$out/experiment-tuned-$i.err"
done
kill $server; wait $server 2>/dev/null
rm -f "$out"/experiment-*/paths.csv.gz; gzip -f "$out"/experiment-*/paths.csv 2>/dev/null
