#!/usr/bin/env bash
# End to end through the real executables: start mppi-server on loopback, fly a 5-waypoint
# generated track with mppi-sim (every waypoint must be passed), scrape /metrics, SIGHUP it (logged,
# survived), stop the server with SIGTERM and check that it exits cleanly.
#   usage: flight_integration.sh SERVER_EXE SIM_EXE
set -euo pipefail
server_exe=$1 sim_exe=$2
work=$(mktemp -d)
trap 'kill $pid 2>/dev/null || true; rm -rf "$work"' EXIT
source "$(dirname "$0")/support/start_server.sh"
launch() { exec "$server_exe" --listen 127.0.0.1:$port --metrics 127.0.0.1:$mport --threads 2; }
start_server "$work/server.log"
# (settings other than the server's defaults: the replay below must take them from the recording)
"$sim_exe" --server 127.0.0.1:$port --waypoints 5 --track-seed 3 --require-success --csv-dir "$work/csv" \
  --save-track "$work/track.json" --rollouts 256 --horizon-steps 15
test -s "$work/csv/generated-3-run1.csv"
# replaying the recorded states gives back the recorded commands (deterministic for a seed)
# (track, preset, seed and settings come from the generated-3-run1.meta.json that --csv-dir wrote)
replay=$("$(dirname "$sim_exe")/../client/mppi-replay" --server 127.0.0.1:$port --log "$work/csv/generated-3-run1.csv")
echo "$replay"
# (identical floats; the log's 9 printed digits leave < 1e-6 N of decimal rounding)
drift=$(sed -E 's/.*thrust max ([^ ]+) N.*/\1/' <<<"$replay")
awk -v d="$drift" 'BEGIN { exit !(d < 1e-5) }' || { echo "replay drifted from the recording: $drift N"; exit 1; }
# obstacles are replayed too (they shape the commands): identical again
"$sim_exe" --server 127.0.0.1:$port --track "$(dirname "$0")/../data/tracks/obstacles-pillar.json" --noise-seed 2 \
  --csv-dir "$work/csv" >/dev/null
replay=$("$(dirname "$sim_exe")/../client/mppi-replay" --server 127.0.0.1:$port --log "$work/csv/obstacles-pillar-run2.csv")
drift=$(sed -E 's/.*thrust max ([^ ]+) N.*/\1/' <<<"$replay")
awk -v d="$drift" 'BEGIN { exit !(d < 1e-5) }' || { echo "obstacle replay drifted from the recording: $drift N"; exit 1; }
# a log without its meta file needs --track, and says so
cp "$work/csv/generated-3-run1.csv" "$work/flight.csv"
if "$(dirname "$sim_exe")/../client/mppi-replay" --server 127.0.0.1:$port --log "$work/flight.csv" 2>"$work/replay.err"; then
  echo "replay without a track succeeded"; exit 1
fi
grep -q -- "--track is needed" "$work/replay.err"
# the saved track flies again from its file
"$sim_exe" --server 127.0.0.1:$port --track "$work/track.json" --require-success >/dev/null
# Ctrl-C ends a flight at a whole step: exit 130 and a log whose last row is complete (it was torn)
"$sim_exe" --server 127.0.0.1:$port --track "$(dirname "$0")/../data/tracks/eval-1.json" --realtime \
  --csv-dir "$work/interrupted" 2>"$work/interrupted.err" &
sim=$!
for _ in $(seq 100); do [ -s "$work/interrupted/eval-1-run1.csv" ] && break; sleep 0.1; done
sleep 0.5  # a realtime lap of eval-1 takes about 7 s
kill -INT $sim || { echo "mppi-sim ended before its interrupt:"; cat "$work/interrupted.err"; exit 1; }
rc=0; wait $sim || rc=$?
[ "$rc" = 130 ] || { echo "interrupted mppi-sim exited $rc"; cat "$work/interrupted.err"; exit 1; }
grep -q "interrupted at" "$work/interrupted.err"
[ "$(tail -1 "$work/interrupted/eval-1-run1.csv" | awk -F, '{print NF}')" = "$(head -1 "$work/interrupted/eval-1-run1.csv" | awk -F, '{print NF}')" ]
metrics=$(curl -sf http://127.0.0.1:$mport/metrics)
for name in mppi_solve_duration_seconds_bucket mppi_commands_total mppi_active_sessions mppi_build_info \
            mppi_control_latency_seconds_count mppi_deadline_misses_total; do
  grep -q "^$name" <<<"$metrics" || { echo "missing metric $name"; exit 1; }
done
# SIGHUP is logged and survived (it killed the server silently before)
kill -HUP $pid
for _ in $(seq 50); do grep -q "SIGHUP" "$work/server.log" && break; sleep 0.1; done
grep -q "SIGHUP: nothing to reload" "$work/server.log"
kill -0 $pid
kill -TERM $pid
wait $pid
grep -q "shutting down" "$work/server.log"
# a listen port beyond 65535 is refused (gRPC took 99999 as 34463 and listened there)
if "$server_exe" --listen 127.0.0.1:99999 --metrics "" 2>"$work/listen.err"; then echo "port 99999 accepted"; exit 1; fi
grep -q "port of 0 to 65535" "$work/listen.err"
echo "flight integration: ok"
