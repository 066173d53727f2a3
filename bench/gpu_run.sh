#!/usr/bin/env bash
# Everything that needs the GPU, in one go, for the device machine: GPU tests (parity, batching,
# flight), the iteration sweep with its floor, and the fleet benchmark. Expects the executables
# bundled by scripts/gpu_bundle.sh in .gpu/ (the GPU machine has no gRPC or Protobuf); a
# variant built with -DMPPI_CUDA_FAST_MATH=ON may sit in .gpu/bin-fast/ and is checked too.
#   usage: bench/gpu_run.sh [OUT_DIR]
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
mkdir -p "$out"
export LD_LIBRARY_PATH=$PWD/.gpu/lib
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv 2>&1 | tee "$out/device.txt"
for variant in bin bin-fast; do
  [[ -x .gpu/$variant/gpu_tests ]] || continue
  echo "== $variant: gpu_tests"
  timeout 300 .gpu/$variant/gpu_tests 2>&1 | grep -vE "^20[0-9-]+T" | tee "$out/gpu_tests-$variant.txt" |
    grep -E "OK|FAILED|PASSED|SKIPPED|Failure|error|seed" | head -40
  echo "== $variant: cuda_iteration_bench"
  timeout 300 .gpu/$variant/cuda_iteration_bench --iterations 1000 ${ITERATION_ARGS:-} 2>&1 | tee "$out/cuda_iteration_bench-$variant.txt"
done
echo "== bin: cuda_iteration_bench with CUDA graphs (A/B)"
MPPI_CUDA_GRAPHS=1 timeout 300 .gpu/bin/cuda_iteration_bench --iterations 1000 --rollouts 512 4096 --horizons 20 2>&1 |
  tee "$out/cuda_iteration_bench-graphs.txt"
echo "== fleet_bench"
timeout 400 .gpu/bin/fleet_bench --seconds 2 ${FLEET_ARGS:-} 2>/dev/null | tee "$out/fleet_bench.txt"
