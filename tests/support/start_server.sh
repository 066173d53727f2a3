# Sourced by the integration tests. Starts a server on a random loopback port, trying another
# port when that one is taken, and waits (up to 30 s: a loaded CI machine starts slowly) until it
# logs "listening". Define launch() first: it runs the server in the foreground using $port (and
# $mport, port + 1, for metrics). Sets port, mport and pid.
#   usage: start_server LOG
start_server() {
  local log=$1 attempt
  for attempt in 1 2 3 4 5; do
    port=$((20000 + RANDOM % 20000)); mport=$((port + 1))
    launch >"$log" 2>&1 &
    pid=$!
    for _ in $(seq 300); do
      grep -q listening "$log" && return 0
      kill -0 $pid 2>/dev/null || break  # exited: the port was taken, or a real error (shown below)
      sleep 0.1
    done
    kill $pid 2>/dev/null; wait $pid 2>/dev/null || true
  done
  echo "the server never started listening:"; cat "$log"
  return 1
}
