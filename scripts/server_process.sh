# One mppi-server in the background for a script (sourced, not run): start it, wait until it
# listens, stop it. Shared by the demo and the bench scripts, so each does not keep its own wait.
#   usage: server_start LOG COMMAND...   (COMMAND: the server and its flags, maybe behind taskset)
#          server_stop
# server_start sets server_pid; it fails (returns 1, the log printed) when the server exits
# before it listens or does not listen within 20 s.
server_start() {
  local log=$1
  shift
  "$@" > "$log" 2>&1 &
  server_pid=$!
  local _
  for _ in $(seq 200); do
    grep -q "listening on" "$log" 2>/dev/null && return 0
    kill -0 "$server_pid" 2>/dev/null || break
    sleep 0.1
  done
  echo "server_start: mppi-server did not come up (log $log):" >&2
  cat "$log" >&2
  server_stop
  return 1
}

server_stop() {
  [[ -n ${server_pid:-} ]] || return 0
  kill "$server_pid" 2>/dev/null
  wait "$server_pid" 2>/dev/null
  server_pid=
  return 0
}
