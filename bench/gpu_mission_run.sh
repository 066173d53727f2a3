#!/usr/bin/env bash
# PrepareMission on the GPU box (issue 11's missions, docs/experiments.md run 4): the GPU tests,
# the K=512 N=20 iteration pair, then against a server on the cuda backend serving a copy of
# the shipped file: linear and primitive as shipped, then every track prepared and primitive
# again. Expects .gpu/ (scripts/gpu_bundle.sh with mppi-server and mppi-experiment).
#   usage: [RUNS=30] bench/gpu_mission_run.sh OUT
set -uo pipefail
out=${1:-${OUT:-/tmp/gpu-out}}
runs=${RUNS:-30}
source "$(dirname "$0")/gpu_stages.sh"
gpu_call_setup "$out"
gpu_tests_stage "$out"
iteration_pair_stage "$out"
cp data/primitives.db "$out/mission.db"
echo "== experiment on cuda: linear and primitive (shipped file), then missions prepared, $runs runs"
server_start "$out/server.log" "$bin/mppi-server" --backend cuda --primitive-db "$out/mission.db" \
  --listen 127.0.0.1:50061 --metrics "" --executor-threads 64
tracks=(--track data/tracks/eval-1.json data/tracks/eval-2.json data/tracks/eval-3.json data/tracks/eval-4.json)
experiment_stage "$out" shipped 200 "$runs" --variants linear,primitive "${tracks[@]}" --no-plots
experiment_stage "$out" prepared 200 "$runs" --variants primitive --prepare-mission "${tracks[@]}" --no-plots
grep -h "prepared eval" "$out/prepared.err"
server_stop
grep "mission prepared" "$out/server.log"
rm -f "$out/mission.db"*
