#!/usr/bin/env bash
# Issue 14 on one GPU box: mppi-server (cuda backend) pinned to the first half of the cores,
# mppi-fleet's load processes to the second half, K=512 N=20, 100 Hz per drone, a sweep of
# fleet sizes. Expects .gpu/ (scripts/gpu_bundle.sh with mppi-server and mppi-fleet).
#   usage: [DRONES="128 256 512 1024"] [SECONDS_PER=5] bench/gpu_fleet_run.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
mkdir -p "$out"
export LD_LIBRARY_PATH=$PWD/.gpu/lib
bin=$PWD/.gpu/bin
cores=$(nproc)
half=$((cores / 2))
server_cpus="0-$((half - 1))" client_cpus="$half-$((cores - 1))"
echo "== fleet: server on CPUs $server_cpus, load on CPUs $client_cpus"
taskset -c "$server_cpus" "$bin/mppi-server" --backend cuda --listen 127.0.0.1:50061 --metrics 127.0.0.1:9464 \
  --threads "$half" > "$out/fleet-server.log" 2>&1 &
server=$!
sleep 3
timeout 300 "$bin/mppi-fleet" --server 127.0.0.1:50061 --metrics http://127.0.0.1:9464/metrics \
  --drones ${DRONES:-128 256 512 1024} --processes "$half" --connections 64 --client-cpus "$client_cpus" \
  --seconds "${SECONDS_PER:-5}" --rollouts 512 --horizon 20 2>&1 | tee "$out/fleet.txt"
kill "$server"; wait "$server" 2>/dev/null
