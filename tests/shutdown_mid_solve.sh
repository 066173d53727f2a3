#!/usr/bin/env bash
# SIGTERM in the middle of a long solve (issue 12, finding 6: 17 s to exit, the unit allows 5):
# a session of K=65536 N=200 with the slalom's obstacles (over a second a solve on the CPU) is
# flying when the server gets SIGTERM; its solve is cancelled, the client is told why
# ("solve cancelled: the server is shutting down", UNAVAILABLE), and the server exits 0. The time
# to exit is printed, not asserted (no test here depends on the machine's speed).
# The session is kept interactive (--bulk-work): a bulk one solves under SCHED_IDLE, which on a
# machine loaded by other tests may not run at all before the stream's grace period ends.
#   usage: shutdown_mid_solve.sh SERVER_EXE SIM_EXE TRACK_JSON
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
server_exe=$(realpath "$1") sim_exe=$(realpath "$2") track=$(realpath "$3")
work=$(mktemp -d)
pid="" sim=""
trap '[[ -n $pid ]] && kill -9 $pid 2>/dev/null; [[ -n $sim ]] && kill $sim 2>/dev/null; rm -rf "$work"' EXIT
cd "$work"
source "$here/support/start_server.sh"
launch() {
  exec "$server_exe" --listen 127.0.0.1:$port --metrics 127.0.0.1:$mport --threads 2 --max-work-per-session 1e9 \
    --bulk-work 1e18
}
start_server server.log

"$sim_exe" --server 127.0.0.1:$port --track "$track" --rollouts 65536 --horizon-steps 200 >sim.log 2>&1 &
sim=$!
# After the first command: the session's first iteration also sizes its K x N buffers (210 MB
# here), which no cancel interrupts and which on a loaded machine took over 2 s. The second solve
# (over a second) is then in flight, or about to start: both are cancelled.
commands() { curl -sf "http://127.0.0.1:$mport/metrics" | awk '/^mppi_commands_total/ {n += $2} END {print n + 0}'; }
for _ in $(seq 600); do [[ $(commands) -ge 1 ]] && break; sleep 0.1; done
[[ $(commands) -ge 1 ]] || { echo "no command within a minute"; cat server.log sim.log; exit 1; }
start=$(date +%s.%N)
kill -TERM $pid
rc=0; wait $pid || rc=$?
pid=""
echo "server exited $rc, $(echo "$(date +%s.%N) - $start" | bc) s after SIGTERM"
[[ $rc -eq 0 ]] || { cat server.log; exit 1; }
wait $sim || true
sim=""
grep -q "solve cancelled: the server is shutting down" sim.log || { echo "the client was not told"; cat sim.log server.log; exit 1; }
grep -q "signal SIGTERM: shutting down" server.log
