#!/usr/bin/env bash
# The Prometheus console (deploy/prometheus/consoles/mppi.html) served by the real Prometheus
# (Debian's 2.42) scraping a real mppi-server (CPU backend, the shipped primitive database)
# during a short fleet run and one primitive-guided flight; headless Chromium (Debian's) loads
# it, takes a screenshot (SHOT, default build/tests/prometheus-console.png) and every graph
# must have drawn a line: none may say "No timeseries returned" or "Error loading data". Every
# metric Prometheus scraped must be in the server's catalog (--print-metrics).
#   usage: prometheus_console_test.sh SERVER_EXE FLEET_EXE SIM_EXE REPO_ROOT [SHOT]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
server_exe=$(realpath "$1") fleet_exe=$(realpath "$2") sim_exe=$(realpath "$3") root=$(realpath "$4")
shot=$(realpath -m "${5:-prometheus-console.png}")
chromium=$(command -v chromium || command -v chromium-browser || true)
command -v prometheus >/dev/null || { echo "SKIP: no prometheus (apt-get install -y prometheus)"; exit 0; }
[[ -n $chromium ]] || { echo "SKIP: no chromium (apt-get install -y chromium)"; exit 0; }
work=$(mktemp -d)
pid="" prom="" load=""
trap 'for p in $load $prom $pid; do kill $p 2>/dev/null; done; [[ -n ${KEEP:-} ]] || rm -rf "$work"' EXIT
cd "$work"
source "$here/support/start_server.sh"
launch() {
  exec "$server_exe" --listen 127.0.0.1:$port --metrics 127.0.0.1:$mport --threads 1 \
    --primitive-db "$root/data/primitives.db"
}
start_server server.log

# Prometheus on a free port, scraping every second, with the shipped rules and console.
for _ in 1 2 3 4 5; do
  pport=$((20000 + RANDOM % 20000))
  sed -e "s/scrape_interval: .*/scrape_interval: 1s/" -e "s/127.0.0.1:9464/127.0.0.1:$mport/" \
    "$root/deploy/prometheus/prometheus.yml" > prometheus.yml
  cp "$root/deploy/prometheus/mppi_rules.yml" .
  prometheus --config.file=prometheus.yml --storage.tsdb.path=tsdb --web.listen-address=127.0.0.1:$pport \
    --web.console.templates="$root/deploy/prometheus/consoles" \
    --web.console.libraries="$root/deploy/prometheus/console_libraries" > prometheus.log 2>&1 &
  prom=$!
  for _ in $(seq 100); do
    curl -sf http://127.0.0.1:$pport/-/ready >/dev/null 2>&1 && break 2
    kill -0 $prom 2>/dev/null || break
    sleep 0.2
  done
  kill $prom 2>/dev/null || true; wait $prom 2>/dev/null || true; prom=""
done
[[ -n $prom ]] || { echo "FAIL: Prometheus did not start"; cat prometheus.log; exit 1; }

query() { curl -sf --get http://127.0.0.1:$pport/api/v1/query --data-urlencode "query=$1"; }
# The load starts once Prometheus has scraped the idle server (else a short burst of queries can
# fall before its first sample, and a rate over it reads 0).
for _ in $(seq 100); do
  query 'up{job="mppi-server"} == 1' | grep -q '"value"' && break
  sleep 0.2
done
# Load: 4 hovering drones for a few seconds, and one primitive-guided flight paced in real time
# (database queries spread over its seconds).
"$fleet_exe" --server 127.0.0.1:$port --metrics "" --drones 4 --processes 2 --seconds 6 --rollouts 64 \
  --horizon 10 > fleet.txt 2>&1 &
load=$!
"$sim_exe" --server 127.0.0.1:$port --track "$root/data/tracks/eval-1.json" --reference primitive --realtime \
  --rollouts 64 --horizon-steps 10 > sim.txt 2>&1 || { echo "FAIL: the primitive flight"; cat sim.txt; exit 1; }
wait $load || { echo "FAIL: the fleet run"; cat fleet.txt; exit 1; }
load=""

# Until Prometheus holds two scrapes after the load (rate() needs two samples in its window).
for _ in $(seq 60); do
  if query 'count_over_time(mppi_primitive_query_duration_seconds_count[1m]) >= 2 and mppi_primitive_query_duration_seconds_count > 0' |
    grep -q '"value"'; then break; fi
  sleep 0.5
done

# What Prometheus scraped from the running server is all in the server's catalog (the names the
# metric_names test checks the dashboards against).
scraped=$(curl -sf --get http://127.0.0.1:$pport/api/v1/label/__name__/values | grep -oE 'mppi_[a-z0-9_]+' | sort -u)
catalog=$("$server_exe" --print-metrics | grep -oE '^\| mppi_[a-z0-9_]+' | cut -c3-)
for name in $scraped; do
  base=$(sed -E 's/_(bucket|sum|count)$//' <<< "$name")
  grep -qx "$name" <<< "$catalog" || grep -qx "$base" <<< "$catalog" ||
    { echo "FAIL: the server exported $name, which --print-metrics does not list"; exit 1; }
done
[[ $(wc -w <<< "$scraped") -ge 10 ]] || { echo "FAIL: Prometheus scraped only: $scraped"; exit 1; }

url="http://127.0.0.1:$pport/consoles/mppi.html?range_s=60"
browse() { timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --hide-scrollbars \
  --disable-quic --no-first-run --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$work/chromium" --virtual-time-budget=15000 "$@" "$url"; }
browse --window-size=1400,1300 --screenshot="$shot" > chromium.log 2>&1 ||
  { echo "FAIL: chromium's screenshot"; tail -20 chromium.log; exit 1; }
[[ -s $shot ]] || { echo "FAIL: no screenshot"; tail -20 chromium.log; exit 1; }
browse --dump-dom > dom.html 2> chromium-dom.log || { echo "FAIL: chromium's DOM dump"; tail -20 chromium-dom.log; exit 1; }

if /usr/bin/python3 - dom.html "$root/deploy/prometheus/consoles/mppi.html" <<'PY'
import re
import sys
dom = open(sys.argv[1]).read()
declared = re.findall(r'class="mppi-graph" id="([a-z]+)"', open(sys.argv[2]).read())
assert declared, "the console declares no graph"
failed = []
for gid in declared:
    start = dom.find(f'id="{gid}"')
    end = min([i for i in (dom.find('class="mppi-graph"', start + 1), dom.find("</body>", start)) if i > 0])
    block = dom[start:end] if start >= 0 else ""
    # A series is an SVG path of line segments ("M x,y L x,y ..."); the axes are "H"/"V" paths.
    lines = [d for d in re.findall(r'<path[^>]* d="([^"]*)"', block) if "L" in d]
    if "prom_graph_error" in block or not lines:
        reason = re.search(r'prom_graph_error">([^<]*)', block)
        failed.append(f"{gid}: {reason.group(1) if reason else 'no line drawn'}")
if failed:
    print("graphs without data: " + "; ".join(failed))
    sys.exit(1)
print(f"{len(declared)} graphs, every one with data")
PY
then :; else
  echo "FAIL: the console's graphs lack data; what Prometheus holds:"
  for q in 'mppi_primitive_query_duration_seconds_count' 'rate(mppi_primitive_query_duration_seconds_count[1m])' \
           'rate(mppi_solve_duration_seconds_count[1m])'; do echo "$q: $(query "$q" | head -c 400)"; done
  exit 1
fi
echo "screenshot: $shot"
echo "PASS"
