#!/usr/bin/env bash
# Builds the GPU executables for sm_90 (H100/H200) and bundles them with their shared libraries
# into .gpu/ (git-ignored), for a GPU machine that has CUDA's driver but no gRPC or Protobuf.
#   usage: [GPU_TARGETS="gpu_tests mppi-server ..."] [GPU_EXTRA="/usr/bin/perf"] scripts/gpu_bundle.sh
# GPU_EXTRA: more executables to carry (Debian's perf, for bench/gpu_fleet_run.sh's profile).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES=90 >/dev/null
targets=${GPU_TARGETS:-"gpu_tests cuda_iteration_bench fleet_bench mppi-server mppi-sim mppi-experiment"}
cmake --build "$build" --target $targets
rm -rf "$root/.gpu"
declare -A where=([gpu_tests]=tests [cuda_iteration_bench]=bench [fleet_bench]=bench [mppi-server]=server
                  [mppi-sim]=sim_client [mppi-experiment]=sim_client [mppi-fleet]=sim_client
                  [mppi-db]=db [db_density_bench]=bench)
executables=()
for t in $targets; do executables+=("$build/${where[$t]}/$t"); done
for extra in ${GPU_EXTRA:-}; do executables+=("$extra"); done
"$root/../shared/tools/gpu-bundle" "$root/.gpu" "${executables[@]}"
# The device call carries at most 64 MiB with the working tree (data/primitives.db is 24 MB):
# symbols are not needed there, except the server's, which a profile names.
for f in "$root"/.gpu/bin/* "$root"/.gpu/lib/*; do
  [[ $(basename "$f") == mppi-server ]] || strip --strip-unneeded "$f" 2>/dev/null || true
done
du -sh "$root/.gpu"

# Compressed, the bundle travels beside the tree: carry [".gpu.tar.xz"], then `tar -xJf .gpu.tar.xz`.
# Written aside and renamed: a device call carrying the old file while this runs keeps reading it.
tar -cJf "$root/.gpu.tar.xz.partial" -C "$root" .gpu
mv -f "$root/.gpu.tar.xz.partial" "$root/.gpu.tar.xz"
ls -la "$root/.gpu.tar.xz"
