#!/usr/bin/env bash
# A/B of cuda_iteration_bench builds for one device call: every .gpu/bin/cuda_iteration_bench*
# (the bundle's own, and variants copied in beside it) at K=512 N=20 in interleaved rounds, at
# each lambda of LAMBDAS, after the GPU tests. Variants older than --lambda get the defaults.
# Expects .gpu/ (scripts/gpu_bundle.sh). TESTS=0 skips the bundle's gpu_tests (a short call that
# tests only a variant's own gpu_tests_*).
#   usage: [ROUNDS=3] [LAMBDAS="10 1e-5"] [TESTS=1] bench/gpu_iteration_ab.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
source "$(dirname "$0")/gpu_stages.sh"
gpu_call_setup "$out"
[[ ${TESTS:-1} == 0 ]] || gpu_tests_stage "$out"
echo "== K=512 N=20, median / p99 [us], rounds interleaved"
for round in $(seq "${ROUNDS:-3}"); do
  for exe in "$bin"/cuda_iteration_bench*; do
    name=$(basename "$exe")
    for lambda in ${LAMBDAS:-10 1e-5}; do
      args=(--iterations 3000 --rollouts 512 --horizons 20)
      if "$exe" --help 2>/dev/null | grep -q -- --lambda; then args+=(--primitive-terms --lambda "$lambda"); fi
      timeout 60 "$exe" "${args[@]}" > "$out/$name-$lambda-$round.txt" 2>&1
      grep -E "^\| 512" "$out/$name-$lambda-$round.txt" | sed "s/^/$name lambda $lambda round $round /"
      grep -E "rollouts and partial sums" "$out/$name-$lambda-$round.txt" | sed "s/^/    /"
    done
  done
done
