#!/usr/bin/env bash
# A session's check of the GPU path at its commit, in one device call: the GPU tests (CPU/GPU
# parity of every term, the GPU flights through the service), the K=512 N=20 iteration with and
# without the primitive terms, and RUNS lockstep flights per evaluation track and reference on the
# cuda backend (every waypoint passed?). Expects .gpu/ (scripts/gpu_bundle.sh with gpu_tests,
# cuda_iteration_bench, mppi-server and mppi-experiment).
#   usage: [RUNS=10] bench/gpu_head_check.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
runs=${RUNS:-10}
source "$(dirname "$0")/gpu_stages.sh"
gpu_call_setup "$out"
gpu_tests_stage "$out"
iteration_pair_stage "$out"
echo "== flights on the cuda backend, $runs runs per track and reference"
experiment_server_start "$out"
experiment_stage "$out" flights 240 "$runs" --variants linear,primitive --no-plots --no-time-optimal \
  --track data/tracks/eval-1.json data/tracks/eval-2.json data/tracks/eval-3.json data/tracks/eval-4.json
server_stop
