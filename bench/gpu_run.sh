#!/usr/bin/env bash
# Everything that needs the GPU, in one go, for the device machine: GPU tests (parity, batching,
# flight) on every kernel configuration, the K=512 N=20 iteration per configuration, the
# Figure 5.2 sweep with its floor, and the fleet benchmark. Expects the executables bundled by
# scripts/gpu_bundle.sh in .gpu/ (the GPU machine has no gRPC or Protobuf).
#   usage: bench/gpu_run.sh [OUT_DIR]
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
mkdir -p "$out"
export LD_LIBRARY_PATH=$PWD/.gpu/lib
bin=.gpu/bin
nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv 2>&1 | tee "$out/device.txt"
echo "== gpu_tests (parity and batching over every kernel configuration, flight on the GPU)"
timeout 400 $bin/gpu_tests --gtest_repeat=2 2>&1 | grep -vE "^20[0-9-]+T" | tee "$out/gpu_tests.txt" |
  grep -E "OK|FAILED|PASSED|SKIPPED|Failure|error|seed" | head -40
echo "== K=512 N=20 per kernel configuration"
for config in "--block-threads 32" "--block-threads 64" "--block-threads 128" "--input copy" "--input mapped"; do
  echo "-- $config"
  timeout 120 $bin/cuda_iteration_bench --iterations 2000 --rollouts 512 --horizons 20 $config 2>&1 |
    tee "$out/cuda_iteration_bench-${config// /-}.txt" | grep -E "^\| 512|measured median|last block|combined|published"
done
[[ -n ${QUICK:-} ]] && exit 0  # QUICK=1: tests and the per-configuration figures only
echo "== cuda_iteration_bench: sweep and floor"
timeout 300 $bin/cuda_iteration_bench --iterations 1000 ${ITERATION_ARGS:-} 2>&1 | tee "$out/cuda_iteration_bench.txt"
echo "== fleet_bench"
timeout 400 $bin/fleet_bench --seconds 2 ${FLEET_ARGS:-} 2>/dev/null | tee "$out/fleet_bench.txt"
