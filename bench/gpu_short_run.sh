#!/usr/bin/env bash
# Everything issue 11 and 12 need from a GPU, in priority order, for one device call when little
# device time is left (each stage's files stay under OUT if the call is cut short): GPU tests
# (parity of the primitive terms and every obstacle shape), the K=512 N=20 iteration pair, one
# healthy drone (and 64) beside four abusive sessions, the 100-run experiment (linear vs primitive,
# lead 2 m), and a soak of SOAK_S seconds (64 drones, K=512 N=40).
# Expects .gpu/ (scripts/gpu_bundle.sh).    usage: [RUNS=100] [SOAK_S=180] bench/gpu_short_run.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
runs=${RUNS:-100}
soak_s=${SOAK_S:-180}
source "$(dirname "$0")/gpu_stages.sh"
gpu_call_setup "$out"
gpu_tests_stage "$out"
iteration_pair_stage "$out"
abusive_stage "$out"
echo "== experiment: linear vs primitive (lead 2 m), $runs runs"
experiment_server_start "$out"
# Both references with the same settings: the horizon in 20 steps of 0.02 s, lambda 10, lead 2 m
# (docs/primitive-reference.md, third sweep); EXPERIMENT_ARGS replaces them.
read -r -a experiment_args <<< "${EXPERIMENT_ARGS:---step-s 0.02 --horizon-steps 20 --lambda 10 --reference-max-lead-m 2}"
experiment_stage "$out" experiment "${TIMEOUT_EXPERIMENT:-150}" "$runs" --variants linear,primitive "${experiment_args[@]}"
server_stop
echo "== soak: 64 drones, K=512 N=40, $soak_s s"
timeout $((soak_s + 60)) $bin/fleet_bench --backend cuda --drones 64 --horizon 40 --seconds "$soak_s" --sample-s 10 \
  > "$out/soak.txt" 2>/dev/null
grep -E "^\||beside" "$out/soak.txt"
