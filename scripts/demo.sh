#!/usr/bin/env bash
# The main job: set up, build, start mppi-server (CPU backend when no GPU is present), fly
# generated 11-waypoint tracks through it with the ideal simulator and print the result table.
#   usage: scripts/demo.sh [extra mppi-sim flags, e.g. --runs 10 --tracks 3]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
bash "$root/scripts/setup.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" --target mppi-server mppi-sim
port=${MPPI_DEMO_PORT:-50051}
log=$(mktemp /tmp/mppi-server.XXXXXX.log)
"$build/server/mppi-server" --listen "127.0.0.1:$port" --metrics "" >"$log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null || true' EXIT
for _ in $(seq 50); do grep -q listening "$log" && break; kill -0 $server 2>/dev/null || { cat "$log"; exit 1; }; sleep 0.1; done
echo "demo: mppi-server running (log $log); flying generated tracks"
"$build/sim_client/mppi-sim" --server "127.0.0.1:$port" --waypoints 11 --tracks 3 --runs 2 "$@"
