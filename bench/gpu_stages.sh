# Stages the device-call scripts share (sourced, not run): the call's setup, the GPU tests and
# the interleaved K=512 N=20 iteration pair with and without the primitive reference's terms.
source "$(dirname "${BASH_SOURCE[0]}")/../scripts/server_process.sh"

# The bundle's executables and libraries (.gpu/, scripts/gpu_bundle.sh) and the card, recorded.
# Sets bin and LD_LIBRARY_PATH for the stages below.    usage: gpu_call_setup OUT
gpu_call_setup() {
  mkdir -p "$1"
  export LD_LIBRARY_PATH=$PWD/.gpu/lib
  bin=$PWD/.gpu/bin
  nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm --format=csv,noheader | tee "$1/device.txt"
}

# usage: gpu_tests_stage OUT
gpu_tests_stage() {
  echo "== gpu_tests"
  timeout 150 "$bin/gpu_tests" 2>&1 | grep -vE "^20[0-9-]+T" > "$1/gpu_tests.txt"
  grep -E "^\[  (PASSED|FAILED)|FAILED|Failure|tolerance|max " "$1/gpu_tests.txt" | head -30
}

# usage: iteration_pair_stage OUT
iteration_pair_stage() {
  echo "== K=512 N=20, linear vs primitive terms, interleaved (median us)"
  local round variant flag
  for round in 1 2; do
    for variant in linear primitive; do
      flag=""; [[ $variant == primitive ]] && flag="--primitive-terms"
      timeout 60 "$bin/cuda_iteration_bench" --iterations 3000 --rollouts 512 --horizons 20 $flag \
        > "$1/iteration-$variant-$round.txt" 2>&1
      grep -E "^\| 512" "$1/iteration-$variant-$round.txt" | sed "s/^/$variant $round /"
    done
  done
}

# One healthy drone (and 64) beside four abusive sessions at the default work cap.
# usage: abusive_stage OUT
abusive_stage() {
  echo "== one healthy drone (and 64) beside 4 abusive sessions K=65536 N=64, 20 s each"
  timeout 120 "$bin/fleet_bench" --backend cuda --drones 1 64 --horizon 40 --seconds 20 --abusive 4 \
    > "$1/abusive.txt" 2>"$1/abusive.err"
  grep -E "^\||beside" "$1/abusive.txt"
}

# The server the experiment stages fly against (cuda backend, the shipped primitives, port 50061).
# usage: experiment_server_start OUT ... server_stop
experiment_server_start() {
  server_start "$1/server.log" "$bin/mppi-server" --backend cuda --primitive-db data/primitives.db \
    --listen 127.0.0.1:50061 --metrics "" --executor-threads 64
}

# mppi-experiment on the cuda backend, 32 sessions at once, into OUT/NAME/ (and OUT/NAME.txt).
# usage: experiment_stage OUT NAME TIMEOUT_S RUNS [mppi-experiment flags ...]
experiment_stage() {
  local out=$1 name=$2 limit=$3 runs=$4
  shift 4
  timeout "$limit" "$bin/mppi-experiment" --server 127.0.0.1:50061 --backend cuda --runs "$runs" --parallel 32 "$@" \
    --out "$out/$name" > "$out/$name.txt" 2>"$out/$name.err"
  tail -25 "$out/$name.txt"; tail -2 "$out/$name.err"
  gzip -f "$out/$name/paths.csv" 2>/dev/null
}
