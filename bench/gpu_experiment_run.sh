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
experiment_server_start "$out"
if [[ -z ${SKIP_A:-} ]]; then
  echo "== experiment A: defaults, $runs runs"
  experiment_stage "$out" experiment-defaults "${TIMEOUT_A:-200}" "$runs"
fi
# TUNED: settings sets separated by ';', each flown linear vs primitive as experiment B1, B2, ...
IFS=';' read -ra tuned_sets <<< "${TUNED:-}"
[[ ${#tuned_sets[@]} -eq 0 ]] && tuned_sets=("")
i=0
for tuned in "${tuned_sets[@]}"; do
  i=$((i + 1))
  echo "== experiment B$i: $tuned, $runs runs"
  # shellcheck disable=SC2086  # the set is a list of flags
  experiment_stage "$out" "experiment-tuned-$i" "${TIMEOUT_B:-150}" "$runs" --variants linear,primitive $tuned
done
server_stop
