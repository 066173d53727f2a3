#!/usr/bin/env bash
# Builds the GPU executables for sm_90 (H100/H200) and bundles them with their shared libraries
# into .gpu/ (git-ignored), for a GPU machine that has CUDA's driver but no gRPC or Protobuf.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES=90 >/dev/null
cmake --build "$build" --target gpu_tests cuda_iteration_bench fleet_bench mppi-server mppi-sim mppi-experiment
rm -rf "$root/.gpu"
"$root/../shared/tools/gpu-bundle" "$root/.gpu" "$build/tests/gpu_tests" "$build/bench/cuda_iteration_bench" \
  "$build/bench/fleet_bench" "$build/server/mppi-server" "$build/sim_client/mppi-sim" "$build/sim_client/mppi-experiment"

