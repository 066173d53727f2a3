#!/usr/bin/env bash
# The main job: set up, build, start mppi-server (CPU backend when no GPU is present) with the
# shipped primitive database, fly the four evaluation tracks and the two obstacle scenarios with
# the linear and the primitive reference (mppi-experiment, ideal simulator, lockstep) and print
# the linear-vs-primitive table with each track's time-optimal flight time; the tracks' own
# primitives are solved on the server before they fly (MPPI_DEMO_PREPARE=0: not).
#   usage: scripts/demo.sh [extra mppi-experiment flags, e.g. --runs 10 --variants linear,primitive,primitive-position]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
bash "$root/scripts/setup.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" --target mppi-server mppi-sim mppi-db mppi-experiment
# The primitive database the server serves: shipped in data/; regenerated (progress bar, a few
# minutes on two cores, resumable) when it is missing.
db=${MPPI_DEMO_DB:-$root/data/primitives.db}
if [[ ! -f $db ]]; then
  echo "demo: $db missing; generating it (Alg. 3, 1000 primitives)"
  "$build/db/mppi-db" --db "$db" init --model thesis-sim mrs-x500
  "$build/db/mppi-db" --db "$db" generate --model thesis-sim --count 1000 --jobs "$(nproc)"
  # The demo flies thesis-sim only; the x500's primitives (shipped beside them) take as long again.
  echo "demo: mrs-x500 has no primitives in $db (it flies the fallback); for them:" \
    "$build/db/mppi-db --db $db generate --model mrs-x500 --count 1000"
fi
out=${MPPI_DEMO_OUT:-$root/experiment-out}
mkdir -p "$out"
# Missions are prepared (README, "Missions"): the server writes the tracks' own primitives into
# the file it serves, so it serves a copy in the output folder and the shipped file stays as it
# is. MPPI_DEMO_PREPARE=0 flies the shipped primitives alone.
prepare=()
if [[ ${MPPI_DEMO_PREPARE:-1} != 0 ]]; then
  # Kept while newer than the shipped file, so prepared missions stay. A replaced copy loses its
  # write-ahead log too: the old copy's log applied to the new file reads as a malformed database
  # (seen after a checkout touched data/primitives.db).
  if [[ ! -f $out/primitives.db || $db -nt $out/primitives.db ]]; then
    rm -f "$out/primitives.db" "$out/primitives.db-wal" "$out/primitives.db-shm"
    cp "$db" "$out/primitives.db"
  fi
  db=$out/primitives.db
  prepare=(--prepare-mission)
fi
port=${MPPI_DEMO_PORT:-50051}
log=$(mktemp /tmp/mppi-server.XXXXXX.log)
source "$root/scripts/server_process.sh"
trap server_stop EXIT
server_start "$log" "$build/server/mppi-server" --listen "127.0.0.1:$port" --metrics "" --primitive-db "$db"
echo "demo: mppi-server running (log $log); flying data/tracks/ (eval-1..4, obstacles-slalom, obstacles-pillar)"
cd "$root"
"$build/sim_client/mppi-experiment" --server "127.0.0.1:$port" --variants linear,primitive --runs 2 \
  "${prepare[@]}" --out "$out" "$@"
