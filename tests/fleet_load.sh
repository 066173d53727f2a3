#!/usr/bin/env bash
# mppi-fleet against a real server: 6 drones from 3 processes over 3 connections, 1 s at 100 Hz.
# Every drone's recorded steps must come back (1 s = 100 steps, the first 50 warm up), none
# failed, the server's /metrics read (its stage means too); a wrong address and a bad CPU list are one clear line each.
# No latency is asserted (a loaded machine is slow; the figure is what benchmarks report).
#   usage: fleet_load.sh SERVER_EXE FLEET_EXE
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
server_exe=$(realpath "$1") fleet_exe=$(realpath "$2")
work=$(mktemp -d)
pid=""
trap '[[ -n $pid ]] && kill $pid 2>/dev/null; rm -rf "$work"' EXIT
cd "$work"
source "$here/support/start_server.sh"
launch() { exec "$server_exe" --listen 127.0.0.1:$port --metrics 127.0.0.1:$mport --threads 1; }
start_server server.log
"$fleet_exe" --server 127.0.0.1:$port --metrics http://127.0.0.1:$mport/metrics --drones 6 --processes 3 \
  --connections 3 --seconds 1 --rollouts 64 --horizon 10 --client-cpus 0 >fleet.txt 2>fleet.err || {
  echo "FAIL: mppi-fleet failed"; cat fleet.txt fleet.err; exit 1; }
cat fleet.txt
row=$(grep -E "^\| 6 \|" fleet.txt) || { echo "FAIL: no row for 6 drones"; exit 1; }
IFS='|' read -r _ drones conns procs steps _ _ _ _ _ failed _ <<< "$row"
[[ $((steps)) -eq 300 ]] || { echo "FAIL: $steps steps recorded, 6 drones x 50 expected"; exit 1; }
[[ $((failed)) -eq 0 ]] || { echo "FAIL: $failed drones failed"; exit 1; }
[[ $((procs)) -eq 3 && $((conns)) -eq 3 ]] || { echo "FAIL: $procs processes, $conns connections"; exit 1; }
# The server's own account of the steps (its /metrics): every stage of the CPU path has samples.
stage=$(grep -A3 "^Where the server's time goes" fleet.txt | grep -E "^\| 6 \|") || { echo "FAIL: no stage row"; exit 1; }
IFS='|' read -r _ _ queue solve _ _ write latency _ <<< "$stage"
for v in "$queue" "$solve" "$write" "$latency"; do
  [[ $v =~ ^\ *[0-9]+\.[0-9]\ *$ ]] || { echo "FAIL: stage row '$stage' lacks a CPU-path mean"; exit 1; }
done
if "$fleet_exe" --server 127.0.0.1:1 --drones 1 >bad.txt 2>bad.err; then echo "FAIL: a dead address succeeded"; exit 1; fi
grep -q "127.0.0.1:1" bad.err || { echo "FAIL: the dead address is not named"; cat bad.err; exit 1; }
if "$fleet_exe" --server 127.0.0.1:$port --client-cpus 5-2 >bad.txt 2>bad.err; then echo "FAIL: a bad CPU list passed"; exit 1; fi
grep -q "bad range" bad.err || { echo "FAIL: the bad CPU list is not explained"; cat bad.err; exit 1; }
echo "PASS"
