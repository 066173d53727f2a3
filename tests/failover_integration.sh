#!/usr/bin/env bash
# Failover (issue 14): three servers on loopback ports behind one name
# (ipv4:127.0.0.1:a,127.0.0.1:b,127.0.0.1:c, gRPC round_robin with health checking). Six drones
# fly at once (mppi-experiment, both references); once all six are flying, the server holding
# the most of them is killed (SIGKILL). Its drones must resume on the others within 1 s with the
# remaining waypoints and finish the track; nobody else is disturbed. (Sessions opened together
# just after the channel connects may all land on the first server to answer its health check:
# round_robin balances over the servers that are ready.)
#   usage: failover_integration.sh SERVER_EXE EXPERIMENT_EXE
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
server_exe=$(realpath "$1") experiment_exe=$(realpath "$2")
work=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill $p 2>/dev/null || true; done; rm -rf "$work"' EXIT
cd "$work"
source "$here/support/start_server.sh"
launch() { exec "$server_exe" --listen 127.0.0.1:$port --metrics "" --threads 1 --primitive-db "$root/data/primitives.db"; }
ports=()
for i in 0 1 2; do
  start_server "server$i.log"
  pids+=("$pid")
  ports+=("$port")
done
target="ipv4:127.0.0.1:${ports[0]},127.0.0.1:${ports[1]},127.0.0.1:${ports[2]}"
echo "servers on ${ports[*]}"
"$experiment_exe" --server "$target" --track "$root/data/tracks/eval-1.json" --variants linear,primitive --runs 3 \
  --parallel 6 --no-time-optimal --out out >experiment.log 2>&1 &
experiment=$!
# Lockstep with the servers' logs: kill as soon as all six sessions fly, none finished yet.
started() { grep -c "session .* start" "server$1.log" || true; }
ended() { grep -c "session .* end" "server$1.log" || true; }
for _ in $(seq 600); do
  (($(started 0) + $(started 1) + $(started 2) >= 6)) && break
  sleep 0.05
done
(($(started 0) + $(started 1) + $(started 2) >= 6)) || { echo "FAIL: the sessions did not start"; tail -n 3 server*.log; exit 1; }
victim=0
for i in 1 2; do (($(started $i) > $(started $victim))) && victim=$i; done
(($(ended $victim) == 0)) || { echo "FAIL: a flight ended before the kill (machine too fast for this test?)"; exit 1; }
kill -9 "${pids[$victim]}"
echo "killed server $victim (port ${ports[$victim]}) flying $(started $victim) of the 6 sessions"
wait "$experiment" 2>/dev/null || { echo "FAIL: the experiment failed"; tail -20 experiment.log; exit 1; }
/usr/bin/python3 - out/runs.csv <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
failed = [r for r in rows if r["success"] != "1"]
resumed = [r for r in rows if int(r["failovers"]) > 0]
longest = max([float(r["longest_resume_s"]) for r in resumed], default=0.0)
print(f"{len(rows)} runs, {len(failed)} failed, {len(resumed)} resumed on another server, longest resume {longest * 1e3:.1f} ms")
for r in rows:
    print(f"  {r['variant']} run {r['run']}: {r['waypoints_passed']}/{r['waypoints_total']} waypoints in {r['time_s']} s,"
          f" failovers {r['failovers']}, failsafe steps {r['failsafe_steps']}")
if len(rows) != 6 or failed:
    sys.exit("FAIL: every run must pass every waypoint")
if not resumed:
    sys.exit("FAIL: no session was resumed (the killed server's drones must fail over)")
if longest >= 1.0:
    sys.exit(f"FAIL: a resume took {longest:.3f} s (>= 1 s)")
PY
echo "PASS"
