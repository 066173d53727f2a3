#!/usr/bin/env bash
# Issue 12's GPU figures in two device calls (one call may run 10 minutes at most, the soak alone
# takes 10): `start` measures one healthy 100 Hz drone (and a fleet of 64) beside four abusive
# sessions at the default work cap, then starts the soak (64 drones at 100 Hz, server defaults
# K=512 N=40, 600 s) in its own process session so that it outlives the call, and waits;
# `collect`, the next call on the same warm machine, waits for the soak and prints its table.
# TESTS=1 runs the GPU tests and the K=512 N=20 iteration pair first (as gpu_experiment_run.sh).
# Expects .gpu/ (scripts/gpu_bundle.sh).    usage: [TESTS=1] bench/gpu_soak_run.sh start|collect OUT
set -uo pipefail
phase=${1:?start or collect}
out=${2:-${OUT:-/tmp/gpu-out}}
soak_dir=/tmp/mppi-soak
export LD_LIBRARY_PATH=$PWD/.gpu/lib
bin=$PWD/.gpu/bin
mkdir -p "$out"
if [[ $phase == start ]]; then
  nvidia-smi --query-gpu=name,driver_version --format=csv,noheader | tee "$out/device.txt"
  source "$(dirname "$0")/gpu_stages.sh"
  if [[ -n ${TESTS:-} ]]; then  # the GPU tests and the K=512 N=20 pair first, on an idle GPU
    gpu_tests_stage "$out"
    iteration_pair_stage "$out"
  fi
  abusive_stage "$out"
  echo "== soak: 64 drones, K=512 N=40, 600 s"
  rm -rf "$soak_dir"; mkdir -p "$soak_dir"
  setsid bash -c "$bin/fleet_bench --backend cuda --drones 64 --horizon 40 --seconds 600 --sample-s 10 \
    > $soak_dir/soak.txt 2> $soak_dir/soak.err; echo \$? > $soak_dir/rc" < /dev/null > /dev/null 2>&1 &
  sleep "${WAIT_S:-420}"
  echo "soak running: $(ls $soak_dir)"
else
  for _ in $(seq 1 "${WAIT_S:-280}"); do [[ -f $soak_dir/rc ]] && break; sleep 1; done
  echo "soak rc: $(cat $soak_dir/rc 2>/dev/null || echo 'not finished')"
  grep -E "^\||beside|RSS" "$soak_dir/soak.txt"
  cp "$soak_dir"/soak.* "$out/" 2>/dev/null
  grep -c " end " "$soak_dir/soak.err" | sed 's/^/sessions ended: /'
fi
