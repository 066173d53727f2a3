#!/usr/bin/env bash
# Everything that needs the GPU, in one go, for the device machine: GPU tests (parity, batching,
# flight), the iteration sweep with its floor, and the fleet benchmark. Expects the executables
# bundled by scripts/gpu_bundle.sh in .gpu/ (the GPU machine has no gRPC or Protobuf).
#   usage: bench/gpu_run.sh [OUT_DIR]
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
mkdir -p "$out"
export LD_LIBRARY_PATH=$PWD/.gpu/lib
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv 2>&1 | tee "$out/device.txt"
echo "== gpu_tests"
timeout 300 .gpu/bin/gpu_tests 2>&1 | grep -vE "^20[0-9-]+T" | tee "$out/gpu_tests.txt" | grep -E "OK|FAILED|PASSED|SKIPPED|Failure|error|seed" | head -40
echo "== cuda_iteration_bench"
timeout 300 .gpu/bin/cuda_iteration_bench --iterations 1000 2>&1 | tee "$out/cuda_iteration_bench.txt"
echo "== fleet_bench"
timeout 400 .gpu/bin/fleet_bench --seconds 2 2>/dev/null | tee "$out/fleet_bench.txt"
