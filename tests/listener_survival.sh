#!/usr/bin/env bash
# Listener survival (issue 12, finding 3): under a descriptor limit of 96, a client opens 160 idle
# connections; the server runs out of descriptors and refuses the excess (logged, and counted in
# /metrics) instead of losing its listener, and once the client lets go a flight connects and
# passes every waypoint. With gRPC 1.51's own listener that flight never connected ("Failed
# accept4: Too many open files").
#   usage: listener_survival.sh SERVER_EXE SIM_EXE
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
server_exe=$(realpath "$1") sim_exe=$(realpath "$2")
work=$(mktemp -d)
pid=""
trap '[[ -n $pid ]] && kill $pid 2>/dev/null; rm -rf "$work"' EXIT
cd "$work"
source "$here/support/start_server.sh"
# Soft and hard limit both 96: the server raises its soft limit to the hard one at start.
launch() { ulimit -Sn 96 && ulimit -Hn 96 && exec "$server_exe" --listen 127.0.0.1:$port --metrics 127.0.0.1:$mport --threads 2; }
start_server server.log

held=()
for _ in $(seq 160); do
  exec {fd}<>/dev/tcp/127.0.0.1/$port || break
  held+=("$fd")
done
echo "holding ${#held[@]} connections"
# The server notices the limit when it accepts; wait (lockstep with its log, no fixed deadline
# beyond a generous cap) until it has said so.
for _ in $(seq 300); do grep -q "descriptor limit reached" server.log && break; sleep 0.1; done
grep -q "descriptor limit reached" server.log || { echo "the server never reached its descriptor limit"; cat server.log; exit 1; }
kill -0 $pid || { echo "the server died at the descriptor limit"; cat server.log; exit 1; }
for fd in "${held[@]}"; do exec {fd}>&-; done

# The connections are gone; the listener must still accept. The server closes a connection when it
# reads its end, so allow a few tries for that to happen.
for try in 1 2 3 4 5 6 7 8 9 10; do
  if "$sim_exe" --server 127.0.0.1:$port --waypoints 2 --track-seed 5 --rollouts 128 --require-success >fly.log 2>&1; then
    grep "descriptor limit" server.log | tail -1
    echo "flew after the descriptor limit (try $try)"
    refused=$(curl -sf "http://127.0.0.1:$mport/metrics" | awk '/^mppi_connections_refused_total/ {print $2}')
    echo "mppi_connections_refused_total $refused"
    [[ -n $refused && ${refused%.*} -gt 0 ]] || { echo "refusals not counted"; exit 1; }
    exit 0
  fi
  sleep 1
done
echo "no flight after the descriptor limit"; tail -5 fly.log; tail -5 server.log; exit 1
