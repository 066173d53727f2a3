#!/usr/bin/env bash
# Thesis Table 5.8's n_steps 80 row through the real executables: the x500 on the realistic plant
# (noise 1x) flies eval-2 against the thesis's reference (every leg in 0.8 s, no leash) with
# --settings-preset x500-close-tracking, lockstep, noise seed 1. Every waypoint must be passed and
# the distance to the reference must stay within issue 13's 1 m (this run: 0.96 m; 50 runs peak
# at 0.98 m, docs/realistic-plant.md 2026-12-24). Lockstep: the result does not depend on the
# machine's speed.
#   usage: close_tracking.sh SERVER_EXE SIM_EXE
set -euo pipefail
server_exe=$1 sim_exe=$2
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'kill $pid 2>/dev/null || true; rm -rf "$work"' EXIT
source "$(dirname "$0")/support/start_server.sh"
launch() { exec "$server_exe" --listen 127.0.0.1:$port --metrics "" --threads 2; }
start_server "$work/server.log"
"$sim_exe" --server 127.0.0.1:$port --preset mrs-x500 --plant realistic --estimation-noise 1 \
  --settings-preset x500-close-tracking --reference-pair-time-s 0.8 --track "$root/data/tracks/eval-2.json" \
  --require-success --csv-dir "$work/csv"
log="$work/csv/eval-2-run1.csv"
test -s "$log"
# d_ref: the drone's distance to the reference point the server tracked at each step
d_ref_max=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
  { d = sqrt(($c["px"] - $c["ref_x"])^2 + ($c["py"] - $c["ref_y"])^2 + ($c["pz"] - $c["ref_z"])^2)
    if (d > m) m = d }
  END { printf "%.3f", m }' "$log")
echo "d_ref max $d_ref_max m"
awk -v d="$d_ref_max" 'BEGIN { exit !(d > 0.1 && d <= 1.0) }' || { echo "d_ref max $d_ref_max m is over 1 m"; exit 1; }
grep -q TRACKED_REFERENCE_LINEAR "$log"
