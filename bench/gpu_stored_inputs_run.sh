#!/usr/bin/env bash
# One device call for the K=512 N=20 iteration at both temperatures, inputs stored in shared
# memory against regenerated from their noise (docs/gpu.md, "Stored inputs"), interleaved in
# rounds, beside the architecture step's binary when the bundle carries it
# (.gpu/bin/cuda_iteration_bench_base), after the GPU tests.
# Expects .gpu/ (scripts/gpu_bundle.sh).    usage: bench/gpu_stored_inputs_run.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
source "$(dirname "$0")/gpu_stages.sh"
gpu_call_setup "$out"
gpu_tests_stage "$out"
echo "== K=512 N=20 primitive terms, median / p99 [us], rounds interleaved"
for round in 1 2 3; do
  if [[ -x $bin/cuda_iteration_bench_base ]]; then
    timeout 60 "$bin/cuda_iteration_bench_base" --iterations 3000 --rollouts 512 --horizons 20 \
      > "$out/base-$round.txt" 2>&1
    grep -E "^\| 512" "$out/base-$round.txt" | sed "s/^/base (lambda 1e-5, linear terms) $round /"
  fi
  for lambda in 10 1e-5; do
    for inputs in stored regenerated; do
      flag=""; [[ $inputs == regenerated ]] && flag="--regenerate-inputs"
      timeout 60 "$bin/cuda_iteration_bench" --iterations 3000 --rollouts 512 --horizons 20 --primitive-terms \
        --lambda "$lambda" $flag > "$out/$inputs-$lambda-$round.txt" 2>&1
      grep -E "^\| 512" "$out/$inputs-$lambda-$round.txt" | sed "s/^/$inputs lambda $lambda $round /"
    done
  done
done
echo "== the kernel's phases, K=512 N=20, lambda 10 (round 1)"
for inputs in stored regenerated; do
  echo "-- $inputs"; grep -E "^\| (last|the drone|batch)" "$out/$inputs-10-1.txt"
done
echo "== full sweep, stored inputs, default lambda"
timeout 120 "$bin/cuda_iteration_bench" --iterations 1000 --primitive-terms > "$out/sweep.txt" 2>&1
grep -E "^\|" "$out/sweep.txt" | head -12
