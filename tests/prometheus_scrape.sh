#!/usr/bin/env bash
# A real Prometheus server scrapes mppi-server: start the server and a flight, start Prometheus
# with a 1 s scrape of /metrics, then ask Prometheus (its HTTP API) for the target's health and
# for the service's metrics.
#   usage: prometheus_scrape.sh SERVER_EXE SIM_EXE
set -euo pipefail
server_exe=$1 sim_exe=$2
command -v prometheus >/dev/null || { echo "prometheus is not installed (scripts/setup.sh installs it)"; exit 1; }
work=$(mktemp -d)
trap 'kill $server_pid $prom_pid 2>/dev/null || true; rm -rf "$work"' EXIT
server_pid= prom_pid=
port=$((20000 + RANDOM % 20000)); mport=$((port + 1)); pport=$((port + 2))
"$server_exe" --listen 127.0.0.1:$port --metrics 127.0.0.1:$mport --threads 2 >"$work/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 50); do grep -q listening "$work/server.log" && break; sleep 0.1; done
"$sim_exe" --server 127.0.0.1:$port --waypoints 2 --track-seed 5 >/dev/null 2>&1
cat >"$work/prometheus.yml" <<YAML
global:
  scrape_interval: 1s
scrape_configs:
  - job_name: mppi-server
    static_configs:
      - targets: ["127.0.0.1:$mport"]
YAML
prometheus --config.file="$work/prometheus.yml" --storage.tsdb.path="$work/data" \
  --web.listen-address=127.0.0.1:$pport >"$work/prometheus.log" 2>&1 &
prom_pid=$!
query() { curl -sf "http://127.0.0.1:$pport/api/v1/query" --data-urlencode "query=$1"; }
for _ in $(seq 100); do
  if query 'up{job="mppi-server"}' 2>/dev/null | grep -q '"value":\[[0-9.]*,"1"\]'; then break; fi
  sleep 0.2
done
query 'up{job="mppi-server"}' | grep -q '"value":\[[0-9.]*,"1"\]' || { cat "$work/prometheus.log"; echo "target not up"; exit 1; }
query 'sum(mppi_commands_total)' | grep -q '"result":\[{' || { echo "no mppi_commands_total in Prometheus"; exit 1; }
query 'histogram_quantile(0.99, sum by (le) (mppi_solve_duration_seconds_bucket))' | grep -q '"result":\[{'
query 'mppi_build_info' | grep -q '"version"'
echo "prometheus scrape: ok"
