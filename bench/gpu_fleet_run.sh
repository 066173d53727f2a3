#!/usr/bin/env bash
# Issue 14 on one GPU box: mppi-server (cuda backend; admission limits raised: the whole load is
# one peer) pinned to the first half of the cores,
# mppi-fleet's load processes to the second half, K=512 N=20, 100 Hz per drone, a sweep of
# fleet sizes for each server configuration of SERVER_VARIANTS (';'-separated flag sets, "" the
# defaults); then, where the bundle carries perf (GPU_EXTRA=/usr/bin/perf scripts/gpu_bundle.sh),
# a profile of the first configuration at each of PROFILE_DRONES ("": none). Expects .gpu/ (scripts/gpu_bundle.sh
# with mppi-server and mppi-fleet).
#   usage: [DRONES="128 256 512 1024"] [SECONDS_PER=5] [SERVER_VARIANTS="; --executor-threads 64"]
#          [PROFILE_DRONES="512 1024"] bench/gpu_fleet_run.sh OUT
set -uo pipefail
source "$(dirname "$0")/../scripts/server_process.sh"
out=${1:-${OUT:-/tmp/gpu-out}}
mkdir -p "$out"
export LD_LIBRARY_PATH=$PWD/.gpu/lib
bin=$PWD/.gpu/bin
cores=$(nproc)
half=$((cores / 2))
server_cpus="0-$((half - 1))" client_cpus="$half-$((cores - 1))"

# usage: start_server LOG FLAGS...   (sets server_pid)
start_server() {
  local log=$1
  shift
  local threads=(--threads "$half")
  [[ " $* " == *" --threads "* ]] && threads=()  # a configuration that sets its own
  server_start "$log" taskset -c "$server_cpus" "$bin/mppi-server" --backend cuda --listen 127.0.0.1:50061 \
    --metrics 127.0.0.1:9464 "${threads[@]}" --max-sessions 8192 --max-sessions-per-peer 8192 "$@"
}
fleet() {
  timeout 300 "$bin/mppi-fleet" --server 127.0.0.1:50061 --metrics http://127.0.0.1:9464/metrics \
    --processes "$half" --connections 64 --client-cpus "$client_cpus" --rollouts 512 --horizon 20 "$@"
}

IFS=';' read -r -a variants <<< "${SERVER_VARIANTS:-}"
[[ ${#variants[@]} -gt 0 ]] || variants=("")
for i in "${!variants[@]}"; do
  flags=${variants[$i]}
  echo "== fleet: server on CPUs $server_cpus, load on CPUs $client_cpus, server flags: ${flags:-defaults}"
  # shellcheck disable=SC2086 # a flag set
  start_server "$out/fleet-server-$i.log" $flags
  fleet --drones ${DRONES:-128 256 512 1024} --seconds "${SECONDS_PER:-5}" 2>&1 | tee "$out/fleet-$i.txt"
  server_stop
done

if [[ -x $bin/perf && -n ${PROFILE_DRONES-512 1024} ]]; then
  # The first configuration of SERVER_VARIANTS (its admission limits, say) is the one profiled.
  # shellcheck disable=SC2086 # a flag set
  start_server "$out/fleet-server-profile.log" ${variants[0]}
  for d in ${PROFILE_DRONES:-512 1024}; do
    echo "== profile of the server at $d drones (perf, 3 s, 997 Hz, user and kernel where allowed)"
    fleet --drones "$d" --seconds 9 > "$out/fleet-profile-$d.txt" 2>&1 &
    load=$!
    sleep $((4 + d / 300))  # sessions open first (mppi-fleet starts them 0.5 s + 3 ms per drone later)
    "$bin/perf" record -F 997 -g -p "$server_pid" -o "$out/perf-$d.data" -- sleep 3 > "$out/perf-$d.log" 2>&1 ||
      tail -3 "$out/perf-$d.log"
    wait "$load"
    grep -E "^\| $d " "$out/fleet-profile-$d.txt"
    if [[ -s $out/perf-$d.data ]]; then
      "$bin/perf" report -i "$out/perf-$d.data" --stdio --no-children --sort dso --percent-limit 1 2>/dev/null |
        grep -vE "^#|^$" | head -15 | tee "$out/perf-$d-dso.txt"
      "$bin/perf" report -i "$out/perf-$d.data" --stdio --no-children --sort sym -g none --percent-limit 0.7 \
        2>/dev/null | grep -vE "^#|^$" | head -45 | tee "$out/perf-$d-sym.txt"
      rm -f "$out/perf-$d.data"  # large; the reports stay
    fi
  done
  server_stop
fi
