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

# The K=512 N=20 iteration of each labelled flag set in turn, ROUNDS times (interleaved), into
# OUT/iteration-LABEL-ROUND.txt, a "LABEL ROUND | 512 | median | p99 |" line each.
# usage: iteration_ab_stage OUT ROUNDS LABEL "FLAGS" [LABEL "FLAGS" ...]
iteration_ab_stage() {
  local out=$1 rounds=$2 round i label
  shift 2
  local -a pairs=("$@")
  for round in $(seq "$rounds"); do
    for ((i = 0; i < ${#pairs[@]}; i += 2)); do
      label=${pairs[i]}
      # shellcheck disable=SC2086 # the flags are words
      timeout 60 "$bin/cuda_iteration_bench" --iterations 3000 --rollouts 512 --horizons 20 ${pairs[i + 1]} \
        > "$out/iteration-$label-$round.txt" 2>&1
      grep -E "^\| 512" "$out/iteration-$label-$round.txt" | sed "s/^/$label $round /"
    done
  done
}

# usage: iteration_pair_stage OUT
iteration_pair_stage() {
  echo "== K=512 N=20, linear vs primitive terms, interleaved (median us)"
  iteration_ab_stage "$1" 2 linear "" primitive "--primitive-terms"
}

# One healthy drone (and 64) beside four abusive sessions at the default work cap.
# usage: abusive_stage OUT
abusive_stage() {
  echo "== one healthy drone (and 64) beside 4 abusive sessions K=65536 N=64, 20 s each"
  timeout 120 "$bin/fleet_bench" --backend cuda --drones 1 64 --horizon 40 --seconds 20 --abusive 4 \
    > "$1/abusive.txt" 2>"$1/abusive.err"
  grep -E "^\||beside" "$1/abusive.txt"
}

# The server the experiment stages fly against (cuda backend, the shipped primitives, port 50061),
# its log OUT/NAME.log (NAME: server), with more mppi-server flags after the name.
# usage: experiment_server_start OUT [NAME [FLAGS ...]] ... server_stop
experiment_server_start() {
  local out=$1 name=${2:-server}
  shift $(($# < 2 ? $# : 2))
  server_start "$out/$name.log" "$bin/mppi-server" --backend cuda --primitive-db data/primitives.db \
    --listen 127.0.0.1:50061 --metrics "" --executor-threads 64 "$@"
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
