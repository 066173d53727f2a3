#!/usr/bin/env bash
# The main job: set up, build, start mppi-server (CPU backend when no GPU is present), fly
# generated 11-waypoint tracks through it with the ideal simulator and print the result table.
#   usage: scripts/demo.sh [extra mppi-sim flags, e.g. --runs 10 --tracks 3]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
bash "$root/scripts/setup.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" --target mppi-server mppi-sim mppi-db
# The primitive database the server serves: shipped in data/; regenerated (progress bar, a few
# minutes on two cores, resumable) when it is missing.
db=${MPPI_DEMO_DB:-$root/data/primitives.db}
if [[ ! -f $db ]]; then
  echo "demo: $db missing; generating it (Alg. 3, 1000 primitives)"
  "$build/db/mppi-db" --db "$db" init --model thesis-sim mrs-x500
  "$build/db/mppi-db" --db "$db" generate --model thesis-sim --count 1000 --jobs "$(nproc)"
fi
port=${MPPI_DEMO_PORT:-50051}
log=$(mktemp /tmp/mppi-server.XXXXXX.log)
"$build/server/mppi-server" --listen "127.0.0.1:$port" --metrics "" --primitive-db "$db" >"$log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null || true' EXIT
for _ in $(seq 50); do grep -q listening "$log" && break; kill -0 $server 2>/dev/null || { cat "$log"; exit 1; }; sleep 0.1; done
echo "demo: mppi-server running (log $log); flying generated tracks"
"$build/sim_client/mppi-sim" --server "127.0.0.1:$port" --waypoints 11 --tracks 3 --runs 2 "$@"
